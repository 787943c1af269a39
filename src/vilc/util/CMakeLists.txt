vilc_add_library(NAME vilc_util
  SRCS status.cc status_path.cc file_io.cc parse.cc config_dir.cc process.cc yaml_load.cc
       input_limits.cc range_check.cc
  DEPS fmt::fmt yaml-cpp)
# The last place ShippedConfigDir() looks (config_dir.h): configs/ of this source tree.
target_compile_definitions(vilc_util PRIVATE VILC_SOURCE_CONFIG_DIR="${VILC_SOURCE_ROOT}/configs")

vilc_add_test(NAME vilc_util_test
  SRCS status_test.cc status_path_test.cc file_io_test.cc parse_test.cc config_dir_test.cc
       yaml_load_test.cc input_limits_test.cc range_check_test.cc json_check_test.cc
  DEPS vilc_util)
