#include "vilc/ilc/joint_error.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "vilc/geometry/so3.h"
#include "vilc/robot/arm_configuration.h"

namespace vilc {
namespace {

// Step of the central differences in the covariance propagation (m, rad).
constexpr double kCovarianceStep = 1e-6;
// Largest deviation of an observed rotation from orthonormality.
constexpr double kRotationTolerance = 1e-6;
// IK tolerances of the error calculation (m, rad) and its restarts after a
// failed seeded attempt (JointErrorIkOptions).
constexpr double kIkTolerance = 1e-12;
constexpr int kIkRestarts = 8;

// The covariance needs no check: one that is not finite counts as unknown
// (CameraDeviation::has_covariance).
bool IsFinite(const CameraDeviation& deviation) {
  return deviation.current_from_reference.linear().allFinite() &&
         deviation.current_from_reference.translation().allFinite();
}

// Components that are 0 (singular) on either side are not compared.
bool SameConfiguration(const ArmConfiguration& a, const ArmConfiguration& b) {
  const auto same = [](int x, int y) { return x == 0 || y == 0 || x == y; };
  return same(a.shoulder, b.shoulder) && same(a.elbow, b.elbow) && same(a.wrist, b.wrist);
}

}  // namespace

const char* WaypointErrorStatusName(WaypointErrorStatus status) {
  switch (status) {
    case WaypointErrorStatus::kOk:
      return "ok";
    case WaypointErrorStatus::kOdometryFallback:
      return "odometry_fallback";
    case WaypointErrorStatus::kOdometryFailed:
      return "odometry_failed";
    case WaypointErrorStatus::kIkFailed:
      return "ik_failed";
    case WaypointErrorStatus::kOnWindowBoundary:
      return "on_window_boundary";
    case WaypointErrorStatus::kConfigurationChanged:
      return "configuration_changed";
    case WaypointErrorStatus::kInvalidInput:
      return "invalid_input";
    case WaypointErrorStatus::kPreviousWaypointError:
      return "previous_waypoint_error";
  }
  return "unknown";
}

JointErrors JointErrors::FromErrors(const std::vector<JointVector>& errors) {
  JointErrors result;
  result.error = errors;
  result.observed.assign(errors.size(), JointVector());
  result.status.assign(errors.size(), WaypointErrorStatus::kOk);
  result.usable.assign(errors.size(), true);
  result.covariance.assign(errors.size(), std::nullopt);
  result.message.assign(errors.size(), "");
  return result;
}

IkOptions JointErrorIkOptions() {
  IkOptions options;
  options.position_tolerance = kIkTolerance;
  options.rotation_tolerance = kIkTolerance;
  options.max_restarts = kIkRestarts;
  options.branch_policy = IkBranchPolicy::kRequireSeed;
  return options;
}

Status JointErrorOptions::Validate() const {
  if (Status status = ik.Validate(); !status.ok()) {
    return Status(status.code(), "ik: " + status.message());
  }
  if (!(window_boundary_tolerance >= 0.0)) {
    return InvalidArgument("window_boundary_tolerance must be >= 0, got {}",
                           window_boundary_tolerance);
  }
  return Status::Ok();
}

JointErrorEstimator::JointErrorEstimator(const KinematicModel& model,
                                         const Pose& flange_from_camera, JointErrorOptions options)
    : model_(model), flange_from_camera_(flange_from_camera), options_(options) {
  const Status status = options_.Validate();
  VILC_CHECK(status.ok(), "invalid joint error options: {}", status.message());
  VILC_CHECK(IsValidPose(flange_from_camera_), "flange_from_camera must be a rigid transform");
  options_.ik.branch_policy = IkBranchPolicy::kRequireSeed;
}

Pose JointErrorEstimator::WorldFromReferenceCamera(const JointVector& reference_joints) const {
  return model_.FlangePose(reference_joints) * flange_from_camera_;
}

Pose JointErrorEstimator::TargetFlangePose(const JointVector& reference_joints,
                                           const CameraDeviation& deviation) const {
  const Pose world_from_current_camera =
      WorldFromReferenceCamera(reference_joints) * deviation.current_from_reference.inverse();
  return world_from_current_camera * flange_from_camera_.inverse();  // M38
}

JointVector JointErrorEstimator::SmallErrorJointError(const JointVector& reference_joints,
                                                      const CameraDeviation& deviation) const {
  const Pose target = TargetFlangePose(reference_joints, deviation);
  const Pose reference = model_.FlangePose(reference_joints);
  Vector6d pose_error;
  pose_error << target.translation() - reference.translation(),
      LogSO3(target.linear() * reference.linear().transpose());
  const Jacobian J = model_.GeometricJacobian(reference_joints);
  return J.completeOrthogonalDecomposition().solve(pose_error);
}

std::optional<Eigen::MatrixXd> JointErrorEstimator::JointCovariance(
    const JointVector& reference_joints, const CameraDeviation& deviation) const {
  if (!deviation.has_covariance()) {
    return std::nullopt;
  }
  // Parameters x = [t; theta], rotation = Exp(theta) (M31).
  const Pose& current_from_reference = deviation.current_from_reference;
  const Eigen::Vector3d theta = LogSO3(current_from_reference.linear());
  const auto shortcut = [&](const Vector6d& dx) {
    CameraDeviation perturbed = deviation;
    perturbed.current_from_reference.translation() =
        current_from_reference.translation() + dx.head<3>();
    perturbed.current_from_reference.linear() = ExpSO3(theta + dx.tail<3>());
    return SmallErrorJointError(reference_joints, perturbed);
  };
  const int n = model_.num_joints();
  Eigen::MatrixXd jacobian(n, 6);
  for (int k = 0; k < 6; ++k) {
    Vector6d step = Vector6d::Zero();
    step[k] = kCovarianceStep;
    jacobian.col(k) = (shortcut(step) - shortcut(-step)) / (2.0 * kCovarianceStep);
  }
  return Eigen::MatrixXd(jacobian * deviation.covariance * jacobian.transpose());
}

const char* JointErrorModelName(JointErrorModel model) {
  return model == JointErrorModel::kFlange ? "flange" : "thesis";
}

StatusOr<JointErrorModel> ParseJointErrorModel(const std::string& name) {
  if (name == "thesis") {
    return JointErrorModel::kThesis;
  }
  if (name == "flange") {
    return JointErrorModel::kFlange;
  }
  return InvalidArgument("joint error model '{}' is unknown (thesis | flange)", name);
}

bool JointErrorEstimator::RejectDeviation(const CameraDeviation& deviation, Single* out) {
  if (deviation.status == DeviationStatus::kFailed) {
    out->status = WaypointErrorStatus::kOdometryFailed;
    out->message = "odometry failed";
    return true;
  }
  if (!IsFinite(deviation) ||
      !IsRotationMatrix(deviation.current_from_reference.linear(), kRotationTolerance)) {
    out->status = WaypointErrorStatus::kInvalidInput;
    out->message = "odometry estimate is not finite or its rotation is not a rotation matrix";
    return true;
  }
  return false;
}

// kThesis (M37-M39): q_hat = IK(T*_W_F; seed q_gt, window w_j of eq. 3.20)
// with T*_W_F = T_W_Cgt T_Cj_Cgt^-1 T_F_C^-1.
// kFlange: T*_W_F = T_W_Cgt T_W_Cj^-1 FK(q_j) with T_W_Cj = T_W_Cgt T_Cj_Cgt^-1,
// i.e. T_W_Cgt T_Cj_Cgt T_W_Cgt^-1 FK(q_j), solved from q_j. The solution
// is the one the descent from q_j reaches: it may cross the wrist
// singularity (a continuous joint motion that changes the wrist's
// configuration label), and no eq. 3.20 window applies, since the mount can
// change by a large amount in any run. The controller's step limit bounds
// what the robot is asked to do. `window` gets the window used (0 = none).
IkResult JointErrorEstimator::SolveWaypoint(const JointVector& reference_joints,
                                            const CameraDeviation& deviation, int iteration,
                                            const JointVector* run_joints, double* window) const {
  const bool flange = run_joints != nullptr;
  IkOptions ik = options_.ik;
  *window = options_.shrink_window && !flange ? ShrinkingSearchWindow(iteration) : 0.0;
  ik.search_window = *window;
  if (flange) {
    ik.branch_policy = IkBranchPolicy::kPreferSeed;
  }
  const IkSolver solver(model_, ik);
  const JointVector& seed = flange ? *run_joints : reference_joints;
  Pose target = TargetFlangePose(reference_joints, deviation);
  if (flange) {
    const Pose world_from_reference = WorldFromReferenceCamera(reference_joints);
    target = world_from_reference * deviation.current_from_reference *
             world_from_reference.inverse() * model_.FlangePose(seed);
  }
  return solver.Solve(target, seed);
}

// q within window_boundary_tolerance of an edge of [seed - w, seed + w]
// that lies inside the joint limits: the solution is outside the window.
bool JointErrorEstimator::OnWindowBoundary(const JointVector& seed, const JointVector& q,
                                           double window, Single* out) const {
  if (!(window > 0.0)) {
    return false;
  }
  for (int k = 0; k < model_.num_joints(); ++k) {
    const double lower = seed[k] - window;
    const double upper = seed[k] + window;
    const double tol = options_.window_boundary_tolerance;
    if ((lower > model_.lower_limits()[k] && q[k] <= lower + tol) ||
        (upper < model_.upper_limits()[k] && q[k] >= upper - tol)) {
      out->status = WaypointErrorStatus::kOnWindowBoundary;
      out->message =
          fmt::format("joint {} on the search window boundary (+-{:.4f} rad)", k + 1, window);
      return true;
    }
  }
  return false;
}

// kThesis never leaves q_gt's arm configuration. kFlange: a descent from
// q_j may cross the wrist singularity, but a random restart that ends on
// another configuration means the pose is out of reach on q_j's branch
// within the limits (typically a wrist joint at its limit); commanding it
// would swing the wrist by pi, so the waypoint's error is not used.
bool JointErrorEstimator::ConfigurationChanged(const JointVector& seed, const JointVector& q,
                                               bool flange, int restarts, Single* out) const {
  const auto before = SphericalWristConfiguration(model_, seed);
  const auto after = SphericalWristConfiguration(model_, q);
  if ((!flange || restarts > 0) && before && after && !SameConfiguration(*before, *after)) {
    out->status = WaypointErrorStatus::kConfigurationChanged;
    out->message = flange ? fmt::format(
                                "the flange pose is reachable only on arm configuration {} (after "
                                "{} IK restarts), not on the run's {} within the joint limits",
                                after->ToString(), restarts, before->ToString())
                          : "arm configuration " + after->ToString() +
                                " differs from the reference " + before->ToString();
    return true;
  }
  return false;
}

JointErrorEstimator::Single JointErrorEstimator::EstimateOne(const JointVector& reference_joints,
                                                             const CameraDeviation& deviation,
                                                             int iteration,
                                                             const JointVector* run_joints) const {
  Single out;
  out.q_hat = reference_joints;
  if (RejectDeviation(deviation, &out)) {
    return out;
  }
  const bool flange = run_joints != nullptr;
  double window = 0.0;
  const IkResult solution =
      SolveWaypoint(reference_joints, deviation, iteration, run_joints, &window);
  if (!solution.ok()) {
    out.status = WaypointErrorStatus::kIkFailed;
    out.message = std::string("IK ") + IkStatusName(solution.status) + ": " + solution.message;
    return out;
  }
  const JointVector& seed = flange ? *run_joints : reference_joints;
  if (OnWindowBoundary(seed, solution.q, window, &out)) {
    return out;
  }
  // kFlange: of the copies of the IK's solution (whole turns, the flipped
  // wrist) the one on q_j's branch nearest q_j is the motion the camera error
  // asks for; a restart may have returned another.
  const JointVector q = flange ? NearestOnSeedBranch(model_, solution.q, seed) : solution.q;
  if (ConfigurationChanged(seed, q, flange, solution.restarts, &out)) {
    return out;
  }
  // kThesis: e = q_hat - q_gt (M40). kFlange: e = q_j - IK(T*_W_F),
  // reported as q_hat = q_gt + e.
  out.q_hat = flange ? JointVector(reference_joints + (seed - q)) : q;
  if (deviation.status == DeviationStatus::kFallback) {
    out.status = WaypointErrorStatus::kOdometryFallback;
    out.message = "odometry fell back";
  }
  return out;
}

StatusOr<JointErrors> JointErrorEstimator::Estimate(
    const std::vector<JointVector>& reference_joints,
    const std::vector<CameraDeviation>& deviations, int iteration,
    const std::vector<JointVector>* run_joints) const {
  if (reference_joints.size() != deviations.size() || reference_joints.empty()) {
    return InvalidArgument("{} reference waypoints but {} odometry results",
                           reference_joints.size(), deviations.size());
  }
  const bool flange = options_.model == JointErrorModel::kFlange;
  if (flange && (run_joints == nullptr || run_joints->size() != reference_joints.size())) {
    return InvalidArgument("the flange error model needs the joints of the run at every waypoint");
  }
  if (flange) {
    for (size_t i = 0; i < run_joints->size(); ++i) {
      if (Status status = model_.CheckJoints((*run_joints)[i]); !status.ok()) {
        return InvalidArgument("run waypoint {}: {}", i, status.message());
      }
    }
  }
  if (iteration < 1) {
    return InvalidArgument("iteration must be >= 1, got {}", iteration);
  }
  for (size_t i = 0; i < reference_joints.size(); ++i) {
    if (Status status = model_.CheckJoints(reference_joints[i]); !status.ok()) {
      return InvalidArgument("reference waypoint {}: {}", i, status.message());
    }
    if (Status status = model_.CheckLimits(reference_joints[i]); !status.ok()) {
      return InvalidArgument("reference waypoint {}: {}", i, status.message());
    }
  }
  const size_t count = reference_joints.size();
  const int n = model_.num_joints();
  JointErrors result;
  result.error.assign(count, JointVector::Zero(n));
  result.observed = reference_joints;
  result.status.assign(count, WaypointErrorStatus::kOk);
  result.usable.assign(count, false);
  result.covariance.assign(count, std::nullopt);
  result.message.assign(count, "");
  for (size_t i = 0; i < count; ++i) {
    Single one = EstimateOne(reference_joints[i], deviations[i], iteration,
                             flange ? &(*run_joints)[i] : nullptr);
    result.status[i] = one.status;
    result.message[i] = one.message;
    const bool estimated =
        one.status == WaypointErrorStatus::kOk ||
        (one.status == WaypointErrorStatus::kOdometryFallback && options_.use_fallback_estimates);
    if (estimated) {
      result.observed[i] = one.q_hat;
      result.error[i] = one.q_hat - reference_joints[i];  // M40
      result.usable[i] = true;
      result.covariance[i] = JointCovariance(reference_joints[i], deviations[i]);
    } else if (options_.failed_policy == FailedWaypointPolicy::kPreviousWaypoint && i > 0 &&
               result.usable[i - 1]) {
      // The thesis reuses the previous waypoint's estimate; the status says so.
      result.error[i] = result.error[i - 1];
      result.covariance[i] = result.covariance[i - 1];
      result.usable[i] = true;
      result.message[i] = std::string(WaypointErrorStatusName(one.status)) + " (" + one.message +
                          "); using the error of waypoint " + std::to_string(i - 1);
      result.status[i] = WaypointErrorStatus::kPreviousWaypointError;
    }
  }
  return result;
}

}  // namespace vilc
