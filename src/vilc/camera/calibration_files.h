#pragma once

// Calibration from files (`vilc calibrate camera | hand-eye`): image lists,
// flange pose files, the chessboard given as text, and the result files
// (a ROS camera_info file; the hand-eye YAML a rig file reads with
// `hand_eye:`, robot/rig.h).

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/camera/calibration.h"
#include "vilc/camera/camera_model.h"
#include "vilc/camera/hand_eye.h"
#include "vilc/geometry/se3.h"
#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

// Progress is reported per image only for at least this many images.
inline constexpr int kProgressMinImages = 10;

// "COLSxROWS" inner corners (e.g. "9x6") and the square size (m), validated.
StatusOr<ChessboardOptions> ParseChessboard(const std::string& corners, double square_size);

// A glob ('DIR/*.jpg', sorted) or a text file with one image path per line
// ('#' comment lines; relative paths are relative to the list file).
StatusOr<std::vector<std::string>> ExpandImageList(const std::string& spec);

// One flange pose (base_from_flange) per line. Without a robot:
// "tx,ty,tz,rx,ry,rz" (m, rotation vector in rad; commas or spaces) or TUM
// "t tx ty tz qx qy qz qw". With a robot: joint values q1,...,qn, turned into
// poses by its FK. '#' lines and a non-numeric first line (a CSV header) are
// skipped. Errors name the file and the line.
StatusOr<std::vector<Pose>> ReadFlangePoses(const std::string& path, const KinematicModel* robot);

// --- Intrinsic calibration --------------------------------------------------

struct CameraCalibrationRequest {
  std::string images;  // ExpandImageList
  std::string board = "9x6";
  double square = 0.025;  // m
  bool fix_aspect = false;
  std::string camera_name;  // empty: the stem of `out`
  std::string out;          // ROS camera_info file to write
};

struct CameraCalibrationFiles {
  CalibrationResult result;
  size_t num_images = 0;  // images listed
  std::string out;
  // CalibrationResult::Summary and the images used and the file written.
  std::string Summary() const;
};

// Calibrates from the listed images and writes the camera file.
StatusOr<CameraCalibrationFiles> CalibrateCameraFiles(const CameraCalibrationRequest& request,
                                                      const CalibrationProgress& progress = {});

// --- Eye-in-hand calibration ------------------------------------------------

struct HandEyeRequest {
  std::string camera;        // camera file (camera_io.h)
  std::string images;        // ExpandImageList, in the order of the poses
  std::string flange_poses;  // ReadFlangePoses
  std::string board = "9x6";
  double square = 0.025;
  std::string method = "refined";  // or a closed-form method (hand_eye.h)
  std::string robot;               // 'irb120' or a URDF: flange_poses holds joint values
};

// The inputs of CalibrateHandEye: the views where the board was found.
struct HandEyeViews {
  CameraModel camera;
  ChessboardOptions board;
  std::optional<HandEyeMethod> method;  // nullopt: refined
  size_t num_images = 0;
  std::vector<std::string> images;
  std::vector<Pose> base_from_flange;
  std::vector<std::vector<Eigen::Vector2d>> corners;
  std::vector<SkippedImage> skipped;
};

// Reads the inputs (board, method, camera, robot, poses, images: one pose per
// image) and detects the board in every image, which must have the camera's
// size. Errors: malformed or missing inputs, or the board in fewer than 3
// images.
StatusOr<HandEyeViews> LoadHandEyeViews(const HandEyeRequest& request,
                                        const CalibrationProgress& progress = {});

// The hand-eye file: flange_from_camera, base_from_target, the method, the
// residuals of the result and of every closed-form method, skipped images.
std::string HandEyeFileText(const HandEyeCalibration& calibration, const HandEyeViews& views);
// Writes HandEyeFileText to `path` (atomically).
Status WriteHandEyeFile(const std::string& path, const HandEyeCalibration& calibration,
                        const HandEyeViews& views);
// The result for a person (mm, degrees, pixels).
std::string HandEyeSummary(const HandEyeCalibration& calibration, const HandEyeViews& views);

}  // namespace vilc
