#include "vilc/geometry/pose_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>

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

// Times of a run or Unix times, increasing; positions of a robot cell.
TEST(TumTrajectory, RefusesTimesAndPositionsOutOfRange) {
  const std::string pose = " 0 0 0 0 0 0 1\n";
  auto error = [](const std::string& text) { return ParseTumTrajectory(text).status().message(); };
  EXPECT_EQ(error("0" + pose + "-999998.9" + pose),
            "line 2: time -999998.9 s is outside the accepted range [0, 10000000000] s");
  EXPECT_EQ(error("1e300" + pose),
            "line 1: time 1e+300 s is outside the accepted range [0, "
            "10000000000] s");
  EXPECT_EQ(error("1" + pose + "1" + pose),
            "line 2: time 1 s is not after the previous pose's (1 s)");
  EXPECT_EQ(error("2" + pose + "# c\n1" + pose),
            "line 3: time 1 s is not after the previous pose's (2 s)");
  EXPECT_EQ(error("0 1e308 0 0 0 0 0 1\n"),
            "line 1: position (1e+308, 0, 0) is 1e+308 m from the origin, beyond the accepted "
            "1000 m");
  EXPECT_THAT(error("0 600 600 600 0 0 0 1\n"), HasSubstr("is 1039.23"));
  // Unix times of the TUM RGB-D benchmark are accepted.
  EXPECT_TRUE(ParseTumTrajectory("1305031102.175304 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 "
                                 "-0.3248\n")
                  .ok());
}

TEST(TumTrajectory, WritesNothingTheReaderWouldRefuse) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "vilc_tum_refused.tum").string();
  std::filesystem::remove(path);
  std::vector<StampedPose> poses = {{1.0, Pose::Identity()}, {0.5, Pose::Identity()}};
  EXPECT_EQ(WriteTumTrajectory(path, poses).message(),
            path + ": pose 1: time 0.5 s is not after the previous pose's (1 s)");
  poses[1].time = 2.0;
  poses[1].pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(WriteTumTrajectory(path, poses).message(), HasSubstr("pose 1: position (nan, 0, 0)"));
  EXPECT_FALSE(std::filesystem::exists(path));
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
