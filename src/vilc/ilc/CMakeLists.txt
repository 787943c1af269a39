vilc_add_library(NAME vilc_ilc
  SRCS joint_error.cc learning_law.cc q_filter.cc safety.cc controller.cc drift_prediction.cc
  DEPS vilc_robot vilc_geometry vilc_util Eigen3::Eigen)

vilc_add_test(NAME vilc_ilc_test
  SRCS joint_error_test.cc learning_law_test.cc safety_test.cc controller_test.cc drift_prediction_test.cc
  DEPS vilc_ilc vilc_sim)
