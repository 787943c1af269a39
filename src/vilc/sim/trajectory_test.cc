#include "vilc/sim/trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "vilc/robot/irb120.h"
#include "vilc/robot/options_testing.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

TEST(TrapezoidalProfile, CruisingAndTriangularCases) {
  // d = 3, v = 2, a = 4: ramps of 0.5 s (0.5 m each), 1 s cruise, T = 2 s.
  const TrapezoidalProfile cruise = *TrapezoidalProfile::Create(3.0, 2.0, 4.0);
  EXPECT_DOUBLE_EQ(cruise.duration(), 2.0);
  EXPECT_DOUBLE_EQ(cruise.Position(0.5), 0.5);
  EXPECT_DOUBLE_EQ(cruise.Position(1.0), 1.5);
  EXPECT_DOUBLE_EQ(cruise.Position(2.0), 3.0);
  EXPECT_DOUBLE_EQ(cruise.Velocity(1.0), 2.0);
  EXPECT_DOUBLE_EQ(cruise.Acceleration(0.25), 4.0);
  EXPECT_DOUBLE_EQ(cruise.Acceleration(1.75), -4.0);
  // d = 0.25: v_max is never reached; peak sqrt(d a) = 1, T = 2 peak / a.
  const TrapezoidalProfile triangle = *TrapezoidalProfile::Create(0.25, 2.0, 4.0);
  EXPECT_DOUBLE_EQ(triangle.peak_velocity(), 1.0);
  EXPECT_DOUBLE_EQ(triangle.duration(), 0.5);
  EXPECT_DOUBLE_EQ(triangle.Position(0.25), 0.125);
  EXPECT_FALSE(TrapezoidalProfile::Create(-1.0, 1.0, 1.0).ok());
  EXPECT_FALSE(TrapezoidalProfile::Create(1.0, 0.0, 1.0).ok());
}

TEST(QuinticProfile, MinimumDurationMeetsTheBindingLimitExactly) {
  // Acceleration-bound: T = sqrt(10 d / (sqrt(3) a)).
  const QuinticProfile q = *QuinticProfile::Create(1.0, 1.0, 1.0);
  EXPECT_NEAR(q.duration(), std::sqrt(10.0 / std::sqrt(3.0)), 1e-12);
  double peak_a = 0.0;
  double peak_v = 0.0;
  for (int k = 0; k <= 10000; ++k) {
    const double t = q.duration() * k / 10000.0;
    peak_a = std::max(peak_a, std::abs(q.Acceleration(t)));
    peak_v = std::max(peak_v, std::abs(q.Velocity(t)));
  }
  EXPECT_NEAR(peak_a, 1.0, 1e-6);
  EXPECT_NEAR(peak_v, 15.0 / 8.0 / q.duration(), 1e-6);
  EXPECT_DOUBLE_EQ(q.Position(q.duration()), 1.0);
  // Velocity-bound when accelerations are generous: T = 15 d / (8 v).
  EXPECT_NEAR(QuinticProfile::MinimumDuration(2.0, 1.0, 1e6), 3.75, 1e-12);
}

JointVector Vec(std::initializer_list<double> values) {
  JointVector v(static_cast<int>(values.size()));
  int i = 0;
  for (double x : values) {
    v[i++] = x;
  }
  return v;
}

TEST(TimeParameterize, StopAndGoIsSynchronizedAndRestsAtWaypoints) {
  const JointVector vmax = Vec({1.0, 2.0});
  const JointVector amax = Vec({4.0, 4.0});
  TimingOptions options;
  options.profile = TimingProfile::kTrapezoidalStopAndGo;
  // Joint 1 moves 3 rad at 1 rad/s (limiting), joint 2 moves 1 rad.
  StatusOr<JointTrajectory> t =
      TimeParameterize({Vec({0.0, 0.0}), Vec({3.0, 1.0})}, vmax, amax, options);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  // s' <= min(1/3, 2/1) = 1/3, s'' <= min(4/3, 4) = 4/3: T = 1/(1/3) + (1/3)/(4/3) = 3.25 s.
  EXPECT_NEAR(t->duration(), 3.25, 1e-12);
  const JointState mid = t->Sample(1.0);
  EXPECT_NEAR(mid.position[1] / mid.position[0], 1.0 / 3.0, 1e-12);  // straight line
  EXPECT_MATRIX_NEAR(t->waypoints().back().velocity, JointVector::Zero(2), 1e-12);
  const LimitUsage usage = MeasureLimitUsage(*t, vmax, amax, 1e-3);
  EXPECT_NEAR(usage.velocity, 1.0, 1e-9);
  EXPECT_LE(usage.acceleration, 1.0 + 1e-9);
}

class ThesisTiming : public ::testing::Test {
 protected:
  void SetUp() override {
    StatusOr<ThesisPath> path = MakeThesisPath(robot_);
    ASSERT_TRUE(path.ok()) << path.status().ToString();
    waypoints_ = path->joints;
  }
  StatusOr<JointTrajectory> Time(TimingProfile profile, double speed, bool quadratic = false) {
    TimingOptions options;
    options.profile = profile;
    options.speed_override = speed;
    options.scale_acceleration_quadratically = quadratic;
    return TimeParameterize(waypoints_, robot_.max_velocities(), Irb120NominalAccelerationLimits(),
                            options);
  }
  KinematicModel robot_ = Irb120Model();
  std::vector<JointVector> waypoints_;
};

TEST_F(ThesisTiming, FlyByPassesEveryWaypointWithinTheLimits) {
  for (double speed : {0.1, 0.4, 1.0}) {
    StatusOr<JointTrajectory> t = Time(TimingProfile::kQuinticFlyBy, speed);
    ASSERT_TRUE(t.ok()) << t.status().ToString();
    ASSERT_EQ(t->waypoints().size(), waypoints_.size());
    for (size_t i = 0; i < waypoints_.size(); ++i) {
      EXPECT_MATRIX_NEAR(t->Sample(t->waypoints()[i].time).position, waypoints_[i], 1e-12);
    }
    const LimitUsage usage = MeasureLimitUsage(*t, speed * robot_.max_velocities(),
                                               speed * Irb120NominalAccelerationLimits(), 1e-3);
    EXPECT_LE(usage.velocity, 1.0 + 1e-6) << "speed " << speed;
    EXPECT_LE(usage.acceleration, 1.0 + 1e-6) << "speed " << speed;
  }
}

TEST_F(ThesisTiming, FlyByIsSmoothAndItsDerivativesAreConsistent) {
  const JointTrajectory t = *Time(TimingProfile::kQuinticFlyBy, 0.2);
  constexpr double h = 1e-6;
  for (size_t i = 1; i + 1 < t.waypoints().size(); ++i) {
    const double ti = t.waypoints()[i].time;
    // Continuous velocity and acceleration across the waypoint.
    EXPECT_MATRIX_NEAR(t.Sample(ti - h).velocity, t.Sample(ti + h).velocity, 1e-4);
    EXPECT_MATRIX_NEAR(t.Sample(ti - h).acceleration, t.Sample(ti + h).acceleration, 1e-3);
    // Velocity is the derivative of position (central difference mid-segment).
    const double tm = 0.5 * (ti + t.waypoints()[i + 1].time);
    const JointVector numeric = (t.Sample(tm + h).position - t.Sample(tm - h).position) / (2 * h);
    EXPECT_MATRIX_NEAR(t.Sample(tm).velocity, numeric, 1e-6);
  }
}

TEST_F(ThesisTiming, SpeedOverrideScalesTimeInverselyAndFlyByBeatsStopAndGo) {
  // Velocities scaled with k and accelerations with k^2: a pure time scaling.
  EXPECT_NEAR(Time(TimingProfile::kQuinticFlyBy, 0.1, true)->duration() /
                  Time(TimingProfile::kQuinticFlyBy, 0.4, true)->duration(),
              4.0, 1e-6);
  const double t10 = Time(TimingProfile::kQuinticFlyBy, 0.1)->duration();
  const double t40 = Time(TimingProfile::kQuinticFlyBy, 0.4)->duration();
  EXPECT_GT(t10 / t40, 2.0);
  EXPECT_LT(t10 / t40, 4.0 + 1e-9);
  const double stop_and_go = Time(TimingProfile::kQuinticStopAndGo, 0.1)->duration();
  const double trapezoidal = Time(TimingProfile::kTrapezoidalStopAndGo, 0.1)->duration();
  EXPECT_LT(t10, stop_and_go);
  EXPECT_LT(trapezoidal, stop_and_go);  // the trapezoid uses the limits fully
  RecordProperty("duration_10_percent_s", fmt::format("{:.3f}", t10));
  RecordProperty("duration_40_percent_s", fmt::format("{:.3f}", t40));
}

TEST(TimeParameterize, RejectsBadInput) {
  const JointVector v = Vec({1.0, 1.0});
  TimingOptions options;
  EXPECT_THAT(TimeParameterize({Vec({0, 0})}, v, v, options).status().message(),
              HasSubstr("at least 2 waypoints"));
  EXPECT_THAT(TimeParameterize({Vec({0, 0}), Vec({1, 2, 3})}, v, v, options).status().message(),
              HasSubstr("waypoint 1 must have 2 finite joint values"));
  EXPECT_THAT(TimeParameterize({Vec({0, 0}), Vec({1, NAN})}, v, v, options).status().message(),
              HasSubstr("finite"));
  EXPECT_THAT(
      TimeParameterize({Vec({0, 0}), Vec({1, 1})}, Vec({1.0, 0.0}), v, options).status().message(),
      HasSubstr("joint 2"));
  options.speed_override = 1.5;
  EXPECT_THAT(TimeParameterize({Vec({0, 0}), Vec({1, 1})}, v, v, options).status().message(),
              HasSubstr("speed_override 1.5 must be in (0, 1]"));
}

TEST(TimingOptions, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<TimingOptions>({
      {[](auto& o) { o.speed_override = 0.0; }, "speed_override 0 must be in (0, 1]"},
      {[](auto& o) { o.speed_override = std::nan(""); }, "speed_override nan must be in (0, 1]"},
  });
}

}  // namespace
}  // namespace vilc
