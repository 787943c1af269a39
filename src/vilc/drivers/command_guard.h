#pragma once

// The last check before a command leaves vilc for a robot controller
// (docs/design.md, "drivers"; docs/hardware.md). The learning loop already
// projects every update into the limits (ilc/safety.h); a driver checks the
// command again, because a command may come from elsewhere (a resumed or
// edited session, the files in a run directory) and a controller takes what
// it is sent. A command passes when:
//
//   - it has at least one waypoint and every waypoint the robot's joint count;
//   - every value is finite and inside [lower_k + margin, upper_k - margin];
//   - the speed override asked for is in (0, speed_cap];
//   - every joint speed the program asks for is at most speed_cap * vmax_k.
//
// Nothing is clipped here: a command that fails is refused whole, naming the
// waypoint, the joint and the limit it breaks.

#include <string>
#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

struct CommandLimits {
  std::vector<std::string> joint_names;
  JointVector lower;          // rad (m)
  JointVector upper;          // rad (m)
  JointVector max_velocity;   // rad/s (m/s)
  double limit_margin = 0.0;  // rad (m): kept inside the limits
  double speed_cap = 1.0;     // (0, 1]: the largest speed override allowed
};

class CommandGuard {
 public:
  // The robot's limits with `limit_margin` >= 0 (smaller than half of every
  // joint's range) and `speed_cap` in (0, 1].
  static StatusOr<CommandGuard> Create(const KinematicModel& robot, double speed_cap,
                                       double limit_margin = 0.0);
  static StatusOr<CommandGuard> Create(CommandLimits limits);

  const CommandLimits& limits() const { return limits_; }

  // The waypoints: count, size, finite, inside the limits with the margin.
  Status CheckWaypoints(const std::vector<JointVector>& commanded) const;
  // A speed override (fraction of the robot's maximum speed) in (0, speed_cap].
  Status CheckSpeed(double speed_override) const;
  // The joint speeds a program asks for (rad/s per joint, e.g. the speed of
  // a joint move's leading axis for every joint): at most speed_cap * vmax_k.
  Status CheckJointSpeeds(const JointVector& joint_speed) const;
  // All of the above for a run: its waypoints and the speed override.
  Status CheckCommand(const std::vector<JointVector>& commanded, double speed_override) const;

 private:
  explicit CommandGuard(CommandLimits limits) : limits_(std::move(limits)) {}
  std::string JointLabel(int k) const;

  CommandLimits limits_;
};

}  // namespace vilc
