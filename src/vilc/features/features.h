#pragma once

// SIFT image features and descriptor matching (thesis 2.7.1, 3.2.1).
//
// Extraction is OpenCV's SIFT (Lowe 2004) with its parameters exposed. Every
// keypoint keeps its sub-pixel position, scale and orientation. Positions use
// the camera model's convention (camera_model.h): the centre of the top-left
// pixel is (0, 0). OpenCV's SIFT doubles the image first (bilinear, pixel
// centres aligned) and scales positions back by 1/2, which places every
// keypoint a quarter pixel too far right and down; ExtractSift removes that
// offset (kSiftPixelOffset), so a feature and its mirror image agree.
//
// Matching finds the k nearest descriptors in L2 distance, exactly (brute
// force) or approximately (FLANN randomised k-d trees, seeded), then applies
// Lowe's ratio test d1 < ratio * d2 and optionally a cross-check (the match
// must also be the query's nearest neighbour in the reverse direction).
// Results do not depend on the number of threads.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "vilc/util/status.h"

namespace vilc {

// OpenCV's SIFT reports positions this much (pixels, along x and y) larger
// than the camera-model convention; ExtractSift subtracts it.
inline constexpr double kSiftPixelOffset = 0.25;

// SIFT descriptors have 128 float entries (cv::SIFT::descriptorSize()).
inline constexpr int kSiftDescriptorSize = 128;

struct SiftOptions {
  // Keep the best this many features by response; 0 keeps all.
  int max_features = 0;
  // Scale levels per octave (Lowe's s); OpenCV default 3.
  int octave_layers = 3;
  // Minimum |DoG| extremum contrast (OpenCV divides it by octave_layers);
  // lower values keep weaker features.
  double contrast_threshold = 0.04;
  // Edge rejection: maximum principal-curvature ratio r of the DoG Hessian.
  double edge_threshold = 10.0;
  // Gaussian blur of the base octave, pixels.
  double sigma = 1.6;
  // Lowe's first octave: true starts at the image doubled (octave -1,
  // OpenCV's only mode), false at the image's own resolution (octave 0).
  // Octave -1 adds the finest-scale keypoints (scales 0.8-1.6 px) at four
  // times the pixels of every later octave, so about 4x the cost.
  bool double_image = true;

  // Non-negative max_features, octave_layers >= 1, positive finite thresholds and sigma.
  // The message names the field: "octave_layers must be >= 1, got 0".
  Status Validate() const;
};

struct Keypoint {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // sub-pixel, camera-model convention
  double size = 0.0;  // diameter of the descriptor's neighbourhood, pixels (cv::KeyPoint::size)
  double orientation =
      0.0;  // dominant gradient direction, radians in [0, 2 pi), image axes (x right, y down)
  double response = 0.0;  // |DoG| at the extremum
  int octave = 0;         // OpenCV's packed octave/layer word (cv::KeyPoint::octave)
};

struct ImageFeatures {
  std::vector<Keypoint> keypoints;
  cv::Mat descriptors;  // CV_32FC1, keypoints.size() x 128, row i describes keypoints[i]

  int size() const { return static_cast<int>(keypoints.size()); }
  bool empty() const { return keypoints.empty(); }
};

// The keypoints as cv::KeyPoint in OpenCV's own position convention
// (kSiftPixelOffset added back), e.g. for cv::drawKeypoints.
std::vector<cv::KeyPoint> ToCvKeypoints(const std::vector<Keypoint>& keypoints);

// SIFT on an 8-bit grey (CV_8UC1) or colour (CV_8UC3, converted with
// cv::COLOR_BGR2GRAY) image. `mask` (optional, CV_8UC1, image size): features
// are detected only where it is non-zero.
// Errors (kInvalidArgument): empty image, wrong type or depth, a mask of the
// wrong size or type, invalid options. An image without texture is not an
// error: it yields zero features.
StatusOr<ImageFeatures> ExtractSift(const cv::Mat& image, const SiftOptions& options = {},
                                    const cv::Mat& mask = cv::Mat());

enum class MatcherType {
  kFlannKdTree,  // randomised k-d trees (FLANN), approximate, fast
  kBruteForce,   // exact
};
const char* MatcherTypeName(MatcherType type);

struct MatchOptions {
  MatcherType matcher = MatcherType::kFlannKdTree;
  // Lowe's ratio test: keep a match if d1 < ratio * d2. 1 disables the test.
  double ratio = 0.8;
  // Keep only mutual nearest neighbours.
  bool cross_check = false;
  // Reject matches with an L2 descriptor distance above this (SIFT
  // descriptors have unit norm times 512, so distances lie in [0, ~725]).
  double max_distance = 1e9;
  // FLANN: number of randomised trees, leaves checked per query, seed of the
  // tree construction. More checks approach the exact result.
  int flann_trees = 4;
  int flann_checks = 64;
  uint32_t flann_seed = 1;

  // A known matcher, ratio in (0, 1], positive max_distance, flann_trees and
  // flann_checks >= 1. The message names the field.
  Status Validate() const;
};

// One neighbour of a query descriptor.
struct Neighbor {
  int index = -1;         // row of the train descriptors
  float distance = 0.0f;  // L2 distance
};

// A nearest-neighbour index over a fixed set of descriptors ("train"),
// queried many times. Queries run in parallel (TBB); the answers do not
// depend on the thread count.
class DescriptorIndex {
 public:
  // `descriptors` (CV_32FC1, n x 128, n >= 1) is copied. kInvalidArgument
  // for an empty or malformed matrix or invalid options.
  static StatusOr<DescriptorIndex> Build(const cv::Mat& descriptors, const MatchOptions& options);

  DescriptorIndex(DescriptorIndex&&) noexcept;
  DescriptorIndex& operator=(DescriptorIndex&&) noexcept;
  ~DescriptorIndex();

  // The min(k, size()) nearest train descriptors of every query row, closest
  // first (ties by lower index). `query` must be CV_32FC1 with 128 columns.
  std::vector<std::vector<Neighbor>> Knn(const cv::Mat& query, int k) const;

  int size() const;
  MatcherType matcher() const;

  struct Impl;

 private:
  explicit DescriptorIndex(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct FeatureMatch {
  int query = -1;  // row in the query descriptors
  int train = -1;  // row in the train descriptors
  float distance = 0.0f;
  // Distance of the second-nearest train descriptor (infinity if there is none).
  float second_distance = 0.0f;
};

// kNN (k = 2) matching of query against train with the ratio test and the
// optional cross-check; matches sorted by query index. Either set may be
// empty (no matches). kInvalidArgument for malformed descriptors or options.
StatusOr<std::vector<FeatureMatch>> MatchFeatures(const cv::Mat& query_descriptors,
                                                  const cv::Mat& train_descriptors,
                                                  const MatchOptions& options = {});

}  // namespace vilc
