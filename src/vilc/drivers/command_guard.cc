#include "vilc/drivers/command_guard.h"

#include <cmath>
#include <utility>

#include <fmt/format.h>

namespace vilc {

StatusOr<CommandGuard> CommandGuard::Create(const KinematicModel& robot, double speed_cap,
                                            double limit_margin) {
  CommandLimits limits;
  for (const Joint& joint : robot.joints()) {
    limits.joint_names.push_back(joint.name);
  }
  limits.lower = robot.lower_limits();
  limits.upper = robot.upper_limits();
  limits.max_velocity = robot.max_velocities();
  limits.limit_margin = limit_margin;
  limits.speed_cap = speed_cap;
  return Create(std::move(limits));
}

StatusOr<CommandGuard> CommandGuard::Create(CommandLimits limits) {
  const Eigen::Index n = limits.lower.size();
  if (n < 1 || limits.upper.size() != n || limits.max_velocity.size() != n ||
      static_cast<Eigen::Index>(limits.joint_names.size()) != n) {
    return InvalidArgument("command limits: {} lower, {} upper, {} velocity limits and {} names", n,
                           limits.upper.size(), limits.max_velocity.size(),
                           limits.joint_names.size());
  }
  if (!std::isfinite(limits.speed_cap) || limits.speed_cap <= 0.0 || limits.speed_cap > 1.0) {
    return InvalidArgument("speed_cap {} is outside (0, 1]", limits.speed_cap);
  }
  if (!std::isfinite(limits.limit_margin) || limits.limit_margin < 0.0) {
    return InvalidArgument("limit margin {} must be finite and >= 0", limits.limit_margin);
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    const double range = limits.upper[k] - limits.lower[k];
    if (!(range > 2.0 * limits.limit_margin) || !(limits.max_velocity[k] > 0.0)) {
      return InvalidArgument("joint {} ({}): range [{}, {}] with margin {}, velocity limit {}",
                             k + 1, limits.joint_names[static_cast<size_t>(k)], limits.lower[k],
                             limits.upper[k], limits.limit_margin, limits.max_velocity[k]);
    }
  }
  return CommandGuard(std::move(limits));
}

std::string CommandGuard::JointLabel(int k) const {
  return fmt::format("joint {} ({})", k + 1, limits_.joint_names[static_cast<size_t>(k)]);
}

Status CommandGuard::CheckWaypoints(const std::vector<JointVector>& commanded) const {
  const Eigen::Index n = limits_.lower.size();
  if (commanded.empty()) {
    return InvalidArgument("the command has no waypoints");
  }
  const double margin = limits_.limit_margin;
  for (size_t i = 0; i < commanded.size(); ++i) {
    const JointVector& q = commanded[i];
    if (q.size() != n) {
      return InvalidArgument("waypoint {}: {} joint values for a robot with {} joints", i, q.size(),
                             n);
    }
    for (Eigen::Index k = 0; k < n; ++k) {
      const int joint = static_cast<int>(k);
      if (!std::isfinite(q[k])) {
        return InvalidArgument("waypoint {}, {}: {} is not a finite position", i, JointLabel(joint),
                               q[k]);
      }
      if (q[k] < limits_.lower[k] + margin) {
        return InvalidArgument(
            "waypoint {}, {}: {:.6f} rad is below the lower limit {:.6f} rad (margin {} rad)", i,
            JointLabel(joint), q[k], limits_.lower[k], margin);
      }
      if (q[k] > limits_.upper[k] - margin) {
        return InvalidArgument(
            "waypoint {}, {}: {:.6f} rad is above the upper limit {:.6f} rad (margin {} rad)", i,
            JointLabel(joint), q[k], limits_.upper[k], margin);
      }
    }
  }
  return Status::Ok();
}

Status CommandGuard::CheckSpeed(double speed_override) const {
  if (!std::isfinite(speed_override) || speed_override <= 0.0) {
    return InvalidArgument("speed override {} is not a positive speed", speed_override);
  }
  if (speed_override > limits_.speed_cap) {
    return InvalidArgument("speed override {} is above the speed cap {}", speed_override,
                           limits_.speed_cap);
  }
  return Status::Ok();
}

Status CommandGuard::CheckJointSpeeds(const JointVector& joint_speed) const {
  const Eigen::Index n = limits_.max_velocity.size();
  if (joint_speed.size() != n) {
    return InvalidArgument("{} joint speeds for a robot with {} joints", joint_speed.size(), n);
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    const double allowed = limits_.speed_cap * limits_.max_velocity[k];
    if (!std::isfinite(joint_speed[k]) || joint_speed[k] < 0.0 || joint_speed[k] > allowed) {
      return InvalidArgument(
          "{}: speed {} rad/s is above the velocity limit {:.4f} rad/s x speed cap {} = {:.4f} "
          "rad/s",
          JointLabel(static_cast<int>(k)), joint_speed[k], limits_.max_velocity[k],
          limits_.speed_cap, allowed);
    }
  }
  return Status::Ok();
}

Status CommandGuard::CheckCommand(const std::vector<JointVector>& commanded,
                                  double speed_override) const {
  if (Status s = CheckSpeed(speed_override); !s.ok()) {
    return s;
  }
  return CheckWaypoints(commanded);
}

}  // namespace vilc
