#include "vilc/robot/arm_configuration.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace vilc
