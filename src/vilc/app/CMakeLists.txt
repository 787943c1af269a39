vilc_add_library(NAME vilc_app
  SRCS cli.cc robot_commands.cc camera_commands.cc camera_device_commands.cc sim_commands.cc map_commands.cc
       metrics_commands.cc ilc_commands.cc odometry_commands.cc
       session_commands.cc sim_serve_command.cc bag_commands.cc
  DEPS vilc_ros vilc_rosbag vilc_experiment vilc_standin_abb vilc_standin_ur vilc_standin_ros vilc_drivers vilc_report vilc_session vilc_mapping vilc_metrics vilc_ilc vilc_sim_study vilc_odometry vilc_sim vilc_camera vilc_robot vilc_geometry vilc_util CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE_DEPS yaml-cpp TBB::tbb)

add_executable(vilc main.cc)
target_link_libraries(vilc PRIVATE vilc_app)
vilc_set_warnings(vilc)

vilc_add_test(NAME vilc_app_test
  SRCS robot_commands_test.cc camera_commands_test.cc camera_device_commands_test.cc
       sim_commands_test.cc map_commands_test.cc metrics_commands_test.cc ilc_commands_test.cc
       odometry_commands_test.cc
  DEPS vilc_app vilc_drivers_testing
  # Whole rendered runs (vilc sim run; a run, its map and the odometry on it).
  SLOW_TESTS SimCommands.RunRecordsImagesJointsAndTruth
             EstimatePairFromMap.RecoversTheTrueDeviationOfASimulatedRun
  # One rendered reference run, made once per process.
  GROUPED_TESTS MapCommandTest.*)

# Sessions end to end: the loop on a small simulated cell, kill -9 and resume
# (runs the vilc binary), the file workflow of a real cell.
vilc_add_test(NAME vilc_session_e2e_test
  SRCS session_commands_test.cc
  DEPS vilc_app
  # Whole sessions and demos; the configuration and directory errors are fast.
  SLOW_TESTS SessionLoop.* SessionFiles.* Demo.KilledAndResumedGivesTheUninterruptedTrials
             Demo.TrialsRunApartAreAssembledFromTheirRecords
             Demo.FullDemoTakesFigure49FromTheDriftAndStaticTrials)
if(TARGET vilc_session_e2e_test)
  target_compile_definitions(vilc_session_e2e_test PRIVATE VILC_BINARY="$<TARGET_FILE:vilc>")
  add_dependencies(vilc_session_e2e_test vilc)
endif()

# vilc bag export | import on a small session made without rendering.
vilc_add_test(NAME vilc_bag_commands_test
  SRCS bag_commands_test.cc
  DEPS vilc_app vilc_rosbag)
