#include "vilc/odometry/pair_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/geometry/so3.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// A textured plane 2 m in front of the reference camera (depth 2000 mm),
// seen again after (R, t): the current image is the reference warped by
// H = K (R + t n^T / d) K^-1.
class PairFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(WriteRosCameraInfo(dir_ / "camera.yaml", MakeCameraInfo(camera_, "test")).ok());
    cv::Mat noise(camera_.height, camera_.width, CV_8UC1);
    cv::RNG rng(3);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(noise, reference_, cv::Size(0, 0), 2.0);
    cv::normalize(reference_, reference_, 0, 255, cv::NORM_MINMAX);
    ASSERT_TRUE(cv::imwrite(dir_ / "reference.png", reference_));
    ASSERT_TRUE(cv::imwrite(dir_ / "depth.png",
                            cv::Mat(camera_.height, camera_.width, CV_16UC1, cv::Scalar(2000))));
    const Eigen::Matrix3d k = camera_.CameraMatrix();
    const Eigen::Matrix3d h =
        k * (ExpSO3(theta_) + t_ * Eigen::Vector3d(0, 0, 1).transpose() / 2.0) * k.inverse();
    cv::Mat h_cv(3, 3, CV_64F);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        h_cv.at<double>(i, j) = h(i, j);
      }
    }
    cv::Mat current;
    cv::warpPerspective(reference_, current, h_cv, reference_.size(), cv::INTER_LINEAR,
                        cv::BORDER_REFLECT);
    ASSERT_TRUE(cv::imwrite(dir_ / "current.png", current));
    request_.camera = dir_ / "camera.yaml";
    request_.reference = dir_ / "reference.png";
    request_.reference_depth = dir_ / "depth.png";
    request_.current = dir_ / "current.png";
  }

  std::string Error() {
    std::vector<std::string> warnings;
    return EstimatePairFromFiles(request_, &warnings).status().message();
  }

  testing::TempDir dir_;
  CameraModel camera_ = CameraModel::Pinhole(640, 480, 500.0, 500.0);
  cv::Mat reference_;
  const Eigen::Vector3d theta_{0.004, -0.006, 0.003};
  const Eigen::Vector3d t_{0.02, -0.01, 0.03};
  PairFilesRequest request_;
};

TEST_F(PairFilesTest, RecoversTheMotionOfAWarpedPlane) {
  std::vector<std::string> warnings;
  StatusOr<PairResult> result = EstimatePairFromFiles(request_, &warnings);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_TRUE(result->estimate.ok()) << result->estimate.message;
  EXPECT_TRUE(warnings.empty());
  const Pose& estimate = result->estimate.current_from_reference;
  EXPECT_LT((estimate.translation() - t_).norm(), 2e-3);
  EXPECT_LT(RotationAngle(estimate.linear() * ExpSO3(theta_).transpose()), 1e-3);
  const nlohmann::json json = nlohmann::json::parse(PairResultJson(*result, -1));
  EXPECT_EQ(json["status"], "ok");
  const Eigen::Vector3d r = LogSO3(estimate.linear());
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(json["rotation_vector"][k].get<double>(), r[k]);
    EXPECT_DOUBLE_EQ(json["translation"][k].get<double>(), estimate.translation()[k]);
  }
  EXPECT_EQ(json["inliers"], result->estimate.depth_inliers + result->estimate.bearing_inliers);
  EXPECT_EQ(json["matches"], result->matches);
  ASSERT_EQ(json["covariance"].size(), 6u);
  EXPECT_DOUBLE_EQ(json["covariance"][2][4].get<double>(), result->estimate.covariance(2, 4));
  // Indented, the same document.
  EXPECT_EQ(nlohmann::json::parse(PairResultJson(*result, 2)), json);
}

TEST_F(PairFilesTest, TheThesisResidualsWithoutRansacToo) {
  request_.residuals = "demo";
  request_.no_ransac = true;
  std::vector<std::string> warnings;
  const PairResult result = EstimatePairFromFiles(request_, &warnings).value();
  ASSERT_TRUE(result.estimate.ok()) << result.estimate.message;
  EXPECT_LT((result.estimate.current_from_reference.translation() - t_).norm(), 2e-3);
}

TEST_F(PairFilesTest, RequestErrors) {
  request_.residuals = "pixels";
  EXPECT_EQ(Error(), "--residuals must be demo or ml, not 'pixels'");
  request_.residuals = "ml";
  request_.sigma = 0.0;
  EXPECT_EQ(Error(), "--sigma must be positive");
  request_.sigma = 1.0;
  request_.reference_map = dir_ / "map";
  EXPECT_EQ(Error(), "give either --reference (with --reference-depth) or --reference-map");
  request_.reference.clear();
  EXPECT_THAT(Error(), HasSubstr("--reference-map needs --waypoint N"));
  request_.waypoint = 0;
  EXPECT_THAT(Error(), HasSubstr("map.vmap"));
  request_.reference_map.clear();
  request_.reference = dir_ / "reference.png";
  request_.reference_depth = dir_ / "reference.png";
  EXPECT_EQ(Error(), "the reference depth must be a 16-bit single-channel PNG");
  request_.reference_depth.clear();
  request_.current = dir_ / "none.png";
  EXPECT_EQ(Error(), "current image '" + dir_ / "none.png" + "' does not exist");
  request_.current = dir_.Write("empty.png", "");
  EXPECT_THAT(Error(), HasSubstr("cannot read current image"));
  request_.camera.clear();
  EXPECT_EQ(Error(), "--reference needs --camera");
}

TEST_F(PairFilesTest, ACurrentImageOfAnotherSizeIsInvalidInput) {
  cv::Mat small;
  cv::resize(reference_, small, cv::Size(320, 240));
  ASSERT_TRUE(cv::imwrite(dir_ / "small.png", small));
  request_.current = dir_ / "small.png";
  EXPECT_THAT(Error(), HasSubstr("320x240"));
}

TEST(PairFiles, JsonOfAResult) {
  PairResult result;
  result.estimate.status = OdometryStatus::kOk;
  result.estimate.current_from_reference =
      PoseFromPositionRotationVector({0.01, -0.02, 0.03}, {0.0, 0.0, 0.25});
  result.estimate.covariance = Matrix6d::Identity() * 1e-6;
  result.estimate.covariance(0, 5) = 2e-7;
  result.estimate.depth_inliers = 40;
  result.estimate.bearing_inliers = 7;
  result.estimate.depth_matches = 45;
  result.estimate.iterations = 6;
  result.matches = 60;
  result.reference_features = 500;
  result.current_features = 480;
  const nlohmann::json json = nlohmann::json::parse(PairResultJson(result, -1));
  EXPECT_EQ(json["status"], "ok");
  EXPECT_NEAR(json["rotation_vector"][2].get<double>(), 0.25, 1e-15);
  EXPECT_DOUBLE_EQ(json["translation"][1].get<double>(), -0.02);
  EXPECT_EQ(json["inliers"], 47);
  EXPECT_EQ(json["inliers_with_depth"], 40);
  EXPECT_EQ(json["inliers_without_depth"], 7);
  EXPECT_EQ(json["matches"], 60);
  EXPECT_EQ(json["matches_with_depth"], 45);
  EXPECT_EQ(json["reference_features"], 500);
  EXPECT_EQ(json["current_features"], 480);
  EXPECT_DOUBLE_EQ(json["covariance"][0][5].get<double>(), 2e-7);
  EXPECT_DOUBLE_EQ(json["covariance"][5][0].get<double>(), 0.0);
  EXPECT_EQ(json["iterations"], 6);
  EXPECT_EQ(PairResultJson(result, 2).find("{\n  \"status\": \"ok\",\n"), 0u);
}

}  // namespace
}  // namespace vilc
