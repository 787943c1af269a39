#pragma once

// Time parameterization of joint waypoints (thesis 2.3.2, docs/method.md):
// one-dimensional point-to-point profiles (trapezoidal velocity, quintic
// polynomial) and multi-waypoint joint trajectories under joint velocity and
// acceleration limits scaled by a speed override, as a robot controller's
// "speed %" setting does (the thesis ran 10, 20, 30 and 40 %).
//
// Two ways to pass the waypoints:
//  - stop-and-go: every segment is one synchronized point-to-point move (all
//    joints start and stop together, straight line in joint space), so the
//    robot is at rest at each waypoint;
//  - fly-by: a C2 piecewise quintic through the waypoints, with velocities at
//    interior waypoints from the neighbouring segments. The robot passes the
//    waypoints moving, which is what makes a camera triggered at a waypoint
//    see dynamic effects (thesis 4.1.5, Table 4.7).

#include <optional>
#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

// Trapezoidal velocity profile for a move of `distance` >= 0: accelerate at
// a_max to v_max, cruise, decelerate; triangular when the move is too short
// to reach v_max (then the peak velocity is sqrt(distance * a_max)).
class TrapezoidalProfile {
 public:
  // Invalid input: negative distance, non-positive or non-finite limits.
  static StatusOr<TrapezoidalProfile> Create(double distance, double max_velocity,
                                             double max_acceleration);
  double duration() const { return duration_; }
  double peak_velocity() const { return peak_velocity_; }
  double Position(double t) const;
  double Velocity(double t) const;
  double Acceleration(double t) const;

 private:
  TrapezoidalProfile(double distance, double peak_velocity, double acceleration);
  double distance_ = 0.0;
  double peak_velocity_ = 0.0;
  double acceleration_ = 0.0;
  double ramp_time_ = 0.0;
  double duration_ = 0.0;
};

// Quintic rest-to-rest profile s(t) = d (10 tau^3 - 15 tau^4 + 6 tau^5),
// tau = t / T: zero velocity and acceleration at both ends. Peak velocity
// 15 d / (8 T), peak acceleration 10 d / (sqrt(3) T^2).
class QuinticProfile {
 public:
  // Shortest duration that keeps the peaks within the limits.
  static StatusOr<QuinticProfile> Create(double distance, double max_velocity,
                                         double max_acceleration);
  static double MinimumDuration(double distance, double max_velocity, double max_acceleration);
  QuinticProfile(double distance, double duration);

  double duration() const { return duration_; }
  double Position(double t) const;
  double Velocity(double t) const;
  double Acceleration(double t) const;

 private:
  double distance_ = 0.0;
  double duration_ = 0.0;
};

enum class TimingProfile {
  kTrapezoidalStopAndGo,
  kQuinticStopAndGo,
  kQuinticFlyBy,
};

struct TimingOptions {
  TimingProfile profile = TimingProfile::kQuinticFlyBy;
  double speed_override = 1.0;  // (0, 1]: scales the velocity limits
  // Acceleration limits scale linearly with the override by default (the
  // thesis' trial times, Table 4.8, fall nearly as 1 / override); true
  // scales them with its square, which makes the override a pure time
  // scaling of the same trajectory.
  bool scale_acceleration_quadratically = false;

  Status Validate() const;
};

// State of every joint at one time.
struct JointState {
  double time = 0.0;
  JointVector position;
  JointVector velocity;
  JointVector acceleration;
};

// A timed joint trajectory; Sample() is valid on [0, duration()].
class JointTrajectory {
 public:
  double duration() const { return times_.back(); }
  // Waypoint times, positions, velocities and accelerations.
  const std::vector<JointState>& waypoints() const { return waypoints_; }
  JointState Sample(double t) const;

 private:
  friend StatusOr<JointTrajectory> TimeParameterize(const std::vector<JointVector>&,
                                                    const JointVector&, const JointVector&,
                                                    const TimingOptions&);
  friend class TrajectoryTiming;  // the steps of TimeParameterize (trajectory.cc)
  struct Segment {
    double duration = 0.0;
    // Quintic segments: per joint q(t) = sum_k c_k t^k, t from the segment start.
    Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxJoints, 6> coefficients;
    // Trapezoidal segments: q(t) = start + delta * s(t), s from 0 to 1.
    std::optional<TrapezoidalProfile> profile;
    JointVector start;
    JointVector delta;
  };
  JointState SampleSegment(size_t index, double local_time) const;
  std::vector<double> times_;
  std::vector<Segment> segments_;
  std::vector<JointState> waypoints_;
};

// Times `waypoints` (at least two) under |qd| <= override * max_velocity and
// |qdd| <= override * max_acceleration (or override^2, see TimingOptions).
StatusOr<JointTrajectory> TimeParameterize(const std::vector<JointVector>& waypoints,
                                           const JointVector& max_velocity,
                                           const JointVector& max_acceleration,
                                           const TimingOptions& options);

// The largest |qd_j| / limit_j and |qdd_j| / limit_j over the trajectory,
// sampled every `step` seconds (1 = at the limit).
struct LimitUsage {
  double velocity = 0.0;
  double acceleration = 0.0;
};
LimitUsage MeasureLimitUsage(const JointTrajectory& trajectory, const JointVector& max_velocity,
                             const JointVector& max_acceleration, double step);

}  // namespace vilc
