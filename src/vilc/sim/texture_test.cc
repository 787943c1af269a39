#include "vilc/sim/texture.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/robot/options_testing.h"
#include "vilc/util/temp_dir_testing.h"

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
// Mean and standard deviation of each channel.
std::vector<double> ChannelStats(const cv::Mat& image) {
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(image, mean, stddev);
  return {mean[0], mean[1], mean[2], stddev[0], stddev[1], stddev[2]};
}

// The output of GenerateTexture as of kTextureGeneratorVersion: cached
// textures are keyed on that version, so a generator that gives other images
// must come with a new version (and new figures here), or processes would
// read the old textures from their caches. The figures are statistics, not a
// digest: OpenCV's resize and drawing may round a texel differently on
// another CPU (its SIMD paths), which moves them by far less than 0.01.
TEST(TextureTest, GeneratorOutputMatchesItsCacheVersion) {
  ASSERT_EQ(kTextureGeneratorVersion, 1);
  ProceduralTextureOptions mixed = Options(TextureKind::kMixed, 2, 96);
  mixed.height = 64;
  const std::vector<std::pair<ProceduralTextureOptions, std::vector<double>>> expected = {
      {Options(TextureKind::kNoise, 1, 64),
       {194.7563, 146.2195, 179.8918, 39.8090, 42.1243, 36.6226}},
      {mixed, {79.9678, 188.0630, 92.7044, 40.1978, 40.7653, 42.2183}},
      {Options(TextureKind::kLabels, 3, 512),
       {172.5631, 167.1944, 154.9714, 38.1852, 37.0477, 37.0364}},
  };
  for (const auto& [options, figures] : expected) {
    const std::vector<double> stats = ChannelStats(GenerateTexture(options));
    for (size_t i = 0; i < stats.size(); ++i) {
      EXPECT_NEAR(stats[i], figures[i], 0.01) << TextureKindName(options.kind) << " figure " << i
                                              << ": " << fmt::format("{:.4f}", stats[i]);
    }
  }
}

// Sets VILC_CACHE_DIR for the scope of the object.
class ScopedCacheDir {
 public:
  explicit ScopedCacheDir(const std::string& value) {
    if (const char* old = std::getenv("VILC_CACHE_DIR")) {
      old_ = old;
    }
    setenv("VILC_CACHE_DIR", value.c_str(), 1);
  }
  ~ScopedCacheDir() {
    if (old_) {
      setenv("VILC_CACHE_DIR", old_->c_str(), 1);
    } else {
      unsetenv("VILC_CACHE_DIR");
    }
  }
  ScopedCacheDir(const ScopedCacheDir&) = delete;
  ScopedCacheDir& operator=(const ScopedCacheDir&) = delete;

 private:
  std::optional<std::string> old_;
};

TEST(TextureCache, GivesTheGeneratedTextureAndKeepsItForTheNextProcess) {
  testing::TempDir tmp;
  const ScopedCacheDir cache(tmp.path().string());
  EXPECT_EQ(TextureCacheDir(), tmp.path().string() + "/textures");
  const ProceduralTextureOptions options = Options(TextureKind::kMixed, 5, 256);
  const cv::Mat generated = GenerateTexture(options);
  const cv::Mat first = CachedTexture(options);  // generated and stored
  const std::string file = tmp.path().string() + "/textures/mixed-5-256x256-12x10-v1.png";
  ASSERT_TRUE(std::filesystem::exists(file));
  EXPECT_EQ(cv::norm(first, generated, cv::NORM_INF), 0.0);
  // Read back, not written again: the stored file is what a later process
  // gets, bit for bit.
  const auto stored_at = std::filesystem::last_write_time(file);
  const cv::Mat second = CachedTexture(options);
  ASSERT_EQ(second.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(second, generated, cv::NORM_INF), 0.0);
  EXPECT_EQ(std::filesystem::last_write_time(file), stored_at);
  // A damaged file is generated again and replaced.
  std::ofstream(file, std::ios::trunc) << "not a png";
  EXPECT_EQ(cv::norm(CachedTexture(options), generated, cv::NORM_INF), 0.0);
  EXPECT_GT(std::filesystem::file_size(file), 1000U);
}

TEST(TextureCache, OffWritesNothing) {
  testing::TempDir tmp;
  const ScopedCacheDir cache("off");
  EXPECT_EQ(TextureCacheDir(), "");
  const ProceduralTextureOptions options = Options(TextureKind::kNoise, 6, 64);
  EXPECT_EQ(cv::norm(CachedTexture(options), GenerateTexture(options), cv::NORM_INF), 0.0);
}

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
