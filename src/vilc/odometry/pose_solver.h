#pragma once

// Visual odometry on correspondences (thesis 3.2.2, docs/method.md 5.2-5.3).
//
// The unknown is the rigid motion (R, t) = T_Cj_Cgt with p_current = R p_reference + t
// (thesis eq. 3.6, M26). Two kinds of correspondence between the reference and the
// current image:
//  - with depth: a 3-D point in reference-camera coordinates and its pixel in the
//    current image (the set D of M28);
//  - without depth: the pixel in the reference image and the pixel in the current
//    image (the set N of M30).
// Pixels are undistorted pixels of the pinhole camera K (CameraModel::Undistorted()).
//
// Two residual forms:
//  - kDemo (thesis): the algebraic residuals of Zhang, Kaess & Singh (2014), thesis
//    eqs. 3.8, 3.9 (M28) for D and 3.11 (M30) for N, in normalised coordinates;
//  - kMl: pixel reprojection (M34) for D and the Sampson epipolar distance in pixels
//    (M35) for N, both divided by the pixel noise.
// Both are minimised by Ceres' Levenberg-Marquardt with the stopping criteria of thesis
// Table 3.3. The parameters are [t; theta] with R = Exp(theta); theta lives on the SO(3)
// manifold of this file (updates R <- Exp(delta) R), so the covariance is reported in
// [t; delta] order, delta a rotation perturbation on the left.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/geometry/deviation.h"
#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

struct DepthCorrespondence {
  Eigen::Vector3d reference_point;  // m, reference-camera coordinates
  Eigen::Vector2d current_pixel;    // undistorted pixel in the current image
};

struct BearingCorrespondence {
  Eigen::Vector2d reference_pixel;  // undistorted pixel in the reference image
  Eigen::Vector2d current_pixel;    // undistorted pixel in the current image
};

struct Correspondences {
  std::vector<DepthCorrespondence> with_depth;
  std::vector<BearingCorrespondence> without_depth;
};

enum class ResidualForm { kDemo, kMl };
const char* ResidualFormName(ResidualForm form);  // "demo", "ml"

enum class RobustLoss { kNone, kHuber, kCauchy };

// OdometryStatus and its names: geometry/deviation.h (the deviation the
// estimate becomes carries it).

struct SolverOptions {
  ResidualForm residuals = ResidualForm::kMl;
  // Standard deviation of the keypoint position in the current and in the reference
  // image (px). kMl whitens with them; the reference points of D carry the reference
  // pixel noise along their ray, which adds to the reprojection residual.
  double pixel_sigma = 1.0;
  double reference_pixel_sigma = 1.0;
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale = 3.0;  // in units of the residual's standard deviation
  // Thesis Table 3.3.
  double function_tolerance = 1e-7;
  double gradient_tolerance = 1e-11;
  double parameter_tolerance = 1e-8;
  int max_iterations = 100;
  // kMl: matches without depth enter the solve only while fewer than this
  // many matches with depth are inliers (0 = always). With enough depth they
  // add little, and at a small motion their Sampson terms (M35, homogeneous
  // of degree 0 in t) let a few unstable features tilt the direction of t,
  // traded against the rotation: on the thesis cell a 2 mm deviation came
  // out 0.49 mm / 0.60 mrad off with them and 0.12 mm / 0.18 mrad without
  // (docs/odometry.md). They are still classified as inliers or outliers at
  // the solution.
  int bearing_only_below_depth_matches = 30;
  // Minimum sizes (docs/method.md 5.2): the scale needs depth.
  int min_matches = 6;
  int min_depth_matches = 3;
  // kDegenerate when the standard deviation of the estimate exceeds these.
  double max_translation_sigma = 0.05;  // m
  double max_rotation_sigma = 0.05;     // rad

  // pixel_sigma > 0, reference_pixel_sigma >= 0, loss_scale > 0 (all finite), tolerances
  // >= 0, max_iterations >= 1, min_matches >= 1, min_depth_matches >= 1,
  // bearing_only_below_depth_matches >= 0, sigma limits > 0 (infinity disables them).
  // The message names the field: "pixel_sigma must be > 0, got 0".
  Status Validate() const;
};

struct PoseEstimate {
  OdometryStatus status = OdometryStatus::kInvalidInput;
  std::string message;
  // (R, t) = T_Cj_Cgt. With kScaleUnobservable, |t| = 1 (direction only).
  Pose current_from_reference = Pose::Identity();
  // Covariance of [t; delta] (M36): s^2 (J^T J)^-1, s^2 = 2 cost / (residuals - 6).
  Matrix6d covariance = Matrix6d::Zero();
  int depth_matches = 0;    // |D| given to the solver
  int bearing_matches = 0;  // |N|
  int depth_inliers = 0;
  int bearing_inliers = 0;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  // Of the inliers at the solution, in pixels (reprojection error for D, Sampson
  // distance for N), whatever the residual form.
  double rms_error_px = 0.0;
  double median_error_px = 0.0;
  double max_error_px = 0.0;
  // True when the run-level fallback replaced a failed estimate (EstimateRun).
  bool fallback = false;
  int fallback_source = -1;  // waypoint whose estimate was used

  bool ok() const { return status == OdometryStatus::kOk; }
};

// The final nonlinear solve on all given correspondences, started at `initial`
// (docs/method.md M31-M36). `is_inlier` flags (D first, then N) select what enters
// the problem; empty means all. No RANSAC here. Invalid options (SolverOptions::Validate),
// camera matrix or matches give kInvalidInput with the reason in the message.
PoseEstimate SolvePose(const Eigen::Matrix3d& camera_matrix, const Correspondences& matches,
                       const Pose& initial, const SolverOptions& options,
                       const std::vector<bool>& is_inlier = {});

struct EstimatorOptions {
  SolverOptions solver;
  bool ransac = true;
  double ransac_threshold_px = 3.0;
  double ransac_confidence = 0.999;
  int ransac_iterations = 500;
  // After RANSAC and after each solve, a match is an inlier when its pixel error,
  // divided by its standard deviation (the whitening of kMl), is below this; the solve
  // is repeated while the inlier set changes (at most refine_rounds times).
  double inlier_threshold_sigma = 4.0;
  int refine_rounds = 3;
  // A RANSAC solution is trusted only with at least this many inliers and this share of
  // the matches; otherwise the status is kTooFewMatches. On rendered thesis images, wrong
  // solutions had 7-65 inliers out of 87-1517 matches (docs/odometry_results.md).
  int min_inliers = 20;
  double min_inlier_ratio = 0.1;

  // solver (its messages prefixed "solver."), ransac_threshold_px > 0, ransac_confidence
  // in (0, 1), ransac_iterations >= 1, inlier_threshold_sigma > 0, refine_rounds >= 0,
  // min_inliers >= 0, min_inlier_ratio in [0, 1].
  Status Validate() const;
};

// Validation, initialisation and outlier rejection, then SolvePose on the inliers:
//  - P3P RANSAC (cv::solvePnPRansac) on D when |D| >= 6; the matches of N are then
//    inliers when their Sampson distance at that pose is below the threshold;
//  - otherwise the essential matrix (cv::findEssentialMat + cv::recoverPose) on D and N,
//    and the scale of t from D by linear least squares on M28;
//  - then the inliers are re-selected at the RANSAC pose and at every solution by their
//    whitened pixel error, and the problem is solved again (docs/method.md 5.3);
//  - without RANSAC the start is the identity (the thesis' x0 = 0) and all matches count;
//    with too little depth for the scale, the essential matrix gives the start.
// Invalid options (EstimatorOptions::Validate) give kInvalidInput, as in SolvePose.
PoseEstimate EstimatePose(const Eigen::Matrix3d& camera_matrix, const Correspondences& matches,
                          const EstimatorOptions& options);

// All waypoints of a run, in parallel (TBB) and deterministically (every waypoint is
// independent and single-threaded). Then the thesis' fallback, in waypoint order: a
// waypoint whose estimate failed takes the previous waypoint's estimate (itself
// possibly a fallback) and is marked `fallback`; its status and message keep the
// reason. A failure at the first waypoint has no previous estimate and stays failed.
std::vector<PoseEstimate> EstimateRun(const Eigen::Matrix3d& camera_matrix,
                                      const std::vector<Correspondences>& waypoints,
                                      const EstimatorOptions& options);

// Applies the fallback above to estimates in waypoint order.
void ApplyFallback(std::vector<PoseEstimate>* estimates);

// Pixel errors used in the statistics: |K pi(R p + t) - u| for D; the Sampson
// distance (M35) of F = K^-T [t]x R K^-1 for N.
double ReprojectionErrorPx(const Eigen::Matrix3d& camera_matrix, const Pose& current_from_reference,
                           const DepthCorrespondence& match);
double SampsonErrorPx(const Eigen::Matrix3d& camera_matrix, const Pose& current_from_reference,
                      const BearingCorrespondence& match);

}  // namespace vilc
