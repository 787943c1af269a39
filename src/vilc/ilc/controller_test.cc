#include "vilc/ilc/controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vilc/robot/irb120.h"
#include "vilc/robot/options_testing.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

constexpr int kCount = 8;

class ControllerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < kCount; ++i) {
      JointVector q(6);
      q << 0.1 * i, -0.2, 0.3, 0.05 * i, 0.5, -0.1;
      reference_.push_back(q);
      times_.push_back(0.5 * i);
    }
  }

  IlcController Make(IlcOptions options = {}) const {
    const KinematicModel robot = Irb120Model();
    StatusOr<IlcController> controller = IlcController::Create(
        reference_, times_, robot.lower_limits(), robot.upper_limits(), std::move(options));
    VILC_CHECK(controller.ok(), "{}", controller.status().ToString());
    return std::move(controller).value();
  }

  std::vector<JointVector> Constant(double value) const {
    return std::vector<JointVector>(kCount, JointVector::Constant(6, value));
  }

  std::vector<JointVector> reference_;
  std::vector<double> times_;
};

// Acceptance 6: NaN errors, wrong joint counts and failed IK keep the
// waypoint's command, and the message says why; the others learn.
TEST_F(ControllerTest, BadWaypointsKeepTheirCommand) {
  IlcController controller = Make();
  JointErrors errors = JointErrors::FromErrors(Constant(0.01));
  errors.error[1][2] = std::nan("");
  errors.error[3] = JointVector::Constant(5, 0.01);
  errors.usable[5] = false;
  errors.status[5] = WaypointErrorStatus::kIkFailed;
  errors.message[5] = "IK not_converged: stalled";
  errors.status[6] = WaypointErrorStatus::kOdometryFallback;
  errors.message[6] = "odometry fell back";
  const IlcUpdate update = controller.Update(errors);
  ASSERT_FALSE(update.refused);
  for (const int i : {1, 3, 5}) {
    EXPECT_MATRIX_NEAR(update.command[i], reference_[i], 0.0);
    EXPECT_TRUE((update.flags[i] & kFlagKeptCommand) != 0U) << i;
  }
  EXPECT_EQ(update.messages[1], "error is not finite");
  EXPECT_EQ(update.messages[3], "error has 5 joints, expected 6");
  EXPECT_EQ(update.messages[5], "ik_failed: IK not_converged: stalled");
  EXPECT_TRUE((update.flags[6] & kFlagFallbackEstimate) != 0U);
  EXPECT_EQ(update.messages[6], "odometry fell back");
  // The others move against the error: thesis law, first run,
  // alpha * Kp * e = 0.75 * 0.2 * 0.01 (the derivative of a constant is 0,
  // and it is skipped next to waypoints without an error).
  for (const int i : {0, 2, 4, 6, 7}) {
    EXPECT_MATRIX_NEAR(update.command[i], reference_[i] - JointVector::Constant(6, 0.0015), 1e-15)
        << i;
  }
  EXPECT_EQ(controller.run(), 2);
}

TEST_F(ControllerTest, WrongWaypointCountIsRefused) {
  IlcController controller = Make();
  std::vector<JointVector> short_errors = Constant(0.01);
  short_errors.pop_back();
  const IlcUpdate update = controller.Update(JointErrors::FromErrors(short_errors));
  EXPECT_TRUE(update.refused);
  EXPECT_EQ(update.message, "errors for 7 waypoints, expected 8: update refused");
  for (int i = 0; i < kCount; ++i) {
    EXPECT_MATRIX_NEAR(update.command[i], reference_[i], 0.0);
    EXPECT_EQ(update.flags[i], kFlagRefused);
  }
  EXPECT_EQ(controller.run(), 1);
}

// A plant with the wrong sign (observed = q_gt - c + b): the error grows, the
// controller rolls back towards the best command and halves its gain.
TEST_F(ControllerTest, DivergenceRollsBackAndLowersTheGain) {
  IlcOptions options;
  options.law = LearningLawKind::kNormOptimal;
  options.safety.max_step = 1.0;
  IlcController controller = Make(options);
  const double b = 0.02;
  bool rolled_back = false;
  std::vector<JointVector> best_command;
  for (int run = 1; run <= 6 && !rolled_back; ++run) {
    std::vector<JointVector> errors;
    const std::vector<JointVector> command = controller.command();
    for (int i = 0; i < kCount; ++i) {
      errors.emplace_back(JointVector::Constant(6, b) - (command[i] - reference_[i]));
    }
    const IlcUpdate update = controller.Update(JointErrors::FromErrors(errors));
    if (update.rolled_back) {
      rolled_back = true;
      EXPECT_EQ(run, 3);  // errors 0.02, 0.036, 0.0648: grew twice
      EXPECT_DOUBLE_EQ(update.gain_scale, 0.5);
      for (int i = 0; i < kCount; ++i) {
        EXPECT_TRUE((update.flags[i] & kFlagRolledBack) != 0U);
        EXPECT_MATRIX_NEAR(update.command[i], reference_[i], 1e-15);  // the best: run 1
      }
      EXPECT_NE(update.message.find("rolled back"), std::string::npos);
    }
  }
  EXPECT_TRUE(rolled_back);
}

// At the noise floor the error grows twice in a row now and then. That is
// not divergence unless it grew by growth_factor (1.5) in all: errors 1.0,
// 1.1, 1.2 (x 1e-3) go on learning, 1.0, 1.3, 1.6 roll back.
TEST_F(ControllerTest, SmallGrowthAtTheNoiseFloorIsNotDivergence) {
  for (const auto& [sequence, expect_rollback] :
       {std::pair{std::vector<double>{1.0, 1.1, 1.2}, false},
        std::pair{std::vector<double>{1.0, 1.3, 1.6}, true}}) {
    IlcOptions options;
    options.law = LearningLawKind::kNormOptimal;
    IlcController controller = Make(options);
    bool rolled_back = false;
    for (const double scale : sequence) {
      rolled_back = controller.Update(JointErrors::FromErrors(Constant(1e-3 * scale))).rolled_back;
    }
    EXPECT_EQ(rolled_back, expect_rollback) << sequence[1];
  }
}

// With covariances the error for divergence is whitened: an error that grows
// only along a direction of large variance (the wrist swing near a
// singularity) is not divergence, while the plain RMS would roll back. Per
// waypoint 1e-3 rad on joints 1-5 (sigma 1e-3) and 0.01, 0.02, 0.04 rad on
// joint 6 (sigma 0.1): whitened sum 5.01, 5.04, 5.16; plain RMS grows 3.6x.
TEST_F(ControllerTest, GrowthAlongANoisyDirectionIsNotDivergenceWhenWhitened) {
  Eigen::MatrixXd covariance = Eigen::MatrixXd::Identity(6, 6) * 1e-6;
  covariance(5, 5) = 0.01;
  for (const bool whiten : {true, false}) {
    IlcOptions options;
    options.law = LearningLawKind::kNormOptimal;
    options.divergence.whiten = whiten;
    IlcController controller = Make(options);
    bool rolled_back = false;
    for (const double swing : {0.01, 0.02, 0.04}) {
      JointVector e = JointVector::Constant(6, 1e-3);
      e[5] = swing;
      JointErrors errors = JointErrors::FromErrors(std::vector<JointVector>(kCount, e));
      errors.covariance.assign(kCount, covariance);
      rolled_back = controller.Update(errors).rolled_back;
    }
    EXPECT_EQ(rolled_back, !whiten) << "whiten " << whiten;
  }
}

// After a rollback the next run is the new baseline. Plant e = b + c: an
// outlier at run 3 rolls back to the best command (run 2's), and the
// disturbance has moved from 0.02 to 0.05 rad meanwhile. Compared with the
// old best error (0.004) every later run would be a jump, and the command
// would stand still while the error stays; instead the law learns again, at
// half the gain.
TEST_F(ControllerTest, AfterARollbackTheNextRunIsTheNewBaseline) {
  IlcOptions options;
  options.law = LearningLawKind::kNormOptimal;
  options.safety.max_step = 1.0;
  IlcController controller = Make(options);
  const auto errors_for = [&](double b) {
    std::vector<JointVector> errors;
    const std::vector<JointVector> command = controller.command();
    for (int i = 0; i < kCount; ++i) {
      errors.emplace_back(JointVector::Constant(6, b) + (command[i] - reference_[i]));
    }
    return JointErrors::FromErrors(errors);
  };
  EXPECT_FALSE(controller.Update(errors_for(0.02)).rolled_back);  // 0.02 per joint
  EXPECT_FALSE(controller.Update(errors_for(0.02)).rolled_back);  // 0.004: the best
  const IlcUpdate outlier = controller.Update(JointErrors::FromErrors(Constant(0.2)));
  ASSERT_TRUE(outlier.rolled_back);
  // Run 4: e = 0.05 - 0.016 per joint; then the law at half its gain, g = 0.4,
  // contracts it by 0.6 per run. error_rms is the RMS of |e| over waypoints.
  for (int run = 4; run <= 10; ++run) {
    const IlcUpdate update = controller.Update(errors_for(0.05));
    EXPECT_FALSE(update.rolled_back) << "run " << run;
    EXPECT_NEAR(update.error_rms, std::sqrt(6.0) * 0.034 * std::pow(0.6, run - 4), 1e-12)
        << "run " << run;
  }
}

TEST_F(ControllerTest, StopCriteria) {
  const StopCriteria criteria;  // 3 mm, 4 mrad, 100 runs
  EXPECT_EQ(CheckStop(criteria, 2.9e-3, 3.9e-3, 10), StopReason::kConverged);
  EXPECT_EQ(CheckStop(criteria, 3.1e-3, 3.9e-3, 10), StopReason::kContinue);
  EXPECT_EQ(CheckStop(criteria, 2.9e-3, 4.1e-3, 100), StopReason::kMaxRuns);
  EXPECT_STREQ(StopReasonName(StopReason::kConverged), "converged");
}

using testing::ExpectValidateMessages;

TEST(DivergenceOptions, ValidateNamesTheBadField) {
  ExpectValidateMessages<DivergenceOptions>({
      {[](auto& o) { o.growth_runs = 0; }, "growth_runs must be in [1, 1000] runs, got 0"},
      {[](auto& o) { o.growth_runs = 5000; }, "growth_runs must be in [1, 1000] runs, got 5000"},
      {[](auto& o) { o.growth_factor = 0.9; }, "growth_factor must be in [1, 1000], got 0.9"},
      {[](auto& o) { o.jump_factor = 1.0; }, "jump_factor must be in (1, 1000], got 1"},
      {[](auto& o) { o.jump_sigmas = -5.0; }, "jump_sigmas must be in [0, 1000], got -5"},
      {[](auto& o) { o.gain_reduction = 0.0; }, "gain_reduction must be in (0, 1], got 0"},
      {[](auto& o) { o.error_floor = std::nan(""); }, "error_floor must be in [0, 1] rad, got nan"},
  });
}

TEST(StopCriteria, ValidateNamesTheBadField) {
  ExpectValidateMessages<StopCriteria>({
      {[](auto& o) { o.position_ate = -3e-3; },
       "stop criteria: position_ate must be in [0, 1] m, got -0.003"},
      {[](auto& o) { o.rotation_ate = std::nan(""); },
       "stop criteria: rotation_ate must be in [0, 1] rad, got nan"},
      {[](auto& o) { o.max_runs = 0; },
       "stop criteria: max_runs must be in [1, 10000] runs, got 0"},
      {[](auto& o) { o.max_runs = 2147483647; },
       "stop criteria: max_runs must be in [1, 10000] runs, got 2147483647"},
  });
  StopCriteria invalid;
  invalid.max_runs = 0;
  EXPECT_THROW(CheckStop(invalid, 0.0, 0.0, 1), ContractViolation);
}

// IlcOptions names the path of the bad field, and Create returns that status.
TEST_F(ControllerTest, IlcOptionsValidateNamesThePathOfTheBadField) {
  const testing::SpoiledOptions<IlcOptions> cases = {
      {[](auto& o) { o.laws.adaptive.max_gain = 1.5; },
       "laws.adaptive: adaptive law needs max_gain in (0, 1], got 1.5"},
      {[](auto& o) { o.q_filter.sigma = -1.0; },
       "q_filter: Q-filter needs sigma in (0, 1000] waypoints, got -1"},
      {[](auto& o) { o.safety.max_step = 0.0; },
       "safety.max_step must be in (0, 1] rad per run, got 0"},
      // The cases: learning silently frozen, or a step without bound.
      {[](auto& o) { o.safety.max_step = 1e300; },
       "safety.max_step must be in (0, 1] rad per run, got 1e+300"},
      {[](auto& o) { o.safety.limit_margin = 2147483647; },
       "safety.limit_margin must be in [0, 0.5] rad, got 2147483647"},
      {[](auto& o) { o.divergence.jump_factor = 0.5; },
       "divergence.jump_factor must be in (1, 1000], got 0.5"},
  };
  ExpectValidateMessages(cases);
  const KinematicModel robot = Irb120Model();
  for (const auto& [spoil, message] : cases) {
    IlcOptions options;
    spoil(options);
    const StatusOr<IlcController> controller = IlcController::Create(
        reference_, times_, robot.lower_limits(), robot.upper_limits(), options);
    EXPECT_EQ(controller.status().message(), message);
  }
}

TEST_F(ControllerTest, InvalidConfiguration) {
  const KinematicModel robot = Irb120Model();
  IlcOptions options;
  StatusOr<IlcController> controller = IlcController::Create(
      reference_, times_, robot.lower_limits(), robot.upper_limits(), options);
  ASSERT_TRUE(controller.ok());
  std::vector<JointVector> outside = reference_;
  outside[2][1] = 10.0;
  controller = IlcController::Create(outside, times_, robot.lower_limits(), robot.upper_limits(),
                                     IlcOptions{});
  ASSERT_FALSE(controller.ok());
  EXPECT_NE(controller.status().message().find("waypoint 2 is outside"), std::string::npos);
}

}  // namespace
}  // namespace vilc
