vilc_add_library(NAME vilc_metrics
  SRCS trajectory_error.cc
  DEPS vilc_geometry vilc_util)

vilc_add_test(NAME vilc_metrics_test
  SRCS trajectory_error_test.cc
  DEPS vilc_metrics)
