#pragma once

// Eye-in-hand calibration: the camera pose on the flange, flange_from_camera
// (T_F_C in DESIGN.md), from views of a fixed calibration board taken at
// known flange poses.
//
// For views i and j the board is fixed in the base frame, so
//
//   base_from_flange_i * X * camera_from_target_i = base_from_target   for all i,   X = T_F_C,
//
// and eliminating base_from_target gives the classical A X = X B with
// A = base_from_flange_j^-1 base_from_flange_i (flange motion) and
// B = camera_from_target_j camera_from_target_i^-1 (camera motion).
// cv::calibrateHandEye solves it in closed form by one of
//   Tsai & Lenz 1989 (rotation from Rodrigues parameters, then translation by least squares),
//   Park & Martin 1994 (rotation on SO(3) by the log map),
//   Horaud & Dornaika 1995 (unit quaternions, eigenvector),
//   Daniilidis 1999 (dual quaternions, rotation and translation together).
// At least two motions with non-parallel rotation axes are needed; pure
// translations or rotations about one axis leave X under-determined.
//
// The joint nonlinear refinement on all corner reprojections (Ceres) is not
// implemented yet.

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "vilc/camera/calibration.h"
#include "vilc/camera/camera_model.h"
#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

enum class HandEyeMethod { kTsai, kPark, kHoraud, kDaniilidis };

const char* HandEyeMethodName(HandEyeMethod method);  // "tsai", "park", ...
StatusOr<HandEyeMethod> ParseHandEyeMethod(std::string_view name);

struct HandEyeResult {
  Pose flange_from_camera = Pose::Identity();
  // base_from_flange_i * flange_from_camera * camera_from_target_i, averaged
  // over the views (mean position; chordal mean of the rotations).
  Pose base_from_target = Pose::Identity();
  // RMS over the views of the distance of each view's base_from_target from
  // the mean: the consistency of the result (zero for perfect data).
  double target_position_spread = 0.0;  // m
  double target_rotation_spread = 0.0;  // rad
};

// Closed-form hand-eye from paired poses (same order, at least 3).
StatusOr<HandEyeResult> SolveHandEye(const std::vector<Pose>& base_from_flange,
                                     const std::vector<Pose>& camera_from_target,
                                     HandEyeMethod method);

// Board pose from detected corners (ChessboardPoints order) by cv::solvePnP
// (iterative Levenberg-Marquardt on the reprojection error).
StatusOr<Pose> EstimateBoardPose(const CameraModel& camera,
                                 const std::vector<Eigen::Vector2d>& corners,
                                 const ChessboardOptions& board);

}  // namespace vilc
