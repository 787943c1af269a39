#include "vilc/metrics/trajectory_error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace vilc {
namespace {

TEST(TrajectoryError, HandComputedCases) {
  // Pure translation errors of 3 mm and 4 mm: ATE_pos = sqrt((9 + 16) / 2) mm.
  const std::vector<Pose> truth = {PoseFromPositionRotationVector({0, 0, 0}, {0, 0, 0}),
                                   PoseFromPositionRotationVector({1, 0, 0}, {0, 0, 0})};
  const std::vector<Pose> shifted = {PoseFromPositionRotationVector({0.003, 0, 0}, {0, 0, 0}),
                                     PoseFromPositionRotationVector({1, 0.004, 0}, {0, 0, 0})};
  const TrajectoryError e = *ComputeTrajectoryError(truth, shifted);
  EXPECT_NEAR(e.ate_position, std::sqrt(12.5) * 1e-3, 1e-15);
  EXPECT_EQ(e.ate_rotation, 0.0);
  EXPECT_NEAR(e.rms_position_difference, e.ate_position, 1e-15);
  // A rotation of 2 mrad about z of the estimate at (1, 0, 0): dR = Rz(-0.002),
  // dp = p - dR p^ = (1 - cos, sin, 0) -> |dp| = 2 sin(0.001); the plain
  // position difference is 0.
  const std::vector<Pose> one = {truth[1]};
  const std::vector<Pose> turned = {PoseFromPositionRotationVector({1, 0, 0}, {0, 0, 0.002})};
  const TrajectoryError r = *ComputeTrajectoryError(one, turned);
  EXPECT_NEAR(r.ate_rotation, 0.002, 1e-15);
  EXPECT_NEAR(r.ate_position, 2.0 * std::sin(0.001), 1e-15);
  EXPECT_EQ(r.rms_position_difference, 0.0);
}

TEST(TrajectoryError, VelocityTerm) {
  const std::vector<Pose> poses = {Pose::Identity(), Pose::Identity()};
  const TrajectoryError e =
      *ComputeTrajectoryError(poses, poses, {{0.1, 0, 0}, {0, 0.2, 0}}, {{0.1, 0, 0}, {0, 0.1, 0}});
  EXPECT_NEAR(e.ate_velocity, std::sqrt(0.01 / 2.0), 1e-15);
}

TEST(TrajectoryError, RejectsMismatchedInput) {
  EXPECT_THAT(ComputeTrajectoryError({Pose::Identity()}, {}).status().message(),
              ::testing::HasSubstr("got 1 and 0"));
  EXPECT_FALSE(
      ComputeTrajectoryError({Pose::Identity()}, {Pose::Identity()}, {{0, 0, 0}}, {}).ok());
}

}  // namespace
}  // namespace vilc
