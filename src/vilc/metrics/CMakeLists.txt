vilc_add_library(NAME vilc_metrics
  SRCS trajectory_error.cc trajectory_metrics.cc ate_files.cc
  DEPS vilc_robot vilc_geometry vilc_util
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

vilc_add_test(NAME vilc_metrics_test
  SRCS trajectory_error_test.cc trajectory_metrics_test.cc ate_files_test.cc
  DEPS vilc_metrics)
