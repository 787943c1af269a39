# The learning loop of thesis Fig. 3.7 over a session, its records and the
# demo plan (docs/design.md, "experiment").
vilc_add_library(NAME vilc_experiment
  SRCS experiment.cc run_metrics.cc trial_summary.cc session_runner.cc progress.cc demo.cc
  DEPS vilc_drivers vilc_report vilc_session vilc_mapping vilc_metrics vilc_ilc vilc_odometry
       vilc_sim vilc_camera vilc_robot vilc_geometry vilc_util nlohmann_json::nlohmann_json
  PRIVATE_DEPS yaml-cpp TBB::tbb)

# The loop with fake drivers and no rendering: every step, the failure
# paths, resume after each step.
vilc_add_test(NAME vilc_experiment_test
  SRCS experiment_test.cc
  DEPS vilc_experiment)

# The loop with the simulated robot and a GigE Vision camera (the aravis
# driver against aravis' camera simulator on loopback, showing the rendered
# views): a whole rendered session.
vilc_add_test(NAME vilc_experiment_aravis_test
  SRCS aravis_session_test.cc
  DEPS vilc_experiment vilc_drivers_testing
  LABELS slow)

# The loop through the controller drivers (abb, ur) against their stand-ins
# on loopback, with the simulated camera: two rendered sessions per protocol.
vilc_add_test(NAME vilc_experiment_controller_test
  SRCS controller_session_test.cc
  DEPS vilc_experiment vilc_standin_abb vilc_standin_ur
  LABELS slow)
