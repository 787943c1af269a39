#pragma once

// Safety projection of every learning update (DESIGN.md "Safety",
// docs/method.md M51). Given the command u_j of the last run (which the robot
// executed, so it is taken as safe) and a candidate u', the projection
// returns u_{j+1} with, element by element (waypoint i, joint k),
//
//   |u_{j+1} - u_j| <= max_step_k                                   (step per run)
//   min(lower_k + margin, u_j) <= u_{j+1} <= max(upper_k - margin, u_j)   (limits)
//   |v_i| <= max(vmax_k, |v_i(u_j)|),   v_i = (u[i] - u[i-1]) / dt_i            (velocity)
//   |a_i| <= max(amax_k, |a_i(u_j)|),   a_i = 2 (v_{i+1} - v_i) / (dt_i + dt_{i+1})
//
// The limits never push a command deeper into the margin than it already is,
// and the finite-difference velocity and acceleration of the waypoints (with
// the planned waypoint times) never rise above the limit or, where the last
// command already exceeded it, above that value. Steps 1-2 clip the
// candidate into the box; step 3 shrinks the change u_{j+1} - u_j of the
// waypoints involved in a violated velocity or acceleration constraint
// (halving up to 10 times, then zero), which terminates because u_j itself satisfies them.
// A non-finite candidate element keeps u_j.

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/robot/kinematic_model.h"
#include "vilc/util/range_check.h"
#include "vilc/util/status.h"

namespace vilc {

// What the projection (and the controller) did at one waypoint, as bits.
enum SafetyFlag : uint32_t {
  kFlagNone = 0,
  kFlagClampedStep = 1U << 0,            // the change was clipped to max_step
  kFlagClampedLimit = 1U << 1,           // clipped to the joint limits (with margin)
  kFlagScaledVelocity = 1U << 2,         // the change was shrunk for the velocity limit
  kFlagScaledAcceleration = 1U << 3,     // ... for the acceleration limit
  kFlagNonFiniteUpdate = 1U << 4,        // the law produced NaN/Inf: command kept
  kFlagKeptCommand = 1U << 5,            // no usable error: command kept
  kFlagFallbackEstimate = 1U << 6,       // the odometry fell back
  kFlagPreviousWaypointError = 1U << 7,  // the previous waypoint's error was used
  kFlagRolledBack = 1U << 8,             // divergence: back to the best command so far
  kFlagRefused = 1U << 9,                // the whole update was refused (bad input)
};
// "clamped_step", ... for every bit set.
std::vector<std::string> SafetyFlagNames(uint32_t flags);

// The accepted ranges (docs/ilc.md, "Ranges"). A step of a radian per run
// is no longer a correction of the same task; a margin of half a radian
// already takes most of a wrist's range.
inline constexpr ValueRange kMaxStepRange = PositiveRange(1.0, "rad per run");
inline constexpr ValueRange kLimitMarginRange = ClosedRange(0.0, 0.5, "rad");
// Infinity: no limit for that joint.
inline constexpr ValueRange kJointRateRange =
    PositiveRange(std::numeric_limits<double>::infinity());

struct SafetyOptions {
  double limit_margin = 0.01;    // rad (m): keep this far inside the joint limits
  double max_step = 0.05;        // rad (m) per waypoint and joint per run
  JointVector max_velocity;      // rad/s per joint; empty = not enforced
  JointVector max_acceleration;  // rad/s^2 per joint; empty = not enforced
  Status Validate() const;
};

class SafetyProjector {
 public:
  // `dt[i]` = t_i - t_{i-1} > 0 for i >= 1 (dt[0] is unused). Invalid input:
  // sizes, non-finite or inverted limits, non-positive times.
  static StatusOr<SafetyProjector> Create(const JointVector& lower, const JointVector& upper,
                                          const Eigen::VectorXd& dt, SafetyOptions options);

  // u_{j+1} from u_j (`current`) and the candidate (both N x n). `flags`
  // (N entries) gets the bits of what was done. Invalid input: wrong sizes,
  // or `current` not finite or outside the joint limits.
  StatusOr<Eigen::MatrixXd> Project(const Eigen::MatrixXd& current,
                                    const Eigen::MatrixXd& candidate,
                                    std::vector<uint32_t>* flags) const;

  // Ok when `next` satisfies every constraint above relative to `current`
  // (with a relative tolerance of 1e-9); otherwise says which one fails.
  Status Check(const Eigen::MatrixXd& current, const Eigen::MatrixXd& next) const;

  const SafetyOptions& options() const { return options_; }

 private:
  SafetyProjector(JointVector lower, JointVector upper, Eigen::VectorXd dt, SafetyOptions options)
      : lower_(std::move(lower)),
        upper_(std::move(upper)),
        dt_(std::move(dt)),
        options_(std::move(options)) {}
  // A violated velocity (kind 0, between waypoints index - 1 and index) or
  // acceleration (kind 1, around index) constraint.
  struct Violation {
    int kind = -1;
    Eigen::Index index = -1;
  };
  // The bounds of joint k per waypoint (with rounding slack), from `current`.
  struct Bounds {
    std::vector<double> velocity;      // empty = not enforced
    std::vector<double> acceleration;  // empty = not enforced
  };
  Bounds BoundsOf(const Eigen::MatrixXd& current, Eigen::Index k) const;
  void Violations(const Eigen::MatrixXd& next, Eigen::Index k, const Bounds& bounds,
                  std::vector<Violation>* out) const;
  // The steps of Project().
  Status CheckProjectInput(const Eigen::MatrixXd& current, const Eigen::MatrixXd& candidate) const;
  Eigen::MatrixXd ClipToBox(const Eigen::MatrixXd& current, const Eigen::MatrixXd& candidate,
                            std::vector<uint32_t>* flags) const;
  void ShrinkJoint(const Eigen::MatrixXd& current, Eigen::Index k, Eigen::MatrixXd* change,
                   Eigen::MatrixXd* next, std::vector<uint32_t>* flags) const;
  void GuardRounding(const Eigen::MatrixXd& current, Eigen::Index k, Eigen::MatrixXd* next) const;

  JointVector lower_;
  JointVector upper_;
  Eigen::VectorXd dt_;
  SafetyOptions options_;
};

}  // namespace vilc
