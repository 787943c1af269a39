#pragma once

// Camera files: the ROS camera_info YAML (what ROS camera_calibration and
// camera_calibration_parsers write, and what every vilc command reads with
// --camera) and OpenCV FileStorage YAML/XML (what OpenCV's calibration
// samples write).
//
// ROS camera_info YAML:
//
//   image_width: 2048
//   image_height: 1088
//   camera_name: photonfocus_dr1
//   camera_matrix: {rows: 3, cols: 3, data: [fx, skew, cx, 0, fy, cy, 0, 0, 1]}
//   distortion_model: plumb_bob
//   distortion_coefficients: {rows: 1, cols: 5, data: [k1, k2, p1, p2, k3]}
//   rectification_matrix: {rows: 3, cols: 3, data: [...]}   # R, identity for a monocular camera
//   projection_matrix: {rows: 3, cols: 4, data: [...]}      # P = K' [R | t] of the rectified image
//
// OpenCV FileStorage (YAML starting with "%YAML:1.0", or XML): the matrices
// camera_matrix and distortion_coefficients and the integers image_width and
// image_height. The key spellings of OpenCV's samples and tutorials are
// accepted too: Camera_Matrix / cameraMatrix / K, Distortion_Coefficients /
// distCoeffs / dist_coeffs / D, image_Width / image_Height, and
// image_size / imageSize as [width, height].
//
// Only the plumb_bob model is supported: longer OpenCV distortion vectors
// (rational, thin prism, tilt) are accepted only if the extra terms are zero.

#include <string>

#include <Eigen/Core>

#include "vilc/camera/camera_model.h"
#include "vilc/util/status.h"

namespace vilc {

// Everything a camera_info file holds. rectification and projection are kept
// so that reading and writing a ROS file is lossless; vilc itself uses only
// `camera`.
struct CameraInfo {
  std::string camera_name;
  CameraModel camera;
  Eigen::Matrix3d rectification = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 3, 4> projection = Eigen::Matrix<double, 3, 4>::Zero();
};

// A monocular camera_info: R = I and P = [K 0] with K of camera.Undistorted(),
// the camera that ComputeUndistortionMaps produces.
CameraInfo MakeCameraInfo(const CameraModel& camera, const std::string& camera_name);

// Reads either format (OpenCV's is recognised by its "%YAML:" or XML header).
// Errors name the file and the offending key; the camera is validated.
StatusOr<CameraInfo> ReadCameraInfo(const std::string& path);
StatusOr<CameraModel> ReadCameraModel(const std::string& path);

// ROS camera_info YAML text; `source` names the text in error messages.
StatusOr<CameraInfo> ParseRosCameraInfo(const std::string& text, const std::string& source);
// Numbers in the shortest form that reads back to the same double.
std::string FormatRosCameraInfo(const CameraInfo& info);
// Writes atomically (WriteFileAtomic).
Status WriteRosCameraInfo(const std::string& path, const CameraInfo& info);

// OpenCV FileStorage; the format follows the extension (.xml, or .yml/.yaml).
StatusOr<CameraInfo> ParseOpenCvCameraFile(const std::string& text, const std::string& source);
Status WriteOpenCvCameraFile(const std::string& path, const CameraInfo& info);

}  // namespace vilc
