vilc_add_library(NAME vilc_mapping
  SRCS triangulation.cc bundle_adjustment.cc feature_map.cc map_io.cc map_evaluation.cc map_files.cc
  DEPS vilc_features vilc_camera vilc_geometry vilc_util Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE_DEPS TBB::tbb fmt::fmt Ceres::ceres nlohmann_json::nlohmann_json ZLIB::ZLIB)

vilc_add_test(NAME vilc_mapping_test
  SRCS triangulation_test.cc feature_map_test.cc map_files_test.cc map_io_test.cc
  DEPS vilc_mapping vilc_sim TBB::tbb ZLIB::ZLIB
  # Rendered views of the cell, made once per process.
  GROUPED_TESTS FeatureMapTest.* BundleAdjustmentTest.* MapFilesTest.*)
