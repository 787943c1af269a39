vilc_add_library(NAME vilc_metrics
  SRCS trajectory_error.cc trajectory_metrics.cc
  DEPS vilc_robot vilc_geometry vilc_util)

vilc_add_test(NAME vilc_metrics_test
  SRCS trajectory_error_test.cc trajectory_metrics_test.cc
  DEPS vilc_metrics)
