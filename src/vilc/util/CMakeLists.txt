vilc_add_library(NAME vilc_util
  SRCS status.cc file_io.cc parse.cc
  DEPS fmt::fmt)

vilc_add_test(NAME vilc_util_test
  SRCS status_test.cc file_io_test.cc parse_test.cc
  DEPS vilc_util)
