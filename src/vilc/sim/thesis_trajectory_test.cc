#include "vilc/sim/thesis_trajectory.h"

#include <gtest/gtest.h>

#include "vilc/robot/arm_configuration.h"
#include "vilc/robot/irb120.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

TEST(ThesisPath, TriangleWith23WaypointsOnOneBranch) {
  const KinematicModel robot = Irb120Model();
  StatusOr<ThesisPath> path = MakeThesisPath(robot);
  ASSERT_TRUE(path.ok()) << path.status().ToString();
  ASSERT_EQ(path->joints.size(), 23u);
  // Sides 0.24, 0.20, 0.20 m share 22 intervals as 8, 7, 7.
  EXPECT_EQ(path->corner_b, 8);
  EXPECT_EQ(path->corner_c, 15);
  EXPECT_MATRIX_NEAR(path->base_from_flange[8].translation(), ThesisCornerB(), 1e-15);
  EXPECT_MATRIX_NEAR(path->base_from_flange[15].translation(), ThesisCornerC(), 1e-15);
  EXPECT_MATRIX_NEAR(path->base_from_flange.front().translation(),
                     path->base_from_flange.back().translation(), 1e-15);
  const auto branch = SphericalWristConfiguration(robot, path->joints.front());
  for (size_t i = 0; i < path->joints.size(); ++i) {
    EXPECT_TRUE(robot.WithinLimits(path->joints[i]));
    EXPECT_MATRIX_NEAR(robot.FlangePose(path->joints[i]).matrix(),
                       path->base_from_flange[i].matrix(), 1e-9);
    EXPECT_EQ(SphericalWristConfiguration(robot, path->joints[i]), branch) << "waypoint " << i;
    if (i > 0) {
      // Neighbouring waypoints are ~3 cm apart. The constant flange
      // orientation makes axes 4 and 6 counter-rotate axis 1 (q5 is only
      // 0.25-0.76 rad), the largest steps, up to 0.46 rad per waypoint.
      EXPECT_LT((path->joints[i] - path->joints[i - 1]).cwiseAbs().maxCoeff(), 0.5);
    }
  }
}

}  // namespace
}  // namespace vilc
