vilc_add_library(NAME vilc_session
  SRCS experiment_config.cc session.cc session_inputs.cc
  DEPS vilc_odometry vilc_mapping vilc_ilc vilc_robot vilc_geometry vilc_util ${OpenCV_LIBS}
  PRIVATE_DEPS yaml-cpp)

vilc_add_test(NAME vilc_session_test
  SRCS session_test.cc
  DEPS vilc_session)
