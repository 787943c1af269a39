#include "vilc/robot/arm_configuration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <Eigen/Geometry>

#include "vilc/robot/irb120.h"

namespace vilc {
namespace {

JointVector Q(double q1, double q2, double q3, double q4, double q5, double q6) {
  JointVector q(6);
  q << q1, q2, q3, q4, q5, q6;
  return q;
}

TEST(ArmConfiguration, Irb120BranchesFlipAtTheirSingularities) {
  const KinematicModel robot = Irb120Model();
  const auto home = SphericalWristConfiguration(robot, Q(0, 0, 0, 0, 0.5, 0));
  ASSERT_TRUE(home.has_value());
  // Wrist flip: the sign of q5.
  const auto flipped = SphericalWristConfiguration(robot, Q(0, 0, 0, 0, -0.5, 0));
  EXPECT_EQ(flipped->wrist, -home->wrist);
  EXPECT_EQ(flipped->elbow, home->elbow);
  EXPECT_EQ(flipped->shoulder, home->shoulder);
  // Elbow: the forearm lines up with the upper arm at q3 = -(90 - atan(70/302)) deg
  // = -1.3431 rad; below that the elbow is on the other side.
  const auto elbow_down = SphericalWristConfiguration(robot, Q(0, 0, -1.6, 0, 0.5, 0));
  EXPECT_EQ(elbow_down->elbow, -home->elbow);
  EXPECT_EQ(elbow_down->wrist, home->wrist);
  // Shoulder: leaning far back puts the wrist centre behind axis 1.
  const auto behind = SphericalWristConfiguration(robot, Q(0, -1.5, 0, 0, 0.5, 0));
  EXPECT_EQ(behind->shoulder, -home->shoulder);
  EXPECT_EQ(behind->elbow, home->elbow);
  // Exactly singular wrist (q5 = 0): sign 0.
  EXPECT_EQ(SphericalWristConfiguration(robot, Q(0, 0, 0, 0, 0, 0))->wrist, 0);
  EXPECT_EQ(home->ToString(), "shoulder -1, elbow +1, wrist +1");
}

TEST(ArmConfiguration, EmptyForArmsWithoutASphericalWrist) {
  std::vector<DhRow> table = Irb120DhTable();
  table[4].a = 0.05;  // axis 6 no longer meets axes 4 and 5
  StatusOr<KinematicModel> offset_wrist =
      KinematicModel::FromDh("offset", table, DhConvention::kStandard, Irb120JointLimits());
  ASSERT_TRUE(offset_wrist.ok());
  EXPECT_FALSE(SphericalWristConfiguration(*offset_wrist, Q(0, 0, 0, 0, 0.5, 0)).has_value());
}

// Joints like waypoint 3 of the thesis path after many corrections (q4 near
// its limit of 2.79 rad): an IK from there that needed restarts may return
// the flipped wrist, pi away in J4 and J6.
TEST(NearestOnSeedBranch, UndoesTheWristFlipAndWholeTurnsWithinTheLimits) {
  const KinematicModel robot = Irb120Model();
  const JointVector seed = Q(-0.1022, -0.0536, 0.4271, 2.70, 0.2952, -2.8118);
  const JointVector moved = Q(-0.1012, -0.0526, 0.4281, 2.701, 0.2962, -2.8108);
  const JointVector flipped = Q(-0.1012, -0.0526, 0.4281, 2.701 - M_PI, -0.2962, -2.8108 + M_PI);
  // The flip is the same flange pose (the identity holds for the IRB 120).
  const Pose a = robot.FlangePose(flipped);
  const Pose b = robot.FlangePose(moved);
  ASSERT_LT((a.translation() - b.translation()).norm(), 1e-12);
  ASSERT_LT(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle(), 1e-12);
  EXPECT_LT((NearestOnSeedBranch(robot, flipped, seed) - moved).norm(), 1e-12);
  // J6 turns through +-400 deg: q6 + 2 pi is the same pose.
  JointVector turned = moved;
  turned[5] += 2.0 * M_PI;
  EXPECT_LT((NearestOnSeedBranch(robot, turned, seed) - moved).norm(), 1e-12);
  // Beyond J4's limit there is no copy on the seed's branch: q stays.
  const JointVector at_limit = Q(-0.1022, -0.0536, 0.4271, 2.7825, 0.2952, -2.8118);
  const JointVector beyond = Q(-0.1022, -0.0536, 0.4274, -0.3477, -0.2975, 0.3235);
  EXPECT_TRUE(NearestOnSeedBranch(robot, beyond, at_limit) == beyond);
  // A solution on the seed's branch stays, however far it is: its flip
  // would be nearer, but on the other branch.
  const JointVector reference = Q(-0.1022, -0.0536, 0.4271, 0.4129, 0.2737, -0.4622);
  EXPECT_TRUE(NearestOnSeedBranch(robot, seed, reference) == seed);
}

TEST(NearestOnSeedBranch, KeepsTheWristOfOtherArms) {
  std::vector<DhRow> table = Irb120DhTable();
  table[4].a = 0.05;
  const KinematicModel offset =
      KinematicModel::FromDh("offset", table, DhConvention::kStandard, Irb120JointLimits()).value();
  const JointVector seed = Q(-0.1022, -0.0536, 0.4271, 2.7825, 0.2952, -2.8118);
  const JointVector flipped = Q(-0.1022, -0.0536, 0.4274, -0.3477, -0.2975, 0.3235);
  EXPECT_TRUE(NearestOnSeedBranch(offset, flipped, seed) == flipped);
}

}  // namespace
}  // namespace vilc
