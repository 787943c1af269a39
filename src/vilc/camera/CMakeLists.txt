vilc_add_library(NAME vilc_camera
  SRCS camera_model.cc camera_io.cc calibration.cc hand_eye.cc camera_limits.cc
       calibration_files.cc camera_limits_report.cc
  DEPS vilc_robot vilc_geometry vilc_util Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE_DEPS Ceres::ceres yaml-cpp nlohmann_json::nlohmann_json)
target_include_directories(vilc_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

vilc_add_test(NAME vilc_camera_test
  SRCS camera_model_test.cc camera_io_test.cc calibration_test.cc hand_eye_test.cc
       camera_limits_test.cc calibration_files_test.cc camera_limits_report_test.cc
  DEPS vilc_camera)
