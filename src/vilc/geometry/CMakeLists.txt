vilc_add_library(NAME vilc_geometry
  SRCS so3.cc se3.cc pose_io.cc pose_yaml.cc deviation.cc
  DEPS Eigen3::Eigen yaml-cpp vilc_util)

vilc_add_test(NAME vilc_geometry_test
  SRCS so3_test.cc se3_test.cc pose_io_test.cc pose_yaml_test.cc deviation_test.cc
  DEPS vilc_geometry)
