#pragma once

// Joint errors from the camera deviations of one run (thesis 3.2.3,
// docs/method.md M37-M40):
//
//   T_W_Cj    = T_W_Cgt * inverse(T_Cj_Cgt)                  (M37, thesis 3.16-3.17)
//   T*_W_F    = T_W_Cj * inverse(T_F_C)                       (M38)
//   q_hat[i]  = IK(T*_W_F; seed q_gt[i], window w_j)          (M39, thesis 3.18, 3.20)
//   e[i]      = q_hat[i] - q_gt[i]                            (M40, thesis 3.19)
//
// T_W_Cgt[i] = FK(q_gt[i]) * T_F_C is the reference camera pose of the map
// (built from the known robot poses of the reference run). The IK runs with
// IkBranchPolicy::kRequireSeed, so q_hat always lies on the arm configuration
// of q_gt[i]; a solution on the window boundary or with a different arm
// configuration counts as failed.
//
// The small-error shortcut linearises M39: e[i] ~= J(q_gt[i])^+ [dp; dphi]
// with dp = t*_W_F - t_W_F(q_gt[i]), dphi = Log(R*_W_F R_W_F(q_gt[i])^T).
// It also propagates the odometry covariance to joint space.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/geometry/deviation.h"
#include "vilc/geometry/se3.h"
#include "vilc/robot/inverse_kinematics.h"
#include "vilc/robot/kinematic_model.h"

namespace vilc {

// The odometry's result per waypoint is a CameraDeviation (geometry/deviation.h):
// T_Cj_Cgt, the covariance of [t; theta], and whether it is ok, a fallback or
// failed. PerfectDeviation gives the one of a perfect sensor.

// Why a waypoint's error can or cannot drive the update.
enum class WaypointErrorStatus {
  kOk,
  kOdometryFallback,       // usable, but the odometry fell back
  kOdometryFailed,         // no estimate
  kIkFailed,               // IK did not converge (or rejected the input)
  kOnWindowBoundary,       // q_hat on the eq. 3.20 window: the solution lies outside it
  kConfigurationChanged,   // q_hat on another arm configuration than q_gt
  kInvalidInput,           // non-finite deviation, wrong joint count, ...
  kPreviousWaypointError,  // failed; carries the previous waypoint's error (thesis policy)
};
const char* WaypointErrorStatusName(WaypointErrorStatus status);

// What to do with a waypoint whose estimate failed (DESIGN.md "Safety").
enum class FailedWaypointPolicy {
  kKeepCommand,       // e := 0 and the waypoint keeps its command
  kPreviousWaypoint,  // reuse the previous usable waypoint's error (thesis)
};

// The joint errors of one run: one entry per waypoint.
struct JointErrors {
  std::vector<JointVector> error;                          // e[i] (zero where not usable)
  std::vector<JointVector> observed;                       // q_hat[i] (q_gt[i] where none)
  std::vector<WaypointErrorStatus> status;                 // per waypoint
  std::vector<bool> usable;                                // error[i] may drive the update
  std::vector<std::optional<Eigen::MatrixXd>> covariance;  // n x n joint-space covariance
  std::vector<std::string> message;                        // empty when ok

  // All waypoints ok and usable, no covariance: for plants that give joint
  // errors directly.
  static JointErrors FromErrors(const std::vector<JointVector>& errors);
};

// IK options for the error calculation: tolerances of 1e-12 m / rad (the
// joint error is then exact to about 1e-11 rad) and few restarts, since the
// seed q_gt[i] is close to the solution whenever one exists in the window.
IkOptions JointErrorIkOptions();

// How a camera deviation becomes a joint error.
enum class JointErrorModel {
  // Thesis M37-M40: the joints that put the nominally mounted camera where
  // it was seen, minus q_gt. Exact for joint offsets.
  kThesis,
  // The deviation is a rigid change between flange and camera (a drooping
  // mount, a bent tool) at the joints q_j the run reached: with the camera
  // seen at T_W_Cj, the flange must go to T*_W_F = T_W_Cgt T_W_Cj^-1 FK(q_j)
  // to put that camera at T_W_Cgt, and e = q_j - IK(T*_W_F; seed q_j). Exact
  // for any constant mount error, however large; to first order the same as
  // kThesis for joint offsets (docs/ilc.md).
  kFlange,
};
const char* JointErrorModelName(JointErrorModel model);
StatusOr<JointErrorModel> ParseJointErrorModel(const std::string& name);

struct JointErrorOptions {
  JointErrorModel model = JointErrorModel::kThesis;
  // Tolerances, step and restarts of the IK. The branch policy is always
  // kRequireSeed and the window is set per iteration.
  IkOptions ik = JointErrorIkOptions();
  bool shrink_window = true;  // eq. 3.20; false: no window (joint limits only)
  FailedWaypointPolicy failed_policy = FailedWaypointPolicy::kKeepCommand;
  bool use_fallback_estimates = true;
  // q_hat within this of a window edge that lies inside the joint limits
  // counts as on the boundary (rad).
  double window_boundary_tolerance = 1e-7;

  Status Validate() const;
};

class JointErrorEstimator {
 public:
  // `model` (the nominal kinematics) must outlive the estimator.
  // Throws ContractViolation on invalid options.
  JointErrorEstimator(const KinematicModel& model, const Pose& flange_from_camera,
                      JointErrorOptions options = {});

  // The errors of run `iteration` (>= 1; the window of eq. 3.20 uses it).
  // Invalid input (a Status): different numbers of waypoints and
  // deviations, or a reference joint vector of the wrong size or outside
  // the limits. Per-waypoint problems are reported in the result.
  // kFlange needs `run_joints`, the joints the run reached at each waypoint
  // (within the limits).
  StatusOr<JointErrors> Estimate(const std::vector<JointVector>& reference_joints,
                                 const std::vector<CameraDeviation>& deviations, int iteration,
                                 const std::vector<JointVector>* run_joints = nullptr) const;

  // T_W_Cgt[i] = FK(q_gt[i]) * T_F_C.
  Pose WorldFromReferenceCamera(const JointVector& reference_joints) const;
  // T*_W_F of M37-M38 for one waypoint.
  Pose TargetFlangePose(const JointVector& reference_joints,
                        const CameraDeviation& deviation) const;
  // The Jacobian pseudo-inverse shortcut for small errors (see the top).
  JointVector SmallErrorJointError(const JointVector& reference_joints,
                                   const CameraDeviation& deviation) const;
  // Joint-space covariance J_x Sigma_x J_x^T, J_x the derivative of the
  // shortcut with respect to the odometry parameters [t; theta] (central
  // differences). Empty when the deviation has no covariance
  // (CameraDeviation::has_covariance).
  std::optional<Eigen::MatrixXd> JointCovariance(const JointVector& reference_joints,
                                                 const CameraDeviation& deviation) const;

 private:
  struct Single {
    JointVector q_hat;
    WaypointErrorStatus status = WaypointErrorStatus::kOk;
    std::string message;
  };
  Single EstimateOne(const JointVector& reference_joints, const CameraDeviation& deviation,
                     int iteration, const JointVector* run_joints) const;
  // The steps of EstimateOne(); the bool ones return true when the waypoint
  // failed, with `out` saying why.
  static bool RejectDeviation(const CameraDeviation& deviation, Single* out);
  IkResult SolveWaypoint(const JointVector& reference_joints, const CameraDeviation& deviation,
                         int iteration, const JointVector* run_joints, double* window) const;
  bool OnWindowBoundary(const JointVector& seed, const JointVector& q, double window,
                        Single* out) const;
  bool ConfigurationChanged(const JointVector& seed, const JointVector& q, bool flange,
                            int restarts, Single* out) const;

  const KinematicModel& model_;
  Pose flange_from_camera_;
  JointErrorOptions options_;
};

}  // namespace vilc
