#include "vilc/sim/texture.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/robot/options_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

ProceduralTextureOptions Options(TextureKind kind, uint64_t seed, int size = 512) {
  ProceduralTextureOptions options;
  options.kind = kind;
  options.seed = seed;
  options.width = size;
  options.height = size;
  return options;
}

TEST(TextureTest, SameSeedIsBitIdenticalDifferentSeedDiffers) {
  for (TextureKind kind : {TextureKind::kNoise, TextureKind::kMixed, TextureKind::kLabels}) {
    const cv::Mat a = GenerateTexture(Options(kind, 7));
    const cv::Mat b = GenerateTexture(Options(kind, 7));
    const cv::Mat c = GenerateTexture(Options(kind, 8));
    ASSERT_EQ(a.type(), CV_8UC3);
    ASSERT_EQ(a.size(), cv::Size(512, 512));
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << TextureKindName(kind);
    EXPECT_GT(cv::norm(a, c, cv::NORM_L1) / static_cast<double>(a.total()), 10.0)
        << TextureKindName(kind);
  }
}

// Feature richness: SIFT must find plenty of keypoints on a 1024^2 texture.
TEST(TextureTest, MixedTextureIsRichInSiftFeatures) {
  const cv::Mat rgb = GenerateTexture(Options(TextureKind::kMixed, 3, 1024));
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  std::vector<cv::KeyPoint> keypoints;
  cv::SIFT::create()->detect(grey, keypoints);
  EXPECT_GT(keypoints.size(), 1000U);  // 1763 for this seed
  // And the intensities use a wide range.
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(grey, mean, stddev);
  EXPECT_GT(stddev[0], 35.0);
}

TEST(TextureTest, CheckerboardCornersOnTexelBoundaries) {
  const cv::Mat board = CheckerboardTexture(6, 5, 8);
  ASSERT_EQ(board.size(), cv::Size(48, 40));
  // Margin white, square (1, 1) white (even), square (2, 1) black.
  EXPECT_EQ(board.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(board.at<cv::Vec3b>(8, 8), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(board.at<cv::Vec3b>(8, 16), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(board.at<cv::Vec3b>(15, 23), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(board.at<cv::Vec3b>(16, 23), cv::Vec3b(255, 255, 255));
}

TEST(TextureTest, ValidationAndKindNames) {
  ProceduralTextureOptions options = Options(TextureKind::kMixed, 0, 8);
  EXPECT_THAT(options.Validate().message(), HasSubstr("outside"));
  options = Options(TextureKind::kCheckerboard, 0, 100);
  EXPECT_THAT(options.Validate().message(), HasSubstr("divisible"));
  EXPECT_EQ(*ParseTextureKind("labels"), TextureKind::kLabels);
  EXPECT_THAT(ParseTextureKind("marble").status().message(), HasSubstr("'marble'"));
}

TEST(ProceduralTextureOptions, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<ProceduralTextureOptions>({
      {[](auto& o) { o.width = 8; }, "texture width x height 8x1024 is outside [16, 8192]"},
      {[](auto& o) { o.height = 10000; },
       "texture width x height 1024x10000 is outside [16, 8192]"},
      {[](auto& o) {
         o.kind = TextureKind::kCheckerboard;
         o.squares_x = 3;
       },
       "a checkerboard needs squares_x x squares_y of at least 4x4, got 3x10"},
      {[](auto& o) {
         o.kind = TextureKind::kCheckerboard;
         o.width = 1210;
         o.height = 1000;
       },
       "checkerboard width x height 1210x1000 must be divisible into squares_x x squares_y 12x10 "
       "square squares"},
  });
}

}  // namespace
}  // namespace vilc
