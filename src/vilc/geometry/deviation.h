#pragma once

// One waypoint's camera deviation, from the odometry through the session to
// the learning controller (docs/design.md "Frames and signs", docs/method.md
// M26, M31, M36a).
//
// The deviation is T_Cj_Cgt = (R, t) with p_current = R p_reference + t
// (thesis eq. 3.6): the reference camera's frame seen from the current one.
// Its covariance is that of the parameters x = [t; theta] with R = Exp(theta),
// translation first (M31): the odometry's solver works with a left
// perturbation [t; delta] and converts once, where its estimate leaves the
// odometry (odometry/pose_covariance.h, M36a); everything after it uses
// [t; theta].
//
// The type lives in geometry, below odometry, ilc and session: the odometry
// produces it, the session stores it (deviations.csv) and the ILC consumes it,
// and the ILC must not depend on the odometry or the session.

#include <string>

#include <Eigen/Core>

#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

// Why the odometry's estimate of a waypoint is, or is not, a regular one
// (odometry/pose_solver.h). A fallback keeps the reason its own estimate failed.
enum class OdometryStatus {
  kOk,
  kInvalidInput,       // NaN, non-positive depth, bad camera matrix, invalid options
  kTooFewMatches,      // fewer than min_matches correspondences or inliers
  kScaleUnobservable,  // fewer than min_depth_matches with depth: R and the direction of t only
  kDegenerate,         // the estimate is not determined (covariance above the limits)
  kNoConvergence,      // the solver stopped without convergence
};
// "ok", "invalid_input", "too_few_matches", "scale_unobservable", "degenerate",
// "no_convergence".
const char* OdometryStatusName(OdometryStatus status);
// The inverse of OdometryStatusName; an unknown name is an error naming the valid ones.
StatusOr<OdometryStatus> ParseOdometryStatus(const std::string& name);

// Whether a deviation may drive the update.
enum class DeviationStatus {
  kOk,        // a regular estimate
  kFallback,  // the odometry used its fallback (thesis: the previous waypoint's estimate)
  kFailed,    // no estimate; the pose and the covariance are meaningless
};
const char* DeviationStatusName(DeviationStatus status);  // "ok", "fallback", "failed"

struct CameraDeviation {
  DeviationStatus status = DeviationStatus::kFailed;
  // The odometry's own status at this waypoint (kOk for a regular estimate,
  // the reason for a fallback or a failure).
  OdometryStatus odometry_status = OdometryStatus::kInvalidInput;
  // T_Cj_Cgt (eq. 3.6).
  Pose current_from_reference = Pose::Identity();
  // Covariance of [t; theta] (M31, M36a); zero when unknown (a failed
  // estimate, a perfect sensor).
  Matrix6d covariance = Matrix6d::Zero();
  int matches = 0;  // features matched between the reference and the current image
  int inliers = 0;  // of them, used by the final solve

  bool usable() const { return status != DeviationStatus::kFailed; }
  // The covariance is known: finite with a positive trace.
  bool has_covariance() const;
};

// The deviation a perfect sensor reports for a known true current camera
// pose: T_Cj_Cgt = T_W_Cj^-1 T_W_Cgt (the inverse of M37), status ok, no
// covariance (used in simulations and tests).
CameraDeviation PerfectDeviation(const Pose& world_from_reference_camera,
                                 const Pose& world_from_current_camera);

}  // namespace vilc
