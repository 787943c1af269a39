#include "vilc/geometry/pose_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

TEST(TumTrajectory, ParsesCommentsAndPoses) {
  // A 90 degree rotation about z: q = (0, 0, sin 45, cos 45).
  const std::string text =
      "# timestamp tx ty tz qx qy qz qw\n"
      "\n"
      "1.5 0.1 0.2 0.3 0 0 0.70710678118654752 0.70710678118654752\n"
      "2.0 0 0 0 0 0 0 1\r\n";
  StatusOr<std::vector<StampedPose>> poses = ParseTumTrajectory(text);
  ASSERT_TRUE(poses.ok()) << poses.status().ToString();
  ASSERT_EQ(poses->size(), 2u);
  EXPECT_DOUBLE_EQ((*poses)[0].time, 1.5);
  EXPECT_MATRIX_NEAR((*poses)[0].pose.translation(), Eigen::Vector3d(0.1, 0.2, 0.3), 0.0);
  EXPECT_MATRIX_NEAR((*poses)[0].pose.linear() * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                     1e-15);
}

TEST(TumTrajectory, FormatParseRoundTripIsExact) {
  std::vector<StampedPose> poses;
  for (int i = 0; i < 5; ++i) {
    poses.push_back({0.1 * i, PoseFromPositionRotationVector({0.1 * i, -0.2, 0.3 + i},
                                                             {0.01 * i, 0.3, -0.2 * i})});
  }
  StatusOr<std::vector<StampedPose>> back = ParseTumTrajectory(FormatTumTrajectory(poses));
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ((*back)[i].time, poses[i].time);
    EXPECT_MATRIX_NEAR((*back)[i].pose.matrix(), poses[i].pose.matrix(), 1e-15);
  }
}

TEST(TumTrajectory, ReportsLineOfBadInput) {
  const auto short_line = ParseTumTrajectory("0 0 0 0 0 0 0 1\n1 2 3\n");
  ASSERT_FALSE(short_line.ok());
  EXPECT_THAT(short_line.status().message(), HasSubstr("line 2"));
  EXPECT_THAT(short_line.status().message(), HasSubstr("found 3"));

  const auto not_number = ParseTumTrajectory("0 0 0 0 0 0 x 1\n");
  ASSERT_FALSE(not_number.ok());
  EXPECT_THAT(not_number.status().message(), HasSubstr("value 7"));

  const auto nan = ParseTumTrajectory("0 nan 0 0 0 0 0 1\n");
  EXPECT_FALSE(nan.ok());

  const auto bad_quaternion = ParseTumTrajectory("0 0 0 0 0 0 0 0.5\n");
  ASSERT_FALSE(bad_quaternion.ok());
  EXPECT_THAT(bad_quaternion.status().message(), HasSubstr("quaternion norm 0.5"));
}

TEST(TumTrajectory, WritesAtomicallyAndReadsBack) {
  const auto dir = std::filesystem::temp_directory_path() / "vilc_pose_io_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "traj.tum").string();
  const std::vector<StampedPose> poses = {
      {0.0, PoseFromPositionRotationVector({1, 2, 3}, {0, 0, 0})}};
  ASSERT_TRUE(WriteTumTrajectory(path, poses).ok());
  StatusOr<std::vector<StampedPose>> back = ReadTumTrajectory(path);
  ASSERT_TRUE(back.ok());
  EXPECT_MATRIX_NEAR(back->front().pose.translation(), Eigen::Vector3d(1, 2, 3), 0.0);
  EXPECT_EQ(ReadTumTrajectory((dir / "missing.tum").string()).status().code(),
            StatusCode::kNotFound);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vilc
