#include "vilc/ilc/safety.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>

#include "vilc/ilc/controller.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/options_testing.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

JointVector Limits(double value) { return JointVector::Constant(6, value); }

// A random value for an error or update: ordinary, tiny, absurd or not a number.
double RandomValue(std::mt19937_64& rng) {
  std::uniform_int_distribution<int> kind(0, 19);
  std::normal_distribution<double> normal(0.0, 1.0);
  switch (kind(rng)) {
    case 0:
      return std::numeric_limits<double>::quiet_NaN();
    case 1:
      return std::numeric_limits<double>::infinity();
    case 2:
      return -std::numeric_limits<double>::infinity();
    case 3:
      return 1e300 * normal(rng);
    default: {
      std::uniform_real_distribution<double> exponent(-8.0, 3.0);
      return normal(rng) * std::pow(10.0, exponent(rng));
    }
  }
}

// Acceptance 3: 100,000 random projections from random states with random
// (also absurd) candidates never leave the limits or exceed the step,
// velocity and acceleration bounds. The check is SafetyProjector::Check,
// plus an independent check of the box below.
TEST(SafetyProjector, PropertyHundredThousandRandomUpdatesStayInside) {
  const KinematicModel robot = Irb120Model();
  const JointVector lower = robot.lower_limits();
  const JointVector upper = robot.upper_limits();
  std::mt19937_64 rng(20251212);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SafetyOptions options;
  options.limit_margin = 0.02;
  options.max_step = 0.03;
  options.max_velocity = robot.max_velocities();
  options.max_acceleration = Limits(15.0);
  const auto start = std::chrono::steady_clock::now();
  int clamped = 0;
  int scaled = 0;
  int non_finite = 0;
  constexpr int kUpdates = 100000;
  for (int trial = 0; trial < kUpdates; ++trial) {
    const int count = 2 + static_cast<int>(unit(rng) * 7);
    Eigen::VectorXd dt(count);
    for (int i = 0; i < count; ++i) {
      dt[i] = 0.05 + 0.5 * unit(rng);
    }
    StatusOr<SafetyProjector> projector = SafetyProjector::Create(lower, upper, dt, options);
    ASSERT_TRUE(projector.ok());
    // A random current command inside the margin, near the limits at times.
    Eigen::MatrixXd current(count, 6);
    for (int i = 0; i < count; ++i) {
      for (int k = 0; k < 6; ++k) {
        const double low = lower[k] + options.limit_margin;
        const double high = upper[k] - options.limit_margin;
        const double s = unit(rng) < 0.1 ? std::round(unit(rng)) : unit(rng);
        current(i, k) = low + s * (high - low);
      }
    }
    Eigen::MatrixXd candidate(count, 6);
    for (int i = 0; i < count; ++i) {
      for (int k = 0; k < 6; ++k) {
        candidate(i, k) = current(i, k) + RandomValue(rng);
      }
    }
    std::vector<uint32_t> flags;
    StatusOr<Eigen::MatrixXd> next = projector->Project(current, candidate, &flags);
    ASSERT_TRUE(next.ok()) << next.status().ToString();
    const Status check = projector->Check(current, *next);
    ASSERT_TRUE(check.ok()) << "trial " << trial << ": " << check.message();
    for (int i = 0; i < count; ++i) {
      for (int k = 0; k < 6; ++k) {
        const double x = (*next)(i, k);
        ASSERT_TRUE(std::isfinite(x));
        ASSERT_LE(std::abs(x - current(i, k)), options.max_step);
        ASSERT_GE(x, lower[k] + options.limit_margin);
        ASSERT_LE(x, upper[k] - options.limit_margin);
      }
      clamped += (flags[i] & (kFlagClampedStep | kFlagClampedLimit)) != 0U;
      scaled += (flags[i] & (kFlagScaledVelocity | kFlagScaledAcceleration)) != 0U;
      non_finite += (flags[i] & kFlagNonFiniteUpdate) != 0U;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << kUpdates << " projections in " << seconds << " s; waypoints clamped " << clamped
            << ", scaled " << scaled << ", non-finite " << non_finite << "\n";
  EXPECT_GT(clamped, 0);
  EXPECT_GT(scaled, 0);
  EXPECT_GT(non_finite, 0);
}

// The same property through the controller: random absurd errors (NaN,
// 1e300, wrong signs) for many runs never produce an unsafe command.
TEST(SafetyProjector, ControllerNeverLeavesLimitsUnderAbsurdErrors) {
  const KinematicModel robot = Irb120Model();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<JointVector> reference;
  std::vector<double> times;
  for (int i = 0; i < 10; ++i) {
    JointVector q(6);
    for (int k = 0; k < 6; ++k) {
      q[k] = 0.5 * unit(rng);
    }
    reference.push_back(q);
    times.push_back(0.3 * i);
  }
  for (const LearningLawKind law : LearningLaws()) {
    IlcOptions options;
    options.law = law;
    options.safety.max_velocity = robot.max_velocities();
    options.safety.max_acceleration = Limits(15.0);
    options.q_filter.enabled = law == LearningLawKind::kThesis;
    StatusOr<IlcController> controller = IlcController::Create(
        reference, times, robot.lower_limits(), robot.upper_limits(), options);
    ASSERT_TRUE(controller.ok()) << controller.status().ToString();
    IlcController ilc = std::move(controller).value();
    Eigen::VectorXd dt = Eigen::VectorXd::Constant(10, 0.3);
    const SafetyProjector check =
        *SafetyProjector::Create(robot.lower_limits(), robot.upper_limits(), dt, options.safety);
    for (int run = 0; run < 2000; ++run) {
      std::vector<JointVector> errors(10, JointVector(6));
      for (JointVector& e : errors) {
        for (int k = 0; k < 6; ++k) {
          e[k] = RandomValue(rng);
        }
      }
      const std::vector<JointVector> before = ilc.command();
      const IlcUpdate update = ilc.Update(JointErrors::FromErrors(errors));
      Eigen::MatrixXd a(10, 6);
      Eigen::MatrixXd b(10, 6);
      for (int i = 0; i < 10; ++i) {
        a.row(i) = before[static_cast<size_t>(i)].transpose();
        b.row(i) = update.command[static_cast<size_t>(i)].transpose();
      }
      const Status status = check.Check(a, b);
      ASSERT_TRUE(status.ok()) << LearningLawName(law) << " run " << run << ": "
                               << status.message();
    }
  }
}

// Hand-computed projections: step, limit with margin, and a velocity bound.
TEST(SafetyProjector, HandComputedClamps) {
  SafetyOptions options;
  options.limit_margin = 0.1;
  options.max_step = 0.2;
  options.max_velocity = JointVector::Constant(1, 1.0);
  Eigen::VectorXd dt(3);
  dt << 0.0, 0.5, 0.5;
  const SafetyProjector projector = *SafetyProjector::Create(
      JointVector::Constant(1, -1.0), JointVector::Constant(1, 1.0), dt, options);
  Eigen::MatrixXd current(3, 1);
  current << 0.0, 0.3, 0.85;
  Eigen::MatrixXd candidate(3, 1);
  candidate << 0.5, 0.3, 0.95;
  std::vector<uint32_t> flags;
  const Eigen::MatrixXd next = *projector.Project(current, candidate, &flags);
  // Waypoint 0: the step clips 0.5 to 0.2; waypoint 2: the margin clips 0.95
  // to 0.9. The velocity into waypoint 2 was already 1.1 rad/s > 1 rad/s, so
  // 1.1 rad/s is its bound and any increase is refused: the change 0.05 is
  // halved down to the rounding slack (1e-12 relative) of the bound.
  EXPECT_NEAR(next(0, 0), 0.2, 1e-15);
  EXPECT_NEAR(next(1, 0), 0.3, 1e-15);
  EXPECT_NEAR(next(2, 0), 0.85, 1e-12);
  EXPECT_LE((next(2, 0) - next(1, 0)) / 0.5, 1.1 * (1.0 + 1e-12));
  EXPECT_EQ(flags[0], kFlagClampedStep);
  EXPECT_EQ(flags[2], kFlagClampedLimit | kFlagScaledVelocity);
  EXPECT_EQ(SafetyFlagNames(flags[2]),
            (std::vector<std::string>{"clamped_limit", "scaled_velocity"}));
  // A change that fits after one halving: velocity 0.4 rad/s, limit 1 rad/s,
  // candidate +0.4 at waypoint 1 (1.2 rad/s), halved to +0.2 (0.8 rad/s).
  Eigen::MatrixXd flat(2, 1);
  flat << 0.0, 0.2;
  Eigen::MatrixXd push(2, 1);
  push << 0.0, 0.6;
  options.max_step = 0.5;
  Eigen::VectorXd dt2(2);
  dt2 << 0.0, 0.5;
  const SafetyProjector two = *SafetyProjector::Create(JointVector::Constant(1, -1.0),
                                                       JointVector::Constant(1, 1.0), dt2, options);
  EXPECT_NEAR((*two.Project(flat, push, &flags))(1, 0), 0.4, 1e-15);
  EXPECT_EQ(flags[1], kFlagScaledVelocity);
  // A current command outside the joint limits is invalid input.
  current(1, 0) = 1.5;
  StatusOr<Eigen::MatrixXd> refused = projector.Project(current, candidate, &flags);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("outside the limits"), std::string::npos);
}

TEST(SafetyOptions, ValidateNamesTheBadField) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  testing::ExpectValidateMessages<SafetyOptions>({
      {[](auto& o) { o.limit_margin = -0.01; }, "limit_margin must be in [0, 0.5] rad, got -0.01"},
      {[](auto& o) { o.max_step = kInfinity; }, "max_step must be in (0, 1] rad per run, got inf"},
      {[](auto& o) { o.max_step = 1e300; }, "max_step must be in (0, 1] rad per run, got 1e+300"},
      {[](auto& o) { o.limit_margin = 2147483647; },
       "limit_margin must be in [0, 0.5] rad, got 2147483647"},
      {[](auto& o) { o.max_velocity = Eigen::Vector3d(1.0, 0.0, 1.0); },
       "max_velocity[1] must be in (0, inf], got 0"},
      {[](auto& o) { o.max_acceleration = Eigen::Vector2d(2.0, -1.0); },
       "max_acceleration[1] must be in (0, inf], got -1"},
  });
  SafetyOptions options;
  options.max_step = -1.0;
  const StatusOr<SafetyProjector> projector =
      SafetyProjector::Create(Eigen::Vector2d(-1.0, -1.0), Eigen::Vector2d(1.0, 1.0),
                              Eigen::Vector3d(0.0, 0.1, 0.1), options);
  EXPECT_EQ(projector.status().message(), "max_step must be in (0, 1] rad per run, got -1");
  // A margin in range that leaves no room inside a joint's limits.
  options.max_step = 0.05;
  options.limit_margin = 0.4;
  const StatusOr<SafetyProjector> no_room =
      SafetyProjector::Create(Eigen::Vector2d(-1.0, -0.5), Eigen::Vector2d(1.0, 0.3),
                              Eigen::Vector3d(0.0, 0.1, 0.1), options);
  EXPECT_EQ(no_room.status().message(),
            "limit_margin 0.4 leaves no room inside the limits [-0.5, 0.3] of joint 2: it must be "
            "less than half of their span");
}

}  // namespace
}  // namespace vilc
