vilc_add_library(NAME vilc_features
  SRCS features.cc
  DEPS vilc_util Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE_DEPS TBB::tbb)
target_include_directories(vilc_features SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

vilc_add_test(NAME vilc_features_test
  SRCS features_test.cc
  DEPS vilc_features TBB::tbb)
