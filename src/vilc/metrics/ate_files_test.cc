#include "vilc/metrics/ate_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// A reference trajectory and the same trajectory shifted by 1 cm in world x.
class AteFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::vector<StampedPose> reference;
    std::vector<StampedPose> estimate;
    for (int i = 0; i < 10; ++i) {
      const Pose pose =
          PoseFromPositionRotationVector({0.1 * i, 0.02 * i * i, 0.5}, {0.0, 0.1 * i, 0.05 * i});
      reference.push_back({0.1 * i, pose});
      Pose shifted = pose;
      shifted.translation() += Eigen::Vector3d(0.01, 0.0, 0.0);
      estimate.push_back({0.1 * i + 0.001, shifted});
    }
    ASSERT_TRUE(WriteTumTrajectory(request_.reference = dir_ / "ref.tum", reference).ok());
    ASSERT_TRUE(WriteTumTrajectory(request_.estimate = dir_ / "est.tum", estimate).ok());
  }

  testing::TempDir dir_;
  AteFilesRequest request_;
};

TEST_F(AteFilesTest, ShiftedTrajectoryWithAndWithoutAlignment) {
  const StampedTrajectoryError plain = ComputeAteOfFiles(request_).value();
  EXPECT_EQ(plain.pairs, 10);
  EXPECT_NEAR(plain.error.rms_position_difference, 0.01, 1e-9);
  EXPECT_NEAR(plain.error.ate_rotation, 0.0, 1e-9);
  request_.align = "se3";
  const StampedTrajectoryError aligned = ComputeAteOfFiles(request_).value();
  EXPECT_NEAR(aligned.error.rms_position_difference, 0.0, 1e-9);
  EXPECT_NEAR(aligned.alignment.translation().x(), -0.01, 1e-9);
  // Timestamps 1 ms apart do not associate within 0.5 ms.
  request_.max_time_difference = 0.0005;
  EXPECT_FALSE(ComputeAteOfFiles(request_).ok());
}

TEST_F(AteFilesTest, InputErrors) {
  request_.align = "sim3";
  EXPECT_EQ(ComputeAteOfFiles(request_).status().message(),
            "--align must be none or se3, got 'sim3'");
  request_.align = "none";
  request_.max_time_difference = -1.0;
  EXPECT_EQ(ComputeAteOfFiles(request_).status().message(), "--max-time-difference must be >= 0");
  request_.max_time_difference = 0.01;
  request_.estimate = dir_ / "missing.tum";
  EXPECT_THAT(ComputeAteOfFiles(request_).status().message(), HasSubstr("missing.tum"));
}

TEST(AteFiles, JsonAndText) {
  StampedTrajectoryError result;
  result.pairs = 3;
  result.error.ate_position = 0.5;
  result.error.ate_rotation = 0.25;
  result.error.ate_velocity = 0.125;
  result.error.rms_position_difference = 0.75;
  const StatusOr<std::string> json = AteJson(result, "se3");
  ASSERT_TRUE(json.ok()) << json.status().ToString();
  EXPECT_EQ(*json,
            "{\n  \"align\": \"se3\",\n  \"ate_position_m\": 0.5,\n  \"ate_rotation_rad\": 0.25,\n"
            "  \"ate_velocity_mps\": 0.125,\n  \"pairs\": 3,\n"
            "  \"rms_position_difference_m\": 0.75\n}");
  EXPECT_EQ(AteText(result, "none"),
            "pairs 3  ATE position 0.5 m  rotation 0.25 rad  velocity 0.125 m/s  "
            "(plain position RMS 0.75 m, align none)\n");
}

// JSON has no NaN: a figure that is not a number is an error, not null.
TEST(AteFiles, ANonFiniteFigureIsAnErrorNamingIt) {
  StampedTrajectoryError result;
  result.pairs = 1;
  result.error.ate_velocity = std::nan("");
  const StatusOr<std::string> json = AteJson(result, "none");
  EXPECT_EQ(json.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(json.status().message(),
            "the ATE: ate_velocity_mps is not a finite number: the result is not usable");
}

}  // namespace
}  // namespace vilc
