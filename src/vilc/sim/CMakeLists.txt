vilc_add_library(NAME vilc_sim
  SRCS texture.cc scene.cc renderer.cc trajectory.cc thesis_trajectory.cc robot_truth.cc
       scenario.cc simulated_cell.cc render_files.cc run_files.cc
  DEPS vilc_metrics vilc_camera vilc_robot vilc_geometry vilc_util Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE_DEPS yaml-cpp PkgConfig::OSMESA nlohmann_json::nlohmann_json)

# The SNR study (thesis 4.1.4, DESIGN.md: sim): synthetic two-view features and the
# study of both odometry residual forms on them; the kinematic-only ILC study.
vilc_add_library(NAME vilc_sim_study
  SRCS synthetic.cc snr_study.cc snr_study_files.cc ilc_study.cc
  DEPS vilc_odometry vilc_ilc vilc_sim vilc_camera
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json)

vilc_add_test(NAME vilc_sim_test
  SRCS texture_test.cc scene_test.cc renderer_test.cc
       trajectory_test.cc thesis_trajectory_test.cc robot_truth_test.cc
       scenario_test.cc simulated_cell_test.cc render_files_test.cc run_files_test.cc
  DEPS vilc_sim
  # Whole rendered runs of the cell (23 waypoints each).
  SLOW_TESTS SimulatedCellTest.RunsAreDeterministic
             SimulatedCellTest.ImageIsTheSensorOnTheMeanOverTheExposure
             SimulatedCellTest.SceneChangeOnlyAfterTheReferenceRun)

vilc_add_test(NAME vilc_sim_study_test
  SRCS snr_study_test.cc ilc_study_test.cc snr_study_files_test.cc
  DEPS vilc_sim_study)
