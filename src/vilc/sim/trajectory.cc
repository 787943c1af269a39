#include "vilc/sim/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vilc {
namespace {

// 10 / sqrt(3): peak |s''| of the quintic rest-to-rest profile times T^2 / d.
constexpr double kQuinticPeakAcceleration = 5.773502691896258;
constexpr double kQuinticPeakVelocity = 15.0 / 8.0;
// Fly-by timing: limit checks per segment and rounds of segment stretching.
constexpr int kSamplesPerSegment = 24;
constexpr int kStretchRounds = 30;
// A segment is stretched when it uses more than 1 + this of a limit.
constexpr double kStretchTolerance = 1e-9;
// Sampling step of the final limit check (s) and the relative margin of
// the uniform time scaling that follows it.
constexpr double kUsageStep = 1e-3;
constexpr double kScaleMargin = 1e-9;

bool PositiveFinite(double x) { return std::isfinite(x) && x > 0.0; }

// Quintic Hermite coefficients on [0, T] for end states (p, v, a).
Eigen::Matrix<double, 1, 6> HermiteQuintic(double p0, double v0, double a0, double p1, double v1,
                                           double a1, double T) {
  const double d = p1 - p0;
  const double T2 = T * T;
  Eigen::Matrix<double, 1, 6> c;
  c << p0, v0, 0.5 * a0,
      (20.0 * d - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T2 * T),
      (-30.0 * d + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T2 * T2),
      (12.0 * d - 6.0 * (v1 + v0) * T - (a0 - a1) * T2) / (2.0 * T2 * T2 * T);
  return c;
}

// Value, first and second derivative of sum_k c_k t^k.
Eigen::Vector3d EvaluatePolynomial(const Eigen::Matrix<double, 1, 6>& c, double t) {
  Eigen::Vector3d pva = Eigen::Vector3d::Zero();
  double power = 1.0;  // t^k
  for (int k = 0; k < 6; ++k) {
    pva[0] += c[k] * power;
    if (k + 1 < 6) {
      pva[1] += (k + 1) * c[k + 1] * power;
    }
    if (k + 2 < 6) {
      pva[2] += (k + 2) * (k + 1) * c[k + 2] * power;
    }
    power *= t;
  }
  return pva;
}

}  // namespace

// ---------------------------------------------------------------- profiles

TrapezoidalProfile::TrapezoidalProfile(double distance, double peak_velocity, double acceleration)
    : distance_(distance), peak_velocity_(peak_velocity), acceleration_(acceleration) {
  if (distance_ > 0.0) {
    ramp_time_ = peak_velocity_ / acceleration_;
    duration_ = distance_ / peak_velocity_ + ramp_time_;
  }
}

StatusOr<TrapezoidalProfile> TrapezoidalProfile::Create(double distance, double max_velocity,
                                                        double max_acceleration) {
  if (!std::isfinite(distance) || distance < 0.0 || !PositiveFinite(max_velocity) ||
      !PositiveFinite(max_acceleration)) {
    return InvalidArgument(
        "trapezoidal profile needs distance >= 0 and positive finite limits "
        "(distance {}, velocity {}, acceleration {})",
        distance, max_velocity, max_acceleration);
  }
  // Triangular when v_max is not reached: peak^2 / a = distance.
  const double peak = std::min(max_velocity, std::sqrt(distance * max_acceleration));
  return TrapezoidalProfile(distance, peak, max_acceleration);
}

double TrapezoidalProfile::Position(double t) const {
  if (distance_ <= 0.0) {
    return 0.0;
  }
  t = std::clamp(t, 0.0, duration_);
  if (t < ramp_time_) {
    return 0.5 * acceleration_ * t * t;
  }
  if (t > duration_ - ramp_time_) {
    const double r = duration_ - t;
    return distance_ - 0.5 * acceleration_ * r * r;
  }
  return 0.5 * acceleration_ * ramp_time_ * ramp_time_ + peak_velocity_ * (t - ramp_time_);
}

double TrapezoidalProfile::Velocity(double t) const {
  if (distance_ <= 0.0 || t <= 0.0 || t >= duration_) {
    return 0.0;
  }
  return std::min({peak_velocity_, acceleration_ * t, acceleration_ * (duration_ - t)});
}

double TrapezoidalProfile::Acceleration(double t) const {
  if (distance_ <= 0.0 || t <= 0.0 || t >= duration_) {
    return 0.0;
  }
  if (t < ramp_time_) {
    return acceleration_;
  }
  return t > duration_ - ramp_time_ ? -acceleration_ : 0.0;
}

double QuinticProfile::MinimumDuration(double distance, double max_velocity,
                                       double max_acceleration) {
  return std::max(kQuinticPeakVelocity * distance / max_velocity,
                  std::sqrt(kQuinticPeakAcceleration * distance / max_acceleration));
}

StatusOr<QuinticProfile> QuinticProfile::Create(double distance, double max_velocity,
                                                double max_acceleration) {
  if (!std::isfinite(distance) || distance < 0.0 || !PositiveFinite(max_velocity) ||
      !PositiveFinite(max_acceleration)) {
    return InvalidArgument("quintic profile needs distance >= 0 and positive finite limits");
  }
  return QuinticProfile(distance, MinimumDuration(distance, max_velocity, max_acceleration));
}

QuinticProfile::QuinticProfile(double distance, double duration)
    : distance_(distance), duration_(duration) {}

double QuinticProfile::Position(double t) const {
  if (duration_ <= 0.0) {
    return distance_;
  }
  const double tau = std::clamp(t / duration_, 0.0, 1.0);
  return distance_ * tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
}

double QuinticProfile::Velocity(double t) const {
  if (duration_ <= 0.0 || t <= 0.0 || t >= duration_) {
    return 0.0;
  }
  const double tau = t / duration_;
  return distance_ / duration_ * 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
}

double QuinticProfile::Acceleration(double t) const {
  if (duration_ <= 0.0 || t <= 0.0 || t >= duration_) {
    return 0.0;
  }
  const double tau = t / duration_;
  return distance_ / (duration_ * duration_) * 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau);
}

Status TimingOptions::Validate() const {
  if (!(speed_override > 0.0 && speed_override <= 1.0)) {
    return InvalidArgument("speed_override {} must be in (0, 1]", speed_override);
  }
  return Status::Ok();
}

// ------------------------------------------------------------- trajectory

namespace {

struct ScaledLimits {
  JointVector velocity;
  JointVector acceleration;
};

// Straight-line synchronized move q0 -> q1: s in [0, 1] with
// |dq_j| s' <= v_j and |dq_j| s'' <= a_j, so s' <= min_j v_j / |dq_j| etc.
std::pair<double, double> PathLimits(const JointVector& delta, const ScaledLimits& limits) {
  double v = std::numeric_limits<double>::infinity();
  double a = std::numeric_limits<double>::infinity();
  for (int j = 0; j < delta.size(); ++j) {
    if (std::abs(delta[j]) > 0.0) {
      v = std::min(v, limits.velocity[j] / std::abs(delta[j]));
      a = std::min(a, limits.acceleration[j] / std::abs(delta[j]));
    }
  }
  return {v, a};
}

// Fly-by velocity at an interior waypoint from the mean velocities of the
// segments before (m0) and after (m1): their harmonic mean when both have
// the same sign (monotone, Fritsch-Carlson), zero at a reversal.
double FlyByVelocity(double m0, double m1) {
  if (m0 * m1 <= 0.0) {
    return 0.0;
  }
  return 2.0 * m0 * m1 / (m0 + m1);
}

}  // namespace

JointState JointTrajectory::SampleSegment(size_t index, double local_time) const {
  const Segment& segment = segments_[index];
  const int n = static_cast<int>(segment.start.size());
  JointState state;
  state.time = times_[index] + local_time;
  state.position.resize(n);
  state.velocity.resize(n);
  state.acceleration.resize(n);
  if (segment.profile) {
    const double s = segment.profile->Position(local_time);
    state.position = segment.start + s * segment.delta;
    state.velocity = segment.profile->Velocity(local_time) * segment.delta;
    state.acceleration = segment.profile->Acceleration(local_time) * segment.delta;
    return state;
  }
  for (int j = 0; j < n; ++j) {
    const Eigen::Vector3d pva = EvaluatePolynomial(segment.coefficients.row(j), local_time);
    state.position[j] = pva[0];
    state.velocity[j] = pva[1];
    state.acceleration[j] = pva[2];
  }
  return state;
}

JointState JointTrajectory::Sample(double t) const {
  t = std::clamp(t, 0.0, duration());
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  const size_t index =
      std::min(static_cast<size_t>(std::max<std::ptrdiff_t>(it - times_.begin() - 1, 0)),
               segments_.size() - 1);
  return SampleSegment(index, t - times_[index]);
}

namespace {

Status CheckInput(const std::vector<JointVector>& waypoints, const JointVector& max_velocity,
                  const JointVector& max_acceleration, const TimingOptions& options) {
  if (Status status = options.Validate(); !status.ok()) {
    return status;
  }
  if (waypoints.size() < 2) {
    return InvalidArgument("a trajectory needs at least 2 waypoints, got {}", waypoints.size());
  }
  const int n = static_cast<int>(max_velocity.size());
  if (max_acceleration.size() != n) {
    return InvalidArgument("{} velocity limits but {} acceleration limits", n,
                           max_acceleration.size());
  }
  for (int j = 0; j < n; ++j) {
    if (!PositiveFinite(max_velocity[j]) || !PositiveFinite(max_acceleration[j])) {
      return InvalidArgument(
          "joint {}: velocity and acceleration limits must be positive and "
          "finite",
          j + 1);
    }
  }
  for (size_t i = 0; i < waypoints.size(); ++i) {
    if (waypoints[i].size() != n || !waypoints[i].allFinite()) {
      return InvalidArgument("waypoint {} must have {} finite joint values", i, n);
    }
  }
  return Status::Ok();
}

}  // namespace

// The steps of TimeParameterize on the trajectory under construction.
class TrajectoryTiming {
 public:
  TrajectoryTiming(const std::vector<JointVector>& waypoints, const ScaledLimits& limits,
                   const TimingOptions& options, JointTrajectory* trajectory)
      : waypoints_(waypoints),
        limits_(limits),
        options_(options),
        trajectory_(*trajectory),
        segments_(waypoints.size() - 1),
        n_(static_cast<int>(limits.velocity.size())) {
    trajectory_.segments_.resize(segments_);
  }

  // Stop-and-go: one synchronized rest-to-rest move per segment, the path
  // parameter s in [0, 1] limited by s' <= v, s'' <= a of PathLimits:
  // trapezoidal or quintic (minimum duration), and the fly-by start T = 1 / v.
  std::vector<double> InitialDurations() {
    std::vector<double> durations(segments_);
    for (size_t i = 0; i < segments_; ++i) {
      JointTrajectory::Segment& seg = trajectory_.segments_[i];
      seg.start = waypoints_[i];
      seg.delta = waypoints_[i + 1] - waypoints_[i];
      const auto [v, a] = PathLimits(seg.delta, limits_);
      if (!std::isfinite(v)) {
        durations[i] = 0.0;  // repeated waypoint: no motion
        seg.coefficients = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxJoints, 6>::Zero(n_, 6);
        seg.coefficients.col(0) = seg.start;
        continue;
      }
      if (options_.profile == TimingProfile::kTrapezoidalStopAndGo) {
        seg.profile = *TrapezoidalProfile::Create(1.0, v, a);
        durations[i] = seg.profile->duration();
      } else if (options_.profile == TimingProfile::kQuinticStopAndGo) {
        durations[i] = QuinticProfile::MinimumDuration(1.0, v, a);
      } else {
        // Fly-by starts from cruising through the segment at the slowest
        // joint's velocity limit (s' = v); the stretching below adds time
        // where the boundary states ask for more.
        durations[i] = 1.0 / v;
      }
    }
    return durations;
  }

  // Quintic Hermite segments of durations T between the boundary states:
  // zero velocity and acceleration for stop-and-go and at the ends; fly-by
  // interior values from the mean velocities m0, m1 of the segments before
  // and after, v = FlyByVelocity(m0, m1), a = (m1 - m0) / ((T0 + T1) / 2).
  void BuildQuintic(const std::vector<double>& T) {
    std::vector<JointVector> vel(waypoints_.size(), JointVector::Zero(n_));
    std::vector<JointVector> acc(waypoints_.size(), JointVector::Zero(n_));
    if (options_.profile == TimingProfile::kQuinticFlyBy) {
      for (size_t i = 1; i + 1 < waypoints_.size(); ++i) {
        if (T[i - 1] <= 0.0 || T[i] <= 0.0) {
          continue;
        }
        for (int j = 0; j < n_; ++j) {
          const double m0 = (waypoints_[i][j] - waypoints_[i - 1][j]) / T[i - 1];
          const double m1 = (waypoints_[i + 1][j] - waypoints_[i][j]) / T[i];
          vel[i][j] = FlyByVelocity(m0, m1);
          acc[i][j] = (m1 - m0) / (0.5 * (T[i - 1] + T[i]));
        }
      }
    }
    for (size_t i = 0; i < segments_; ++i) {
      if (T[i] <= 0.0 || trajectory_.segments_[i].profile) {
        continue;
      }
      JointTrajectory::Segment& seg = trajectory_.segments_[i];
      seg.coefficients.resize(n_, 6);
      for (int j = 0; j < n_; ++j) {
        seg.coefficients.row(j) =
            HermiteQuintic(waypoints_[i][j], vel[i][j], acc[i][j], waypoints_[i + 1][j],
                           vel[i + 1][j], acc[i + 1][j], T[i]);
      }
    }
  }

  // Waypoint times t_0 = 0, t_{i+1} = t_i + T_i.
  void SetTimes(const std::vector<double>& T) {
    trajectory_.times_.assign(1, 0.0);
    for (size_t i = 0; i < segments_; ++i) {
      trajectory_.segments_[i].duration = T[i];
      trajectory_.times_.push_back(trajectory_.times_.back() + T[i]);
    }
  }

  // Fly-by boundary velocities can push a segment over the limits: stretch
  // each offending segment by its worst ratio and rebuild, then a final
  // uniform time scaling by c (velocity ~ 1/c, acceleration ~ 1/c^2)
  // guarantees the limits.
  void StretchFlyBy(std::vector<double>* durations) {
    for (int round = 0; round < kStretchRounds; ++round) {
      bool changed = false;
      for (size_t i = 0; i < segments_; ++i) {
        if ((*durations)[i] <= 0.0) {
          continue;
        }
        const double worst = WorstLimitRatio(i, (*durations)[i]);
        if (worst > 1.0 + kStretchTolerance) {
          (*durations)[i] *= worst;
          changed = true;
        }
      }
      if (!changed) {
        break;
      }
      BuildQuintic(*durations);
      SetTimes(*durations);
    }
    SetTimes(*durations);
    const LimitUsage usage =
        MeasureLimitUsage(trajectory_, limits_.velocity, limits_.acceleration, kUsageStep);
    const double c = std::max({1.0, usage.velocity, std::sqrt(usage.acceleration)});
    if (c > 1.0) {
      for (double& T : *durations) {
        T *= c * (1.0 + kScaleMargin);
      }
      BuildQuintic(*durations);
      SetTimes(*durations);
    }
  }

  // The waypoint states, with the positions exactly as given.
  void RecordWaypoints(const std::vector<double>& durations) {
    for (size_t i = 0; i < waypoints_.size(); ++i) {
      trajectory_.waypoints_.push_back(i < segments_
                                           ? trajectory_.SampleSegment(i, 0.0)
                                           : trajectory_.SampleSegment(i - 1, durations[i - 1]));
      trajectory_.waypoints_.back().position = waypoints_[i];  // exact, not re-evaluated
    }
  }

 private:
  // max(1, |qd_j| / vmax_j, sqrt(|qdd_j| / amax_j)) over samples of segment
  // i of duration T: the factor that stretching T by brings it within the
  // limits (velocity ~ 1/T, acceleration ~ 1/T^2).
  double WorstLimitRatio(size_t i, double T) const {
    double worst = 1.0;
    for (int s = 0; s <= kSamplesPerSegment; ++s) {
      const JointState st = trajectory_.SampleSegment(i, T * s / kSamplesPerSegment);
      for (int j = 0; j < n_; ++j) {
        worst = std::max({worst, std::abs(st.velocity[j]) / limits_.velocity[j],
                          std::sqrt(std::abs(st.acceleration[j]) / limits_.acceleration[j])});
      }
    }
    return worst;
  }

  const std::vector<JointVector>& waypoints_;
  const ScaledLimits& limits_;
  const TimingOptions& options_;
  JointTrajectory& trajectory_;
  size_t segments_;
  int n_;
};

StatusOr<JointTrajectory> TimeParameterize(const std::vector<JointVector>& waypoints,
                                           const JointVector& max_velocity,
                                           const JointVector& max_acceleration,
                                           const TimingOptions& options) {
  if (Status status = CheckInput(waypoints, max_velocity, max_acceleration, options);
      !status.ok()) {
    return status;
  }
  // Limits scaled by the override k: k vmax and k amax (or k^2 amax).
  const double k = options.speed_override;
  const ScaledLimits limits{
      k * max_velocity, (options.scale_acceleration_quadratically ? k * k : k) * max_acceleration};
  JointTrajectory trajectory;
  TrajectoryTiming timing(waypoints, limits, options, &trajectory);
  std::vector<double> durations = timing.InitialDurations();
  timing.BuildQuintic(durations);
  timing.SetTimes(durations);
  if (options.profile == TimingProfile::kQuinticFlyBy) {
    timing.StretchFlyBy(&durations);
  }
  timing.RecordWaypoints(durations);
  return trajectory;
}

LimitUsage MeasureLimitUsage(const JointTrajectory& trajectory, const JointVector& max_velocity,
                             const JointVector& max_acceleration, double step) {
  VILC_CHECK(step > 0.0, "step {} must be positive", step);
  LimitUsage usage;
  const int samples = static_cast<int>(std::ceil(trajectory.duration() / step));
  for (int s = 0; s <= samples; ++s) {
    const JointState st = trajectory.Sample(std::min(s * step, trajectory.duration()));
    usage.velocity = std::max(usage.velocity,
                              (st.velocity.cwiseAbs().array() / max_velocity.array()).maxCoeff());
    usage.acceleration =
        std::max(usage.acceleration,
                 (st.acceleration.cwiseAbs().array() / max_acceleration.array()).maxCoeff());
  }
  return usage;
}

}  // namespace vilc
