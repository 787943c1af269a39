#pragma once

// Eye-in-hand calibration: the camera pose on the flange, flange_from_camera
// (T_F_C in docs/design.md), from views of a fixed calibration board taken at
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
// RefineHandEye then minimises the reprojection error of every board corner
// in every view jointly over X and base_from_target (see below), which uses
// the corners directly instead of the per-view PnP poses and their motions.

#include <optional>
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

// Consistency of a hand-eye transform: base_from_flange_i * X *
// camera_from_target_i for every view, their mean (mean position, chordal
// mean rotation) and RMS distance from it. Sizes must match (contract).
HandEyeResult TargetConsistency(const std::vector<Pose>& base_from_flange,
                                const Pose& flange_from_camera,
                                const std::vector<Pose>& camera_from_target);

// Closed-form hand-eye from paired poses (same order, at least 3).
StatusOr<HandEyeResult> SolveHandEye(const std::vector<Pose>& base_from_flange,
                                     const std::vector<Pose>& camera_from_target,
                                     HandEyeMethod method);

// Board pose from detected corners (ChessboardPoints order) by cv::solvePnP
// (iterative Levenberg-Marquardt on the reprojection error).
StatusOr<Pose> EstimateBoardPose(const CameraModel& camera,
                                 const std::vector<Eigen::Vector2d>& corners,
                                 const ChessboardOptions& board);

// Joint nonlinear refinement (bundle adjustment of the hand-eye cell).
//
// With X = flange_from_camera and T = base_from_target, corner j of view i
// (X_j in the board frame, ChessboardPoints) is observed at pixel u_ij; the
// residual is
//
//   r_ij = u_ij - Project(camera_from_target_i * X_j),
//   camera_from_target_i = (base_from_flange_i * X)^-1 * T,
//
// and RefineHandEye minimises sum_ij rho(|r_ij|^2) over X and T (12 degrees
// of freedom; the flange poses and the intrinsics are held fixed). Both poses
// are a unit quaternion (on ceres::EigenQuaternionManifold, so steps stay on
// SO(3)) and a translation. Unlike A X = X B this weights every corner
// equally in pixels, the space where the measurement noise lives, and does
// not depend on the conditioning of the per-view PnP poses.
struct HandEyeRefinementOptions {
  // Huber loss scale (px): residuals above it count linearly, which limits
  // the pull of a mis-detected corner. <= 0 means plain least squares.
  double huber_loss_px = 1.0;
  int max_iterations = 100;

  // A finite huber_loss_px, max_iterations >= 1; the message names the field.
  Status Validate() const;
};

struct HandEyeRefinement {
  // Refined X and T; the spreads are the consistency of the refined X with
  // the per-view PnP poses (TargetConsistency).
  HandEyeResult result;
  double initial_rms_px = 0.0;  // RMS over all corners of |r_ij| at the initial X, T
  double rms_px = 0.0;          // ... after refinement
  double max_px = 0.0;          // largest |r_ij| after refinement
  int iterations = 0;
  std::string report;  // ceres::Solver::Summary::BriefReport()
};

// Refines `initial` (e.g. the best closed-form result). corners[i] are the
// detected corners of view i (ChessboardPoints order), camera_from_target[i]
// its PnP pose (used only for the consistency figures). Errors: invalid
// options or board (messages prefixed "board."), mismatched counts, fewer
// than 3 views, wrong corner counts, a corner behind the camera at the
// initial guess, or a solver failure.
StatusOr<HandEyeRefinement> RefineHandEye(const CameraModel& camera, const ChessboardOptions& board,
                                          const std::vector<Pose>& base_from_flange,
                                          const std::vector<std::vector<Eigen::Vector2d>>& corners,
                                          const std::vector<Pose>& camera_from_target,
                                          const HandEyeResult& initial,
                                          const HandEyeRefinementOptions& options = {});

// RMS over all corners of |r_ij| (definition above) for given X and T; the
// criterion for choosing among the closed-form methods. Infinity if a corner
// falls behind the camera. The board must be valid (contract).
double HandEyeReprojectionRms(const CameraModel& camera, const ChessboardOptions& board,
                              const std::vector<Pose>& base_from_flange,
                              const std::vector<std::vector<Eigen::Vector2d>>& corners,
                              const Pose& flange_from_camera, const Pose& base_from_target);

// The whole eye-in-hand calibration from detected corners: the board pose of
// every view by PnP, every closed-form method, then (method = nullopt) the
// refinement started from the closed-form result with the lowest
// reprojection RMS, or (method given) just that closed-form method. The
// options and the board are validated first, as in RefineHandEye.
struct HandEyeMethodResult {
  HandEyeMethod method = HandEyeMethod::kTsai;
  HandEyeResult result;
  double rms_px = 0.0;  // HandEyeReprojectionRms of this result
};

struct HandEyeCalibration {
  std::vector<Pose> camera_from_target;          // PnP pose of every view
  std::vector<HandEyeMethodResult> closed_form;  // every method that succeeded
  std::optional<HandEyeRefinement> refinement;   // set when refined
  std::string method;                            // "refined" or the method's name
  HandEyeResult result;                          // the chosen result
  double rms_px = 0.0;                           // its reprojection RMS
};

StatusOr<HandEyeCalibration> CalibrateHandEye(
    const CameraModel& camera, const ChessboardOptions& board,
    const std::vector<Pose>& base_from_flange,
    const std::vector<std::vector<Eigen::Vector2d>>& corners,
    std::optional<HandEyeMethod> method = std::nullopt,
    const HandEyeRefinementOptions& options = {});

}  // namespace vilc
