#include "vilc/features/features.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace vilc {
namespace {

using ::testing::HasSubstr;

const std::string kOpenCvData = "/usr/share/doc/opencv-doc/examples/data";

cv::Mat LoadSample(const std::string& name) {
  return cv::imread(kOpenCvData + "/" + name, cv::IMREAD_GRAYSCALE);
}

#define REQUIRE_SAMPLE(image)                                 \
  if ((image).empty()) {                                      \
    GTEST_SKIP() << "opencv-doc sample images not installed"; \
  }

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

Eigen::Vector2d ApplyHomography(const cv::Matx33d& H, const Eigen::Vector2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x(), p.y(), 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

// A homography that rotates by 10 degrees, scales by 0.9, shifts and tilts
// the image (a plane seen from a different viewpoint), in pixel-centre
// coordinates.
cv::Matx33d TestHomography() {
  const double c = std::cos(10.0 * M_PI / 180.0) * 0.9;
  const double s = std::sin(10.0 * M_PI / 180.0) * 0.9;
  const cv::Matx33d similarity(c, -s, 40.0, s, c, -20.0, 0.0, 0.0, 1.0);
  const cv::Matx33d tilt(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1e-4, -5e-5, 1.0);
  return tilt * similarity;
}

TEST(SiftOptionsTest, ValidateNamesTheParameter) {
  SiftOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.double_image = false;
  EXPECT_TRUE(o.Validate().ok());
  o = {};
  o.octave_layers = 0;
  EXPECT_EQ(o.Validate().message(), "octave_layers must be >= 1, got 0");
  o = {};
  o.contrast_threshold = -1.0;
  EXPECT_EQ(o.Validate().message(), "contrast_threshold must be > 0, got -1");
  o = {};
  o.max_features = -3;
  EXPECT_EQ(o.Validate().message(), "max_features must be >= 0 (0 keeps all), got -3");
  o = {};
  o.sigma = 0.0;
  EXPECT_EQ(o.Validate().message(), "sigma must be > 0, got 0");
  o = {};
  o.edge_threshold = std::numeric_limits<double>::infinity();
  EXPECT_EQ(o.Validate().message(), "edge_threshold must be finite, got inf");
  EXPECT_EQ(ExtractSift(cv::Mat(8, 8, CV_8UC1), o).status().message(),
            "edge_threshold must be finite, got inf");
}

TEST(ExtractSiftTest, RejectsEmptyAndMalformedImages) {
  StatusOr<ImageFeatures> empty = ExtractSift(cv::Mat());
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(empty.status().message(), HasSubstr("empty"));

  StatusOr<ImageFeatures> floats = ExtractSift(cv::Mat(40, 40, CV_32FC1, cv::Scalar(0.5)));
  ASSERT_FALSE(floats.ok());
  EXPECT_THAT(floats.status().message(), HasSubstr("8-bit"));

  const cv::Mat image(50, 60, CV_8UC1, cv::Scalar(100));
  StatusOr<ImageFeatures> bad_mask = ExtractSift(image, {}, cv::Mat(10, 10, CV_8UC1));
  ASSERT_FALSE(bad_mask.ok());
  EXPECT_THAT(bad_mask.status().message(), HasSubstr("mask"));
}

TEST(ExtractSiftTest, TexturelessImageHasNoFeatures) {
  StatusOr<ImageFeatures> f = ExtractSift(cv::Mat(120, 160, CV_8UC1, cv::Scalar(128)));
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_TRUE(f->empty());
  EXPECT_EQ(f->descriptors.rows, 0);
  EXPECT_EQ(f->descriptors.cols, kSiftDescriptorSize);
}

// The keypoints and descriptors are OpenCV's SIFT with the documented
// quarter-pixel shift, nothing else.
TEST(ExtractSiftTest, AgreesWithOpenCvSift) {
  const cv::Mat image = LoadSample("left01.jpg");
  REQUIRE_SAMPLE(image);
  SiftOptions options;
  options.max_features = 500;
  options.contrast_threshold = 0.03;
  StatusOr<ImageFeatures> f = ExtractSift(image, options);
  ASSERT_TRUE(f.ok()) << f.status().ToString();

  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(500, 3, 0.03, 10.0, 1.6);
  std::vector<cv::KeyPoint> expected;
  cv::Mat expected_descriptors;
  sift->detectAndCompute(image, cv::noArray(), expected, expected_descriptors);
  ASSERT_EQ(f->size(), static_cast<int>(expected.size()));
  ASSERT_GT(f->size(), 200);
  for (int i = 0; i < f->size(); ++i) {
    const Keypoint& k = f->keypoints[i];
    EXPECT_NEAR(k.pixel.x(), expected[i].pt.x - 0.25, 1e-4);
    EXPECT_NEAR(k.pixel.y(), expected[i].pt.y - 0.25, 1e-4);
    EXPECT_NEAR(k.size, expected[i].size, 1e-4);
    EXPECT_NEAR(k.orientation, expected[i].angle * M_PI / 180.0, 1e-6);
  }
  EXPECT_EQ(cv::norm(f->descriptors, expected_descriptors, cv::NORM_INF), 0.0);
  // Sub-pixel positions, not integer pixels.
  int fractional = 0;
  for (const Keypoint& k : f->keypoints) {
    fractional += std::abs(k.pixel.x() - std::round(k.pixel.x())) > 0.01 ? 1 : 0;
  }
  EXPECT_GT(fractional, f->size() / 2);
  // The round trip to cv::KeyPoint restores OpenCV's convention.
  const std::vector<cv::KeyPoint> back = ToCvKeypoints(f->keypoints);
  EXPECT_NEAR(back[7].pt.x, expected[7].pt.x, 1e-4);
  EXPECT_NEAR(back[7].angle, expected[7].angle, 1e-3);
}

// Mirroring the image maps a pixel x to W - 1 - x in the camera-model
// convention. With OpenCV's quarter-pixel offset removed, keypoints of the
// image and of its mirror satisfy x + x' = W - 1 without bias; raw OpenCV
// positions would give W - 1 + 0.5.
TEST(ExtractSiftTest, PositionsFollowTheCameraModelPixelConvention) {
  const cv::Mat image = LoadSample("left01.jpg");
  REQUIRE_SAMPLE(image);
  cv::Mat mirrored;
  cv::flip(image, mirrored, 1);
  StatusOr<ImageFeatures> a = ExtractSift(image);
  StatusOr<ImageFeatures> b = ExtractSift(mirrored);
  ASSERT_TRUE(a.ok() && b.ok());
  const double w1 = image.cols - 1.0;
  std::vector<double> sum_x;
  std::vector<double> diff_y;
  for (const Keypoint& p : a->keypoints) {
    // The mirror image's keypoint nearest to the mirrored position.
    double best = 1e9;
    const Keypoint* match = nullptr;
    for (const Keypoint& q : b->keypoints) {
      const double d = (Eigen::Vector2d(w1 - q.pixel.x(), q.pixel.y()) - p.pixel).norm();
      if (d < best && std::abs(q.size - p.size) < 0.05 * p.size) {
        best = d;
        match = &q;
      }
    }
    if (match != nullptr && best < 0.5) {
      sum_x.push_back(p.pixel.x() + match->pixel.x() - w1);
      diff_y.push_back(p.pixel.y() - match->pixel.y());
    }
  }
  ASSERT_GT(sum_x.size(), 100u);
  EXPECT_NEAR(Median(sum_x), 0.0, 0.05);
  EXPECT_NEAR(Median(diff_y), 0.0, 0.05);
}

// First octave 0 (the image not doubled): the keypoints it finds are the
// default's keypoints of octave 0 and up, at the same positions and sizes,
// and they keep the image geometry (a known homography) to sub-pixel.
TEST(ExtractSiftTest, FirstOctaveZeroFindsTheCoarserKeypointsAtTheirPositions) {
  const cv::Mat image = LoadSample("left01.jpg");
  REQUIRE_SAMPLE(image);
  SiftOptions native;
  native.double_image = false;
  StatusOr<ImageFeatures> doubled = ExtractSift(image);
  StatusOr<ImageFeatures> single = ExtractSift(image, native);
  ASSERT_TRUE(doubled.ok() && single.ok());
  ASSERT_GT(single->size(), 100);
  EXPECT_LT(single->size(), doubled->size() * 3 / 4);
  std::vector<double> offsets;  // to the nearest default keypoint of similar size, if < 1 px
  for (const Keypoint& p : single->keypoints) {
    double best = 1e9;
    for (const Keypoint& q : doubled->keypoints) {
      if (std::abs(q.size - p.size) < 0.1 * p.size) {
        best = std::min(best, (q.pixel - p.pixel).norm());
      }
    }
    if (best < 1.0) {
      offsets.push_back(best);
    }
  }
  EXPECT_GT(offsets.size(), 0.7 * single->size());
  EXPECT_LT(Median(offsets), 0.15);

  const cv::Matx33d H = TestHomography();
  cv::Mat warped;
  cv::warpPerspective(image, warped, cv::Mat(H), image.size(), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  StatusOr<ImageFeatures> moved = ExtractSift(warped, native);
  ASSERT_TRUE(moved.ok());
  StatusOr<std::vector<FeatureMatch>> matches =
      MatchFeatures(single->descriptors, moved->descriptors, {});
  ASSERT_TRUE(matches.ok());
  ASSERT_GT(matches->size(), 80u);
  std::vector<double> errors;
  for (const FeatureMatch& m : *matches) {
    errors.push_back(
        (ApplyHomography(H, single->keypoints[m.query].pixel) - moved->keypoints[m.train].pixel)
            .norm());
  }
  EXPECT_LT(Median(errors), 0.3);
}

TEST(ExtractSiftTest, MaskRestrictsDetection) {
  const cv::Mat image = LoadSample("left01.jpg");
  REQUIRE_SAMPLE(image);
  cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, image.cols / 2, image.rows)).setTo(255);
  StatusOr<ImageFeatures> all = ExtractSift(image);
  StatusOr<ImageFeatures> left = ExtractSift(image, {}, mask);
  ASSERT_TRUE(all.ok() && left.ok());
  ASSERT_GT(left->size(), 50);
  EXPECT_LT(left->size(), all->size());
  for (const Keypoint& k : left->keypoints) {
    EXPECT_LT(k.pixel.x(), image.cols / 2.0 + 1.0);
  }
  SiftOptions native;
  native.double_image = false;
  StatusOr<ImageFeatures> native_left = ExtractSift(image, native, mask);
  ASSERT_TRUE(native_left.ok());
  ASSERT_GT(native_left->size(), 20);
  for (const Keypoint& k : native_left->keypoints) {
    EXPECT_LT(k.pixel.x(), image.cols / 2.0 + 1.0);
  }
}

TEST(ExtractSiftTest, MaxFeaturesAndColourInput) {
  const cv::Mat image = LoadSample("left01.jpg");
  REQUIRE_SAMPLE(image);
  SiftOptions options;
  options.max_features = 100;
  StatusOr<ImageFeatures> few = ExtractSift(image, options);
  ASSERT_TRUE(few.ok());
  EXPECT_LE(few->size(), 101);  // OpenCV keeps ties at the response cut
  EXPECT_GE(few->size(), 100);
  cv::Mat colour;
  cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  StatusOr<ImageFeatures> from_colour = ExtractSift(colour, options);
  ASSERT_TRUE(from_colour.ok());
  EXPECT_EQ(from_colour->size(), few->size());
}

TEST(MatchOptionsTest, ValidateNamesTheParameter) {
  MatchOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.ratio = 1.5;
  EXPECT_EQ(o.Validate().message(), "ratio must lie in (0, 1] (1 disables the test), got 1.5");
  o = {};
  o.matcher = static_cast<MatcherType>(5);
  EXPECT_EQ(o.Validate().message(), "matcher must be kFlannKdTree or kBruteForce, got 5");
  o = {};
  o.max_distance = 0.0;
  EXPECT_EQ(o.Validate().message(), "max_distance must be > 0, got 0");
  o = {};
  o.flann_trees = 0;
  EXPECT_EQ(o.Validate().message(), "flann_trees must be >= 1, got 0");
  o = {};
  o.flann_checks = 0;
  EXPECT_EQ(o.Validate().message(), "flann_checks must be >= 1, got 0");
  const cv::Mat one(1, kSiftDescriptorSize, CV_32FC1, cv::Scalar(1.0));
  EXPECT_EQ(MatchFeatures(one, one, o).status().message(), "flann_checks must be >= 1, got 0");
  EXPECT_EQ(DescriptorIndex::Build(one, o).status().message(), "flann_checks must be >= 1, got 0");
}

class HomographyMatchTest : public ::testing::TestWithParam<MatcherType> {};

// left01.jpg against a known perspective warp of itself: the matches must
// map through the homography. Extraction of the warped image runs on its
// own pixels, so this tests detection repeatability, descriptors, the
// matcher and the ratio test together.
TEST_P(HomographyMatchTest, MatchesAgreeWithTheKnownHomography) {
  const cv::Mat image = LoadSample("left01.jpg");
  REQUIRE_SAMPLE(image);
  const cv::Matx33d H = TestHomography();
  cv::Mat warped;
  cv::warpPerspective(image, warped, cv::Mat(H), image.size(), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  StatusOr<ImageFeatures> a = ExtractSift(image);
  StatusOr<ImageFeatures> b = ExtractSift(warped);
  ASSERT_TRUE(a.ok() && b.ok());
  MatchOptions options;
  options.matcher = GetParam();
  StatusOr<std::vector<FeatureMatch>> matches =
      MatchFeatures(a->descriptors, b->descriptors, options);
  ASSERT_TRUE(matches.ok()) << matches.status().ToString();
  ASSERT_GT(matches->size(), 150u);
  std::vector<double> errors;
  int inliers = 0;
  for (const FeatureMatch& m : *matches) {
    EXPECT_LT(m.distance, 0.8f * m.second_distance);
    const Eigen::Vector2d predicted = ApplyHomography(H, a->keypoints[m.query].pixel);
    const double e = (predicted - b->keypoints[m.train].pixel).norm();
    errors.push_back(e);
    inliers += e < 2.0 ? 1 : 0;
  }
  // A few matches on the repeated chessboard squares fall elsewhere.
  EXPECT_GT(inliers, 0.9 * matches->size());
  // Sub-pixel agreement of the keypoint positions themselves.
  EXPECT_LT(Median(errors), 0.3);

  // The homography estimated from the matches (OpenCV RANSAC) is the known one.
  std::vector<cv::Point2f> from;
  std::vector<cv::Point2f> to;
  for (const FeatureMatch& m : *matches) {
    from.emplace_back(a->keypoints[m.query].pixel.x(), a->keypoints[m.query].pixel.y());
    to.emplace_back(b->keypoints[m.train].pixel.x(), b->keypoints[m.train].pixel.y());
  }
  const cv::Mat estimated = cv::findHomography(from, to, cv::RANSAC, 1.0);
  ASSERT_FALSE(estimated.empty());
  const cv::Matx33d E(estimated);
  for (const Eigen::Vector2d& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(639, 0),
                                        Eigen::Vector2d(0, 479), Eigen::Vector2d(639, 479)}) {
    EXPECT_LT((ApplyHomography(E, corner) - ApplyHomography(H, corner)).norm(), 0.5);
  }
}

INSTANTIATE_TEST_SUITE_P(Matchers, HomographyMatchTest,
                         ::testing::Values(MatcherType::kFlannKdTree, MatcherType::kBruteForce),
                         [](const auto& param_info) {
                           return std::string(MatcherTypeName(param_info.param));
                         });

struct SamplePair {
  ImageFeatures a;
  ImageFeatures b;
};

SamplePair LoadLeftPair() {
  SamplePair pair;
  const cv::Mat a = LoadSample("left01.jpg");
  const cv::Mat b = LoadSample("left02.jpg");
  if (a.empty() || b.empty()) {
    return pair;
  }
  pair.a = ExtractSift(a).value();
  pair.b = ExtractSift(b).value();
  return pair;
}

// Brute force equals OpenCV's BFMatcher (same neighbours, same distances)
// and FLANN finds the same nearest neighbour for almost every query.
TEST(DescriptorIndexTest, BruteForceEqualsOpenCvAndFlannIsClose) {
  const SamplePair pair = LoadLeftPair();
  if (pair.a.empty()) {
    GTEST_SKIP() << "opencv-doc sample images not installed";
  }
  MatchOptions bf;
  bf.matcher = MatcherType::kBruteForce;
  StatusOr<DescriptorIndex> exact = DescriptorIndex::Build(pair.b.descriptors, bf);
  ASSERT_TRUE(exact.ok());
  const auto ours = exact->Knn(pair.a.descriptors, 2);

  std::vector<std::vector<cv::DMatch>> reference;
  cv::BFMatcher(cv::NORM_L2).knnMatch(pair.a.descriptors, pair.b.descriptors, reference, 2);
  ASSERT_EQ(ours.size(), reference.size());
  for (size_t q = 0; q < ours.size(); ++q) {
    ASSERT_EQ(ours[q].size(), 2u);
    EXPECT_NEAR(ours[q][0].distance, reference[q][0].distance, 1e-2);
    EXPECT_NEAR(ours[q][1].distance, reference[q][1].distance, 1e-2);
    if (reference[q][1].distance - reference[q][0].distance > 1e-2) {
      EXPECT_EQ(ours[q][0].index, reference[q][0].trainIdx);
    }
  }

  StatusOr<DescriptorIndex> approx = DescriptorIndex::Build(pair.b.descriptors, MatchOptions{});
  ASSERT_TRUE(approx.ok());
  const auto flann = approx->Knn(pair.a.descriptors, 2);
  // On distinctive queries (those passing the ratio test) the approximate
  // nearest neighbour is the exact one.
  int same = 0;
  int distinctive = 0;
  for (size_t q = 0; q < flann.size(); ++q) {
    if (ours[q][0].distance < 0.8f * ours[q][1].distance) {
      ++distinctive;
      same += !flann[q].empty() && flann[q][0].index == ours[q][0].index ? 1 : 0;
    }
    if (!flann[q].empty()) {
      // Approximate search never finds something closer than the truth.
      EXPECT_GE(flann[q][0].distance, ours[q][0].distance - 1e-2f);
    }
  }
  ASSERT_GT(distinctive, 100);
  EXPECT_GT(same, 0.97 * distinctive);
}

TEST(DescriptorIndexTest, RejectsMalformedDescriptors) {
  StatusOr<DescriptorIndex> none = DescriptorIndex::Build(cv::Mat(), MatchOptions{});
  ASSERT_FALSE(none.ok());
  EXPECT_THAT(none.status().message(), HasSubstr("no train descriptors"));
  StatusOr<DescriptorIndex> wrong =
      DescriptorIndex::Build(cv::Mat(5, 64, CV_32FC1), MatchOptions{});
  ASSERT_FALSE(wrong.ok());
  EXPECT_THAT(wrong.status().message(), HasSubstr("128 columns"));
  StatusOr<std::vector<FeatureMatch>> m =
      MatchFeatures(cv::Mat(5, 128, CV_8UC1), cv::Mat(5, 128, CV_32FC1), MatchOptions{});
  ASSERT_FALSE(m.ok());
  EXPECT_THAT(m.status().message(), HasSubstr("query"));
}

TEST(MatchFeaturesTest, EmptySetsGiveNoMatches) {
  const cv::Mat some(3, 128, CV_32FC1, cv::Scalar(1.0f));
  StatusOr<std::vector<FeatureMatch>> m = MatchFeatures(cv::Mat(), some);
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->empty());
  m = MatchFeatures(some, cv::Mat(0, 128, CV_32FC1));
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->empty());
}

TEST(MatchFeaturesTest, CrossCheckKeepsOnlyMutualNearestNeighbours) {
  const SamplePair pair = LoadLeftPair();
  if (pair.a.empty()) {
    GTEST_SKIP() << "opencv-doc sample images not installed";
  }
  MatchOptions options;
  options.matcher = MatcherType::kBruteForce;
  options.ratio = 1.0;
  const std::vector<FeatureMatch> plain =
      MatchFeatures(pair.a.descriptors, pair.b.descriptors, options).value();
  options.cross_check = true;
  const std::vector<FeatureMatch> mutual =
      MatchFeatures(pair.a.descriptors, pair.b.descriptors, options).value();
  ASSERT_GT(mutual.size(), 50u);
  EXPECT_LT(mutual.size(), plain.size());
  // Against OpenCV's own cross-checking brute-force matcher.
  std::vector<cv::DMatch> reference;
  cv::BFMatcher(cv::NORM_L2, true).match(pair.a.descriptors, pair.b.descriptors, reference);
  EXPECT_NEAR(static_cast<double>(mutual.size()), static_cast<double>(reference.size()), 2.0);
  int agree = 0;
  for (const cv::DMatch& r : reference) {
    for (const FeatureMatch& m : mutual) {
      agree += m.query == r.queryIdx && m.train == r.trainIdx ? 1 : 0;
    }
  }
  EXPECT_GE(agree, static_cast<int>(reference.size()) - 2);
}

TEST(MatchFeaturesTest, RatioTestAgainstOpenCvKnnMatch) {
  const SamplePair pair = LoadLeftPair();
  if (pair.a.empty()) {
    GTEST_SKIP() << "opencv-doc sample images not installed";
  }
  MatchOptions options;
  options.matcher = MatcherType::kBruteForce;
  options.ratio = 0.7;
  const std::vector<FeatureMatch> ours =
      MatchFeatures(pair.a.descriptors, pair.b.descriptors, options).value();
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(pair.a.descriptors, pair.b.descriptors, knn, 2);
  size_t expected = 0;
  for (const auto& k : knn) {
    expected += k[0].distance < 0.7f * k[1].distance ? 1 : 0;
  }
  EXPECT_NEAR(static_cast<double>(ours.size()), static_cast<double>(expected), 2.0);
  ASSERT_GT(ours.size(), 20u);
}

// Extraction and both matchers give bit-identical results with 1 and 2 threads.
TEST(DeterminismTest, SameResultsWithOneAndTwoThreads) {
  const cv::Mat a = LoadSample("left01.jpg");
  const cv::Mat b = LoadSample("left02.jpg");
  REQUIRE_SAMPLE(a);
  auto run = [&](int threads) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    cv::setNumThreads(threads);
    const ImageFeatures fa = ExtractSift(a).value();
    const ImageFeatures fb = ExtractSift(b).value();
    std::vector<std::vector<Neighbor>> result;
    for (MatcherType type : {MatcherType::kFlannKdTree, MatcherType::kBruteForce}) {
      MatchOptions options;
      options.matcher = type;
      const auto knn =
          DescriptorIndex::Build(fb.descriptors, options).value().Knn(fa.descriptors, 3);
      result.insert(result.end(), knn.begin(), knn.end());
    }
    cv::setNumThreads(-1);
    return std::make_pair(fa, result);
  };
  const auto one = run(1);
  const auto two = run(2);
  ASSERT_EQ(one.first.size(), two.first.size());
  for (int i = 0; i < one.first.size(); ++i) {
    EXPECT_EQ(one.first.keypoints[i].pixel, two.first.keypoints[i].pixel);
  }
  EXPECT_EQ(cv::norm(one.first.descriptors, two.first.descriptors, cv::NORM_INF), 0.0);
  ASSERT_EQ(one.second.size(), two.second.size());
  for (size_t q = 0; q < one.second.size(); ++q) {
    ASSERT_EQ(one.second[q].size(), two.second[q].size());
    for (size_t j = 0; j < one.second[q].size(); ++j) {
      EXPECT_EQ(one.second[q][j].index, two.second[q][j].index);
      EXPECT_EQ(one.second[q][j].distance, two.second[q][j].distance);
    }
  }
}

}  // namespace
}  // namespace vilc
