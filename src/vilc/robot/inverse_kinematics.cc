#include "vilc/robot/inverse_kinematics.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using SquareMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxJoints, kMaxJoints>;

// Damping bounds. Beyond kMaxDamping no step decreases the error: the attempt
// is stuck in a local minimum (typically on a joint limit) and is abandoned.
// Largest deviation of a target pose from a rigid motion.
constexpr double kTargetPoseTolerance = 1e-6;
constexpr double kMinDamping = 1e-12;
constexpr double kMaxDamping = 1e8;
// Joints without finite limits (continuous) are sampled within seed +- pi.
constexpr double kContinuousSampleHalfWidth = std::numbers::pi;
// Rejection-sampling budget for a restart on the seed's branch.
constexpr int kMaxBranchSamples = 64;
constexpr int kLocalRestarts = 4;
// An attempt whose error is still above kStallError (m and rad) after
// kStallIterations is abandoned: from a start in the right basin the error
// falls below it within a few iterations, so such an attempt is in a poor
// basin and a restart is cheaper than finishing it.
constexpr int kStallIterations = 30;
constexpr double kStallError = 1e-3;
constexpr double kLocalRestartRadius = 0.1;  // rad (m)

// The 6-D pose error of M15: translation difference and world-frame rotation
// vector taking the current orientation to the target.
Vector6 PoseError(const Pose& target, const Pose& current) {
  Vector6 e;
  e << target.translation() - current.translation(),
      LogSO3(target.linear() * current.linear().transpose());
  return e;
}

}  // namespace

Status IkOptions::Validate() const {
  if (max_iterations < 1) {
    return InvalidArgument("max_iterations must be at least 1, got {}", max_iterations);
  }
  if (max_iterations > kMaxIkIterations) {
    return InvalidArgument("max_iterations must be at most {}, got {}", kMaxIkIterations,
                           max_iterations);
  }
  for (const auto& [value, field] : {std::pair{position_tolerance, "position_tolerance"},
                                     {rotation_tolerance, "rotation_tolerance"},
                                     {max_step, "max_step"},
                                     {initial_damping, "initial_damping"}}) {
    if (!(value > 0.0)) {
      return InvalidArgument("{} must be positive, got {}", field, value);
    }
  }
  if (max_restarts < 0) {
    return InvalidArgument("max_restarts must not be negative, got {}", max_restarts);
  }
  if (max_restarts > kMaxIkRestarts) {
    return InvalidArgument("max_restarts must be at most {}, got {}", kMaxIkRestarts, max_restarts);
  }
  for (const auto& [value, field] :
       {std::pair{search_window, "search_window"}, {limit_margin, "limit_margin"}}) {
    if (!(value >= 0.0)) {
      return InvalidArgument("{} must not be negative, got {}", field, value);
    }
  }
  return Status::Ok();
}

double ShrinkingSearchWindow(int iteration) {
  VILC_CHECK(iteration >= 0, "iteration {} must not be negative", iteration);
  return std::numbers::pi / (1.0 + 0.2 * iteration);
}

const char* IkStatusName(IkStatus status) {
  switch (status) {
    case IkStatus::kOk:
      return "ok";
    case IkStatus::kInvalidInput:
      return "invalid_input";
    case IkStatus::kSeedOutsideLimits:
      return "seed_outside_limits";
    case IkStatus::kUnreachable:
      return "unreachable";
    case IkStatus::kNotConverged:
      return "not_converged";
  }
  return "unknown";
}

IkSolver::IkSolver(const KinematicModel& model, IkOptions options, const Pose& flange_from_tool)
    : model_(model), options_(options), flange_from_tool_(flange_from_tool) {
  const Status status = options_.Validate();
  VILC_CHECK(status.ok(), "invalid IK options: {}", status.message());
  VILC_CHECK(IsValidPose(flange_from_tool_), "flange_from_tool must be a rigid motion");
}

Status IkSolver::ValidateInput(const Pose& base_from_tool, const JointVector& seed) const {
  if (!IsValidPose(base_from_tool, kTargetPoseTolerance)) {
    return InvalidArgument("the target pose is not a finite rigid motion");
  }
  return model_.CheckJoints(seed);
}

// Revolute joints with a range over 2 pi (IRB 120 axis 6: +-400 deg) reach
// the same pose at q + 2 pi k; return the representative nearest the seed.
JointVector IkSolver::NearestEquivalent(JointVector q, const JointVector& seed,
                                        const Box& box) const {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  for (int i = 0; i < q.size(); ++i) {
    if (model_.joints()[i].type != JointType::kRevolute) {
      continue;
    }
    const double turns = std::round((seed[i] - q[i]) / kTwoPi);
    const double shifted = q[i] + turns * kTwoPi;
    if (turns != 0.0 && shifted >= box.lower[i] && shifted <= box.upper[i]) {
      q[i] = shifted;
    }
  }
  return q;
}

IkSolver::Box IkSolver::SearchBox(const JointVector& seed) const {
  Box box{model_.lower_limits().array() + options_.limit_margin,
          model_.upper_limits().array() - options_.limit_margin};
  if (options_.search_window > 0.0) {
    box.lower = box.lower.cwiseMax((seed.array() - options_.search_window).matrix());
    box.upper = box.upper.cwiseMin((seed.array() + options_.search_window).matrix());
  }
  return box;
}

bool IkSolver::Converged(double position_error, double rotation_error) const {
  return position_error <= options_.position_tolerance &&
         rotation_error <= options_.rotation_tolerance;
}

bool IkSolver::OnBranch(const JointVector& q, const std::optional<ArmConfiguration>& branch) const {
  if (!branch) {
    return true;
  }
  const std::optional<ArmConfiguration> here = SphericalWristConfiguration(model_, q);
  const auto same = [](int want, int have) { return want == 0 || have == want; };
  return here && same(branch->shoulder, here->shoulder) && same(branch->elbow, here->elbow) &&
         same(branch->wrist, here->wrist);
}

JointVector IkSolver::RandomStart(const Box& box, const JointVector& seed, int restart,
                                  const std::optional<ArmConfiguration>& branch,
                                  std::mt19937_64* rng) const {
  // The first restarts stay near the seed (half width 0.1, 0.2, 0.4, 0.8 rad):
  // a seeded descent that stalled on a joint limit usually has its solution
  // close by. Later restarts cover the whole box.
  const double radius = restart <= kLocalRestarts ? kLocalRestartRadius * std::pow(2.0, restart - 1)
                                                  : std::numeric_limits<double>::infinity();
  JointVector start = seed;
  for (int tries = 0; tries < kMaxBranchSamples; ++tries) {
    for (int i = 0; i < start.size(); ++i) {
      const double lo = std::max(
          std::isfinite(box.lower[i]) ? box.lower[i] : seed[i] - kContinuousSampleHalfWidth,
          seed[i] - radius);
      const double hi = std::min(
          std::isfinite(box.upper[i]) ? box.upper[i] : seed[i] + kContinuousSampleHalfWidth,
          seed[i] + radius);
      start[i] = std::uniform_real_distribution<double>(lo, hi)(*rng);
    }
    if (OnBranch(start, branch)) {
      break;
    }
  }
  return start;
}

IkSolver::Attempt IkSolver::Descend(const Pose& target, JointVector q, const Box& box,
                                    const std::optional<ArmConfiguration>& branch) const {
  Pose current;
  Jacobian J;
  model_.ToolPoseAndJacobian(q, flange_from_tool_, &current, &J);
  Vector6 e = PoseError(target, current);
  double lambda = options_.initial_damping;
  double growth = 2.0;
  Attempt attempt;
  for (int k = 0; k < options_.max_iterations; ++k) {
    attempt.iterations = k + 1;
    if (Converged(e.head<3>().norm(), e.tail<3>().norm())) {
      break;
    }
    if (k == kStallIterations && e.cwiseAbs().maxCoeff() > kStallError) {
      break;
    }
    // Damped normal equations (M16), solved by Cholesky (positive definite).
    const JointVector gradient = J.transpose() * e;
    SquareMatrix normal = J.transpose() * J;
    normal.diagonal().array() += lambda;
    JointVector dq = normal.llt().solve(gradient);
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > options_.max_step) {
      dq *= options_.max_step / largest;  // keep the direction, limit the length (M17)
    }
    const JointVector candidate = (q + dq).cwiseMax(box.lower).cwiseMin(box.upper);
    dq = candidate - q;
    Pose candidate_pose;
    Jacobian candidate_J;
    model_.ToolPoseAndJacobian(candidate, flange_from_tool_, &candidate_pose, &candidate_J);
    const Vector6 candidate_e = PoseError(target, candidate_pose);
    // Gain ratio of actual to predicted decrease of |e|^2 / 2 (M18); the
    // damping follows Nielsen's rule, which adapts smoothly instead of by
    // factors of ten and so keeps converging in the curved, ill-conditioned
    // valleys near singularities.
    const double predicted = dq.dot(gradient) - 0.5 * (J * dq).squaredNorm();
    const double actual = 0.5 * (e.squaredNorm() - candidate_e.squaredNorm());
    // A step onto another arm branch counts as a failed step (smaller,
    // more gradient-like steps follow).
    const double rho = predicted > 0.0 && OnBranch(candidate, branch) ? actual / predicted : -1.0;
    if (rho > 0.0) {
      q = candidate;
      e = candidate_e;
      J = candidate_J;
      lambda =
          std::max(lambda * std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)), kMinDamping);
      growth = 2.0;
    } else {
      lambda *= growth;
      growth *= 2.0;
      if (lambda > kMaxDamping) {
        break;
      }
    }
  }
  attempt.q = q;
  attempt.position_error = e.head<3>().norm();
  attempt.rotation_error = e.tail<3>().norm();
  attempt.converged = Converged(attempt.position_error, attempt.rotation_error);
  return attempt;
}

IkResult IkSolver::Solve(const Pose& base_from_tool, const JointVector& seed) const {
  IkResult result;
  if (Status status = ValidateInput(base_from_tool, seed); !status.ok()) {
    result.status = IkStatus::kInvalidInput;
    result.message = status.message();
    return result;
  }
  result.q = seed;
  if (Status status = model_.CheckLimits(seed, options_.limit_margin); !status.ok()) {
    result.status = IkStatus::kSeedOutsideLimits;
    result.message = "seed: " + status.message();
    return result;
  }
  // Fast rejection (M19): the flange origin can be at most ReachBound() from
  // joint 1's axis point, whatever the joint values.
  const Eigen::Vector3d shoulder = model_.joints().front().parent_from_joint.translation();
  const Eigen::Vector3d flange_target =
      (base_from_tool * flange_from_tool_.inverse()).translation();
  const double distance = (flange_target - shoulder).norm();
  if (distance > model_.ReachBound()) {
    result.status = IkStatus::kUnreachable;
    result.message = fmt::format(
        "the flange target is {:.4f} m from joint 1, beyond the reach "
        "bound {:.4f} m",
        distance, model_.ReachBound());
    return result;
  }

  const Box box = SearchBox(seed);
  const std::optional<ArmConfiguration> seed_branch =
      options_.branch_policy == IkBranchPolicy::kAny ? std::nullopt
                                                     : SphericalWristConfiguration(model_, seed);
  // Attempt plan: seeded descents first (on the seed's branch, then free for
  // kPreferSeed), then random restarts.
  std::vector<std::optional<ArmConfiguration>> seeded = {seed_branch};
  if (options_.branch_policy == IkBranchPolicy::kPreferSeed && seed_branch) {
    seeded.push_back(std::nullopt);
  }
  const std::optional<ArmConfiguration> restart_branch =
      options_.branch_policy == IkBranchPolicy::kRequireSeed ? seed_branch : std::nullopt;
  std::mt19937_64 rng(options_.random_seed);
  Attempt best;
  best.position_error = std::numeric_limits<double>::infinity();
  const int attempts = static_cast<int>(seeded.size()) + options_.max_restarts;
  for (int index = 0; index < attempts; ++index) {
    const bool from_seed = index < static_cast<int>(seeded.size());
    const std::optional<ArmConfiguration>& branch = from_seed ? seeded[index] : restart_branch;
    const int restart = index - static_cast<int>(seeded.size()) + 1;
    const JointVector start = from_seed ? seed : RandomStart(box, seed, restart, branch, &rng);
    const Attempt attempt = Descend(base_from_tool, start, box, branch);
    result.iterations += attempt.iterations;
    result.restarts = from_seed ? 0 : restart;
    if (attempt.position_error + attempt.rotation_error <
        best.position_error + best.rotation_error) {
      best = attempt;
    }
    if (attempt.converged) {
      break;
    }
  }
  result.q = NearestEquivalent(best.q, seed, box);
  result.position_error = best.position_error;
  result.rotation_error = best.rotation_error;
  if (best.converged) {
    result.status = IkStatus::kOk;
    return result;
  }
  result.status = IkStatus::kNotConverged;
  result.message = fmt::format(
      "no solution within tolerance after {} restarts ({} iterations); best position error "
      "{:.3g} m, rotation error {:.3g} rad - the pose may be unreachable within the limits",
      result.restarts, result.iterations, best.position_error, best.rotation_error);
  return result;
}

}  // namespace vilc
