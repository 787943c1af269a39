#include "vilc/robot/kinematic_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "vilc/robot/irb120.h"
#include "vilc/robot/robot_test_util.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using testing::NumericalJacobian;
using testing::RandomJoints;
constexpr double kPi = std::numbers::pi;

JointVector Joints(std::initializer_list<double> values) {
  JointVector q(static_cast<int>(values.size()));
  int i = 0;
  for (double v : values) {
    q[i++] = v;
  }
  return q;
}

TEST(Irb120, FlangeAtZeroMatchesProductData) {
  const KinematicModel robot = Irb120Model();
  const Pose flange = robot.FlangePose(JointVector::Zero(6));
  EXPECT_MATRIX_NEAR(flange.translation(), Eigen::Vector3d(0.374, 0.0, 0.630), 1e-15);
  // tool0: z out of the flange (+x), x pointing down, y = +y.
  Eigen::Matrix3d expected;
  expected.col(0) = -Eigen::Vector3d::UnitZ();
  expected.col(1) = Eigen::Vector3d::UnitY();
  expected.col(2) = Eigen::Vector3d::UnitX();
  EXPECT_MATRIX_NEAR(flange.linear(), expected, 1e-15);
}

TEST(Irb120, HandComputedPoses) {
  const KinematicModel robot = Irb120Model();
  // Axis 1 by +90 deg swings the arm to +y.
  EXPECT_MATRIX_NEAR(robot.FlangePose(Joints({kPi / 2, 0, 0, 0, 0, 0})).translation(),
                     Eigen::Vector3d(0.0, 0.374, 0.630), 1e-15);
  // Axis 2 by +90 deg tips the whole arm forward about the shoulder
  // (0, 0, 0.29): the shoulder->flange vector (0.374, 0, 0.34) becomes (0.34, 0, -0.374).
  EXPECT_MATRIX_NEAR(robot.FlangePose(Joints({0, kPi / 2, 0, 0, 0, 0})).translation(),
                     Eigen::Vector3d(0.34, 0.0, 0.29 - 0.374), 1e-15);
  // Axis 5 by +90 deg turns the 72 mm wrist-to-flange segment from +x to -z.
  EXPECT_MATRIX_NEAR(robot.FlangePose(Joints({0, 0, 0, 0, kPi / 2, 0})).translation(),
                     Eigen::Vector3d(0.302, 0.0, 0.63 - 0.072), 1e-15);
}

TEST(Irb120, LimitsAreThesisTable42) {
  const KinematicModel robot = Irb120Model();
  const double deg = kPi / 180.0;
  EXPECT_NEAR(robot.upper_limits()[0], 165 * deg, 1e-15);
  EXPECT_NEAR(robot.lower_limits()[2], -110 * deg, 1e-15);
  EXPECT_NEAR(robot.upper_limits()[2], 70 * deg, 1e-15);
  EXPECT_NEAR(robot.upper_limits()[5], 400 * deg, 1e-15);
  EXPECT_NEAR(robot.max_velocities()[3], 320 * deg, 1e-15);
  EXPECT_NEAR(robot.max_velocities()[5], 420 * deg, 1e-15);
}

TEST(KinematicModel, ModifiedDhOfTheSameArmGivesTheSameFlange) {
  // Regrouping the standard product Rz Tz [Tx Rx][Rz Tz] ... gives the
  // modified table: row i holds (a_{i-1}, alpha_{i-1}, d_i, theta_i).
  const std::vector<DhRow> standard = Irb120DhTable();
  std::vector<DhRow> modified;
  for (size_t i = 0; i < standard.size(); ++i) {
    DhRow row = standard[i];
    row.a = i == 0 ? 0.0 : standard[i - 1].a;
    row.alpha = i == 0 ? 0.0 : standard[i - 1].alpha;
    modified.push_back(row);
  }
  const Pose tail = MakePose(
      Eigen::AngleAxisd(standard.back().alpha, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::Vector3d(standard.back().a, 0, 0));
  StatusOr<KinematicModel> craig =
      KinematicModel::FromDh("craig", modified, DhConvention::kModified, Irb120JointLimits(), tail);
  ASSERT_TRUE(craig.ok()) << craig.status().ToString();
  const KinematicModel robot = Irb120Model();
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 1000; ++trial) {
    const JointVector q = RandomJoints(robot, rng);
    EXPECT_MATRIX_NEAR(craig->FlangePose(q).matrix(), robot.FlangePose(q).matrix(), 1e-14);
  }
}

TEST(KinematicModel, ProductOfExponentialsFromHandDerivedScrewsMatchesDh) {
  // Screw axes of the IRB 120 at q = 0, read off the drawing: direction and
  // a point on each axis, v = -omega x p.
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> axes = {
      {Eigen::Vector3d::UnitZ(), {0, 0, 0}},        {Eigen::Vector3d::UnitY(), {0, 0, 0.29}},
      {Eigen::Vector3d::UnitY(), {0, 0, 0.56}},     {Eigen::Vector3d::UnitX(), {0, 0, 0.63}},
      {Eigen::Vector3d::UnitY(), {0.302, 0, 0.63}}, {Eigen::Vector3d::UnitX(), {0.374, 0, 0.63}}};
  std::vector<ScrewAxis> screws;
  for (const auto& [omega, point] : axes) {
    screws.push_back({omega, -omega.cross(point)});
  }
  Eigen::Matrix3d home_rotation;
  home_rotation << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  const Pose home = MakePose(home_rotation, Eigen::Vector3d(0.374, 0, 0.63));
  StatusOr<KinematicModel> poe =
      KinematicModel::FromProductOfExponentials("poe", screws, home, Irb120JointLimits());
  ASSERT_TRUE(poe.ok()) << poe.status().ToString();
  const KinematicModel robot = Irb120Model();
  std::mt19937_64 rng(22);
  for (int trial = 0; trial < 1000; ++trial) {
    const JointVector q = RandomJoints(robot, rng);
    EXPECT_MATRIX_NEAR(poe->FlangePose(q).matrix(), robot.FlangePose(q).matrix(), 1e-14);
    EXPECT_MATRIX_NEAR(poe->GeometricJacobian(q), robot.GeometricJacobian(q), 1e-14);
  }
}

TEST(KinematicModel, JacobianMatchesFiniteDifferencesWithAndWithoutTool) {
  const KinematicModel robot = Irb120Model();
  const Pose flange_from_tool =
      PoseFromPositionRotationVector({0.02, -0.06, 0.05}, {0.1, 0.2, -0.3});
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 500; ++trial) {
    const JointVector q = RandomJoints(robot, rng);
    // Central differences are accurate to ~h^2 * |d3 f| + eps / h ~ 1e-10.
    EXPECT_MATRIX_NEAR(robot.GeometricJacobian(q), NumericalJacobian(robot, q, Pose::Identity()),
                       1e-8);
    EXPECT_MATRIX_NEAR(robot.GeometricJacobian(q, flange_from_tool),
                       NumericalJacobian(robot, q, flange_from_tool), 1e-8);
  }
}

TEST(KinematicModel, PrismaticJointsHaveLinearColumns) {
  // A Cartesian gantry (x, y, z slides) with a final revolute wrist.
  std::vector<Joint> joints(4);
  const Eigen::Vector3d axes[] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                  Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()};
  for (int i = 0; i < 4; ++i) {
    joints[i].type = i < 3 ? JointType::kPrismatic : JointType::kRevolute;
    joints[i].axis = axes[i];
  }
  StatusOr<KinematicModel> gantry = KinematicModel::Create(
      "gantry", joints, PoseFromPositionRotationVector({0.1, 0, 0}, {0, 0, 0}));
  ASSERT_TRUE(gantry.ok());
  const JointVector q = Joints({0.2, -0.3, 0.4, kPi / 2});
  EXPECT_MATRIX_NEAR(gantry->FlangePose(q).translation(), Eigen::Vector3d(0.2, -0.2, 0.4), 1e-15);
  EXPECT_MATRIX_NEAR(gantry->GeometricJacobian(q), NumericalJacobian(*gantry, q, Pose::Identity()),
                     1e-9);
}

TEST(KinematicModel, LinkPosesEndWithTheFlange) {
  const KinematicModel robot = Irb120Model();
  const JointVector q = Joints({0.1, -0.2, 0.3, -0.4, 0.5, -0.6});
  const std::vector<Pose> links = robot.LinkPoses(q);
  ASSERT_EQ(links.size(), 7u);
  EXPECT_MATRIX_NEAR(links.back().matrix(), robot.FlangePose(q).matrix(), 0.0);
  // Standard DH frame 4 and 5 share the wrist centre as origin.
  EXPECT_MATRIX_NEAR(links[3].translation(), links[4].translation(), 1e-15);
}

TEST(KinematicModel, RejectsBadJointVectors) {
  const KinematicModel robot = Irb120Model();
  EXPECT_THAT(robot.CheckJoints(JointVector::Zero(5)).message(),
              HasSubstr("5 joint values given, the model 'abb_irb120' has 6 joints"));
  JointVector q = JointVector::Zero(6);
  q[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(robot.CheckJoints(q).message(), HasSubstr("joint 3 ('joint_3') is not finite"));
  q[2] = 1.3;  // above +70 deg
  EXPECT_THAT(robot.CheckLimits(q).message(), HasSubstr("joint 3 ('joint_3') = 1.3 is outside"));
  EXPECT_FALSE(robot.WithinLimits(q));
  EXPECT_THROW((void)robot.FlangePose(JointVector::Zero(7)), ContractViolation);
}

TEST(KinematicModel, RejectsBadDescriptions) {
  std::vector<Joint> joints(2);
  joints[1].axis = Eigen::Vector3d(1, 1, 0);
  EXPECT_THAT(KinematicModel::Create("x", joints, Pose::Identity()).status().message(),
              HasSubstr("axis must be a unit vector"));
  joints[1].axis = Eigen::Vector3d::UnitX();
  joints[0].lower = 2.0;
  EXPECT_THAT(KinematicModel::Create("x", joints, Pose::Identity()).status().message(),
              HasSubstr("lower limit 2 must not exceed upper limit 1"));
  joints[0].lower = -1.0;
  joints[0].max_velocity = 0.0;
  EXPECT_THAT(KinematicModel::Create("x", joints, Pose::Identity()).status().message(),
              HasSubstr("maximum velocity 0 must be positive"));
  EXPECT_FALSE(KinematicModel::Create("x", {}, Pose::Identity()).ok());
  EXPECT_THAT(
      KinematicModel::FromDh("x", Irb120DhTable(), DhConvention::kStandard, {}).status().message(),
      HasSubstr("0 joint limits given for 6 joints"));
  const std::vector<ScrewAxis> pitched = {{Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, 0.1)}};
  EXPECT_THAT(
      KinematicModel::FromProductOfExponentials("x", pitched, Pose::Identity(), {{-1, 1, 1}})
          .status()
          .message(),
      HasSubstr("non-zero pitch"));
}

TEST(KinematicModel, ReachBoundContainsEveryReachablePoint) {
  const KinematicModel robot = Irb120Model();
  std::mt19937_64 rng(24);
  double farthest = 0.0;
  for (int trial = 0; trial < 20000; ++trial) {
    farthest = std::max(farthest, robot.FlangePose(RandomJoints(robot, rng)).translation().norm());
  }
  EXPECT_LE(farthest, robot.ReachBound());
  // Sum of the link offsets 0.29 + 0.27 + 0.07 + 0.302 + 0.072.
  EXPECT_NEAR(robot.ReachBound(), 1.004, 1e-12);
}

}  // namespace
}  // namespace vilc
