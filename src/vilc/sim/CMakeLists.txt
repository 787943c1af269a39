vilc_add_library(NAME vilc_sim
  SRCS trajectory.cc thesis_trajectory.cc robot_truth.cc
  DEPS vilc_robot vilc_geometry vilc_util)

vilc_add_test(NAME vilc_sim_test
  SRCS trajectory_test.cc thesis_trajectory_test.cc robot_truth_test.cc
  DEPS vilc_sim)
