#include "vilc/robot/inverse_kinematics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <numbers>
#include <random>

#include "vilc/robot/arm_configuration.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/options_testing.h"
#include "vilc/robot/robot_test_util.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using testing::RandomJoints;

// The acceptance criterion: a solution is good when its own FK (recomputed
// here, not the solver's report) is within 1e-6 m and 1e-6 rad of the target
// and it lies within the joint limits.
constexpr double kSuccessPosition = 1e-6;
constexpr double kSuccessRotation = 1e-6;
// The statistical tests use 10,000 samples; sanitizer builds, ~10x slower,
// use 1,000 (and then allow no failure at all).
#ifdef VILC_SANITIZED
constexpr int kSamples = 1000;
#else
constexpr int kSamples = 10000;
#endif

bool IsGoodSolution(const KinematicModel& robot, const IkResult& result, const Pose& target) {
  if (!result.ok() || !robot.WithinLimits(result.q)) {
    return false;
  }
  const PoseDistance d = Distance(robot.FlangePose(result.q), target);
  return d.position <= kSuccessPosition && d.rotation <= kSuccessRotation;
}

JointVector PerturbWithinLimits(const KinematicModel& robot, const JointVector& q, double radius,
                                std::mt19937_64& rng) {
  JointVector seed = q;
  for (int i = 0; i < q.size(); ++i) {
    seed[i] = std::clamp(q[i] + std::uniform_real_distribution<double>(-radius, radius)(rng),
                         robot.lower_limits()[i], robot.upper_limits()[i]);
  }
  return seed;
}

// Random q within limits -> FK -> IK from a seed within 0.1 rad (per joint)
// of q. Every solve must succeed and stay near the seed. The branch must be
// the generating configuration's whenever that configuration is clearly away
// from a singularity (smallest singular value of J >= 0.01): closer to a
// singularity a second exact solution lies within 0.1 rad of the seed
// (elbow, shoulder or wrist fold) and either one is a correct answer.
TEST(InverseKinematics, NearSeedAlwaysSucceedsAndNeverLeavesTheBranch) {
  const KinematicModel robot = Irb120Model();
  const IkSolver solver(robot);
  std::mt19937_64 rng(51);
  int good = 0;
  int regular = 0;
  int regular_same_branch = 0;
  int same_branch = 0;
  double farthest_from_seed = 0.0;
  for (int trial = 0; trial < kSamples; ++trial) {
    const JointVector truth = RandomJoints(robot, rng);
    const Pose target = robot.FlangePose(truth);
    const JointVector seed = PerturbWithinLimits(robot, truth, 0.1, rng);
    const IkResult result = solver.Solve(target, seed);
    good += IsGoodSolution(robot, result, target) ? 1 : 0;
    farthest_from_seed = std::max(farthest_from_seed, (result.q - seed).cwiseAbs().maxCoeff());
    const bool same =
        SphericalWristConfiguration(robot, truth) == SphericalWristConfiguration(robot, result.q);
    same_branch += same ? 1 : 0;
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(robot.GeometricJacobian(truth));
    if (svd.singularValues().minCoeff() >= 0.01) {
      ++regular;
      regular_same_branch += same ? 1 : 0;
    }
  }
  RecordProperty("near_seed_success", good);
  RecordProperty("same_branch_all", same_branch);
  RecordProperty("regular_samples", regular);
  EXPECT_EQ(good, kSamples);
  EXPECT_EQ(regular_same_branch, regular);
  EXPECT_GT(regular, kSamples * 0.8);
  EXPECT_LE(farthest_from_seed, 0.25);
  EXPECT_GE(same_branch, kSamples * 0.98);
}

TEST(InverseKinematics, RandomSeedSucceedsAtLeast99Point95Percent) {
  const KinematicModel robot = Irb120Model();
  IkOptions options;
  options.branch_policy = IkBranchPolicy::kAny;  // any solution will do
  const IkSolver solver(robot, options);
  std::mt19937_64 rng(52);
  int good = 0;
  for (int trial = 0; trial < kSamples; ++trial) {
    const Pose target = robot.FlangePose(RandomJoints(robot, rng));
    good += IsGoodSolution(robot, solver.Solve(target, RandomJoints(robot, rng)), target) ? 1 : 0;
  }
  RecordProperty("random_seed_success", good);
  EXPECT_GE(good, kSamples - kSamples / 2000);  // >= 99.95 %
}

TEST(InverseKinematics, SolvesForAToolFrame) {
  const KinematicModel robot = Irb120Model();
  const Pose flange_from_camera = PoseFromPositionRotationVector({0, -0.06, 0.05}, {0, 0, 0});
  const IkSolver solver(robot, IkOptions{}, flange_from_camera);
  JointVector truth(6);
  truth << 0.3, 0.2, -0.4, 0.5, 0.7, -1.0;
  const Pose target = robot.FlangePose(truth) * flange_from_camera;
  const IkResult result = solver.Solve(target, truth + JointVector::Constant(6, 0.05));
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_MATRIX_NEAR(result.q, truth, 1e-9);
  EXPECT_LE(result.position_error, 1e-10);
  EXPECT_EQ(result.restarts, 0);
}

TEST(InverseKinematics, ShrinkingWindowOfEquation320) {
  EXPECT_DOUBLE_EQ(ShrinkingSearchWindow(0), std::numbers::pi);
  EXPECT_DOUBLE_EQ(ShrinkingSearchWindow(5), std::numbers::pi / 2.0);
  EXPECT_DOUBLE_EQ(ShrinkingSearchWindow(20), std::numbers::pi / 5.0);
  EXPECT_THROW((void)ShrinkingSearchWindow(-1), ContractViolation);
}

TEST(InverseKinematics, SearchWindowKeepsTheSolutionNearTheSeed) {
  const KinematicModel robot = Irb120Model();
  IkOptions options;
  options.search_window = 0.05;
  const IkSolver solver(robot, options);
  JointVector truth(6);
  truth << 0.1, -0.3, 0.2, 1.0, -0.8, 2.0;
  const Pose target = robot.FlangePose(truth);
  // The solution is 0.2 rad from the seed: outside a 0.05 rad window.
  JointVector far_seed = truth;
  far_seed[0] += 0.2;
  const IkResult result = solver.Solve(target, far_seed);
  EXPECT_EQ(result.status, IkStatus::kNotConverged);
  EXPECT_LE((result.q - far_seed).cwiseAbs().maxCoeff(), 0.05 + 1e-12);
  JointVector near_seed = truth;
  near_seed[0] += 0.03;
  EXPECT_TRUE(solver.Solve(target, near_seed).ok());
}

TEST(InverseKinematics, BadInputGivesAStatusNotACrash) {
  const KinematicModel robot = Irb120Model();
  const IkSolver solver(robot);
  const Pose reachable = robot.FlangePose(JointVector::Zero(6));

  const IkResult wrong_count = solver.Solve(reachable, JointVector::Zero(5));
  EXPECT_EQ(wrong_count.status, IkStatus::kInvalidInput);
  EXPECT_THAT(wrong_count.message, HasSubstr("5 joint values given"));

  JointVector nan_seed = JointVector::Zero(6);
  nan_seed[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.Solve(reachable, nan_seed).status, IkStatus::kInvalidInput);

  Pose bad_target = reachable;
  bad_target.translation().x() = std::numeric_limits<double>::infinity();
  const IkResult inf_target = solver.Solve(bad_target, JointVector::Zero(6));
  EXPECT_EQ(inf_target.status, IkStatus::kInvalidInput);
  EXPECT_THAT(inf_target.message, HasSubstr("target pose"));

  JointVector outside = JointVector::Zero(6);
  outside[2] = 1.5;  // joint 3 allows at most +70 deg = 1.22 rad
  const IkResult seed_outside = solver.Solve(reachable, outside);
  EXPECT_EQ(seed_outside.status, IkStatus::kSeedOutsideLimits);
  EXPECT_THAT(seed_outside.message, HasSubstr("joint 3 ('joint_3') = 1.5 is outside"));

  const Pose far_away = PoseFromPositionRotationVector({2.0, 0.0, 0.5}, {0, 0, 0});
  const IkResult unreachable = solver.Solve(far_away, JointVector::Zero(6));
  EXPECT_EQ(unreachable.status, IkStatus::kUnreachable);
  EXPECT_STREQ(IkStatusName(unreachable.status), "unreachable");
  EXPECT_THAT(unreachable.message, HasSubstr("beyond the reach bound"));

  // Inside the bounding sphere but out of reach (1 m straight up above the
  // shoulder is more than the stretched arm's 0.65 m).
  IkOptions few_restarts;
  few_restarts.max_restarts = 5;
  const IkSolver quick(robot, few_restarts);
  const Pose too_high = PoseFromPositionRotationVector({0.0, 0.0, 0.29 + 0.7}, {0, 0, 0});
  const IkResult not_converged = quick.Solve(too_high, JointVector::Zero(6));
  EXPECT_EQ(not_converged.status, IkStatus::kNotConverged);
  EXPECT_EQ(not_converged.restarts, 5);
  EXPECT_TRUE(robot.WithinLimits(not_converged.q));  // even the failed best attempt
  EXPECT_THAT(not_converged.message, HasSubstr("may be unreachable"));

  IkOptions invalid;
  invalid.max_iterations = 0;
  EXPECT_THAT(invalid.Validate().message(), HasSubstr("max_iterations"));
  EXPECT_THROW(IkSolver(robot, invalid), ContractViolation);
}

TEST(InverseKinematics, RequireSeedBranchReturnsTheSeedsWristFlip) {
  const KinematicModel robot = Irb120Model();
  JointVector truth(6);
  truth << 0.3, 0.2, -0.4, 0.5, 0.7, -1.0;
  // The same flange pose with the wrist flipped: q4 - pi, -q5, q6 + pi.
  JointVector flipped = truth;
  flipped[3] -= std::numbers::pi;
  flipped[4] = -flipped[4];
  flipped[5] += std::numbers::pi;
  const Pose target = robot.FlangePose(truth);
  ASSERT_LT(Distance(robot.FlangePose(flipped), target).position, 1e-12);
  // A seed 0.3 rad away from the flipped solution, on its branch.
  const JointVector seed = flipped + JointVector::Constant(6, 0.3);
  IkOptions options;
  options.branch_policy = IkBranchPolicy::kRequireSeed;
  const IkResult result = IkSolver(robot, options).Solve(target, seed);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(SphericalWristConfiguration(robot, result.q), SphericalWristConfiguration(robot, seed));
  EXPECT_MATRIX_NEAR(result.q, flipped, 1e-8);
}

TEST(InverseKinematics, DeterministicForAGivenRandomSeed) {
  const KinematicModel robot = Irb120Model();
  const IkSolver solver(robot);
  std::mt19937_64 rng(53);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose target = robot.FlangePose(RandomJoints(robot, rng));
    const JointVector seed = RandomJoints(robot, rng);
    const IkResult a = solver.Solve(target, seed);
    const IkResult b = solver.Solve(target, seed);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_MATRIX_NEAR(a.q, b.q, 0.0);
  }
}

TEST(IkOptions, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<IkOptions>({
      {[](auto& o) { o.max_iterations = 0; }, "max_iterations must be at least 1, got 0"},
      {[](auto& o) { o.position_tolerance = 0.0; }, "position_tolerance must be positive, got 0"},
      {[](auto& o) { o.rotation_tolerance = -1e-10; },
       "rotation_tolerance must be positive, got -1e-10"},
      {[](auto& o) { o.max_step = std::nan(""); }, "max_step must be positive, got nan"},
      {[](auto& o) { o.initial_damping = 0.0; }, "initial_damping must be positive, got 0"},
      {[](auto& o) { o.max_restarts = -1; }, "max_restarts must not be negative, got -1"},
      // INT_MAX restarts would overflow the attempt count (seeded + restarts).
      {[](auto& o) { o.max_restarts = 2147483647; },
       "max_restarts must be at most 100000, got 2147483647"},
      {[](auto& o) { o.max_iterations = 100001; },
       "max_iterations must be at most 100000, got 100001"},
      {[](auto& o) { o.search_window = -0.1; }, "search_window must not be negative, got -0.1"},
      {[](auto& o) { o.limit_margin = -0.01; }, "limit_margin must not be negative, got -0.01"},
  });
}

}  // namespace
}  // namespace vilc
