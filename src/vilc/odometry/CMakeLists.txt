find_package(TBB REQUIRED)

vilc_add_library(NAME vilc_odometry
  SRCS residuals.cc pose_solver.cc crlb.cc image_pipeline.cc map_reference.cc pose_covariance.cc
       pair_files.cc
  DEPS vilc_mapping vilc_features vilc_camera vilc_geometry vilc_util Eigen3::Eigen Ceres::ceres ${OpenCV_LIBS}
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json)

vilc_add_test(NAME vilc_odometry_test
  SRCS residuals_test.cc pose_solver_test.cc crlb_test.cc image_pipeline_test.cc pair_files_test.cc
  DEPS vilc_odometry vilc_sim_study)

# The covariance convention at the odometry's boundary (no images).
vilc_add_test(NAME vilc_pose_covariance_test
  SRCS pose_covariance_test.cc
  DEPS vilc_odometry)
