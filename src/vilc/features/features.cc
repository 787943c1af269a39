#include "vilc/features/features.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <opencv2/imgproc.hpp>

namespace vilc {
namespace {

Status ValidateDescriptors(const cv::Mat& descriptors, const char* name) {
  if (descriptors.empty()) {
    return Status::Ok();
  }
  if (descriptors.type() != CV_32FC1 || descriptors.cols != kSiftDescriptorSize) {
    return InvalidArgument(
        "{} descriptors must be CV_32FC1 with {} columns (got type {}, {} columns)", name,
        kSiftDescriptorSize, descriptors.type(), descriptors.cols);
  }
  return Status::Ok();
}

// Closest first; equal distances by lower index, so the order is unique.
void SortNeighbors(std::vector<Neighbor>* neighbors) {
  std::sort(neighbors->begin(), neighbors->end(), [](const Neighbor& a, const Neighbor& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.index < b.index;
  });
}

// Queries per parallel task: large enough that the per-call overhead of the
// FLANN wrapper is negligible.
constexpr int kQueryGrain = 64;

// The input of OpenCV's SIFT for first octave 0: OpenCV always doubles its
// input, so it gets the image halved by area averaging and its octave -1 is
// then the image's own resolution. Little is lost: the base octave is blurred
// to sigma = 1.6 px, which leaves 4 % of the amplitude at the halved image's
// Nyquist frequency (exp(-2 pi^2 sigma^2 / 16)).
struct HalvedInput {
  cv::Mat image;
  cv::Mat mask;
};

HalvedInput Halve(const cv::Mat& grey, const cv::Mat& mask) {
  HalvedInput out;
  const cv::Size half(std::max(1, grey.cols / 2), std::max(1, grey.rows / 2));
  cv::resize(grey, out.image, half, 0.0, 0.0, cv::INTER_AREA);
  if (!mask.empty()) {
    // A halved pixel is searched only where all four of its pixels are.
    const cv::Mat binary = mask != 0;
    cv::Mat area;
    cv::resize(binary, area, half, 0.0, 0.0, cv::INTER_AREA);
    cv::threshold(area, out.mask, 254.0, 255.0, cv::THRESH_BINARY);
  }
  return out;
}

// A keypoint of the halved image in the camera-model convention of the full
// image. Halved pixel i averages pixels 2i and 2i + 1, so its centre is at
// 2 i + 0.5; OpenCV reports halved positions kSiftPixelOffset too large:
// 2 (pt - 0.25) + 0.5 = 2 pt.
Eigen::Vector2d HalvedToImage(const cv::Point2f& pt) { return {2.0 * pt.x, 2.0 * pt.y}; }

}  // namespace

Status SiftOptions::Validate() const {
  if (max_features < 0) {
    return InvalidArgument("max_features must be >= 0 (0 keeps all), got {}", max_features);
  }
  if (octave_layers < 1) {
    return InvalidArgument("octave_layers must be >= 1, got {}", octave_layers);
  }
  for (const auto& [field, value] :
       {std::pair{"contrast_threshold", contrast_threshold},
        std::pair{"edge_threshold", edge_threshold}, std::pair{"sigma", sigma}}) {
    if (!(value > 0.0)) {
      return InvalidArgument("{} must be > 0, got {}", field, value);
    }
    if (!std::isfinite(value)) {
      return InvalidArgument("{} must be finite, got {}", field, value);
    }
  }
  return Status::Ok();
}

std::vector<cv::KeyPoint> ToCvKeypoints(const std::vector<Keypoint>& keypoints) {
  std::vector<cv::KeyPoint> out;
  out.reserve(keypoints.size());
  for (const Keypoint& k : keypoints) {
    cv::KeyPoint cv_keypoint;
    cv_keypoint.pt = cv::Point2f(static_cast<float>(k.pixel.x() + kSiftPixelOffset),
                                 static_cast<float>(k.pixel.y() + kSiftPixelOffset));
    cv_keypoint.size = static_cast<float>(k.size);
    // OpenCV stores SIFT angles in degrees, measured from x towards y.
    cv_keypoint.angle = static_cast<float>(k.orientation * 180.0 / M_PI);
    cv_keypoint.response = static_cast<float>(k.response);
    cv_keypoint.octave = k.octave;
    out.push_back(cv_keypoint);
  }
  return out;
}

StatusOr<ImageFeatures> ExtractSift(const cv::Mat& image, const SiftOptions& options,
                                    const cv::Mat& mask) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (image.empty()) {
    return InvalidArgument("SIFT: the image is empty");
  }
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    return InvalidArgument("SIFT: the image must be 8-bit grey or 3-channel colour (got type {})",
                           image.type());
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != image.size())) {
    return InvalidArgument(
        "SIFT: the mask must be CV_8UC1 of the image size {}x{} (got {}x{}, type {})", image.cols,
        image.rows, mask.cols, mask.rows, mask.type());
  }
  cv::Mat grey = image;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  }
  cv::Ptr<cv::SIFT> sift =
      cv::SIFT::create(options.max_features, options.octave_layers, options.contrast_threshold,
                       options.edge_threshold, options.sigma);
  std::vector<cv::KeyPoint> cv_keypoints;
  ImageFeatures features;
  const HalvedInput input = options.double_image ? HalvedInput{grey, mask} : Halve(grey, mask);
  sift->detectAndCompute(input.image, input.mask, cv_keypoints, features.descriptors);
  features.keypoints.reserve(cv_keypoints.size());
  for (const cv::KeyPoint& k : cv_keypoints) {
    Keypoint keypoint;
    keypoint.pixel = options.double_image
                         ? Eigen::Vector2d(k.pt.x - kSiftPixelOffset, k.pt.y - kSiftPixelOffset)
                         : HalvedToImage(k.pt);
    keypoint.size = options.double_image ? k.size : 2.0 * k.size;
    keypoint.orientation = k.angle * M_PI / 180.0;
    keypoint.response = k.response;
    keypoint.octave = k.octave;
    features.keypoints.push_back(keypoint);
  }
  if (features.keypoints.empty()) {
    features.descriptors = cv::Mat(0, kSiftDescriptorSize, CV_32FC1);
  }
  return features;
}

const char* MatcherTypeName(MatcherType type) {
  switch (type) {
    case MatcherType::kFlannKdTree:
      return "flann";
    case MatcherType::kBruteForce:
      return "brute_force";
  }
  return "unknown";
}

Status MatchOptions::Validate() const {
  if (matcher != MatcherType::kFlannKdTree && matcher != MatcherType::kBruteForce) {
    return InvalidArgument("matcher must be kFlannKdTree or kBruteForce, got {}",
                           static_cast<int>(matcher));
  }
  if (!(ratio > 0.0 && ratio <= 1.0)) {
    return InvalidArgument("ratio must lie in (0, 1] (1 disables the test), got {}", ratio);
  }
  if (!(max_distance > 0.0)) {
    return InvalidArgument("max_distance must be > 0, got {}", max_distance);
  }
  if (flann_trees < 1) {
    return InvalidArgument("flann_trees must be >= 1, got {}", flann_trees);
  }
  if (flann_checks < 1) {
    return InvalidArgument("flann_checks must be >= 1, got {}", flann_checks);
  }
  return Status::Ok();
}

struct DescriptorIndex::Impl {
  MatchOptions options;
  cv::Mat train;
  // FLANN's search is re-entrant (it allocates its heaps per call), but the
  // OpenCV wrapper's knnSearch is not declared const.
  mutable std::unique_ptr<cv::flann::Index> flann;

  void KnnFlann(const cv::Mat& query, int k, std::vector<std::vector<Neighbor>>* out) const {
    const cv::flann::SearchParams params(options.flann_checks);
    tbb::parallel_for(
        tbb::blocked_range<int>(0, query.rows, kQueryGrain),
        [&](const tbb::blocked_range<int>& range) {
          cv::Mat indices;
          cv::Mat squared;
          const cv::Mat block = query.rowRange(range.begin(), range.end());
          flann->knnSearch(block, indices, squared, k, params);
          for (int r = 0; r < block.rows; ++r) {
            std::vector<Neighbor>& row = (*out)[range.begin() + r];
            for (int j = 0; j < k; ++j) {
              const int index = indices.at<int>(r, j);
              if (index < 0 || index >= train.rows) {
                continue;
              }
              // FLANN's L2 is the squared distance.
              row.push_back({index, std::sqrt(std::max(0.0f, squared.at<float>(r, j)))});
            }
            SortNeighbors(&row);
          }
        });
  }

  void KnnBruteForce(const cv::Mat& query, int k, std::vector<std::vector<Neighbor>>* out) const {
    // Exact L2 distances block by block (cv::batchDistance), then the k
    // smallest of each row; deterministic for any partition.
    tbb::parallel_for(tbb::blocked_range<int>(0, query.rows, kQueryGrain),
                      [&](const tbb::blocked_range<int>& range) {
                        cv::Mat distances;
                        cv::batchDistance(query.rowRange(range.begin(), range.end()), train,
                                          distances, CV_32F, cv::noArray(), cv::NORM_L2, 0);
                        std::vector<Neighbor> all(train.rows);
                        for (int r = 0; r < distances.rows; ++r) {
                          const float* d = distances.ptr<float>(r);
                          for (int j = 0; j < train.rows; ++j) {
                            all[j] = {j, d[j]};
                          }
                          auto by_distance = [](const Neighbor& a, const Neighbor& b) {
                            return a.distance != b.distance ? a.distance < b.distance
                                                            : a.index < b.index;
                          };
                          std::partial_sort(all.begin(), all.begin() + k, all.end(), by_distance);
                          (*out)[range.begin() + r].assign(all.begin(), all.begin() + k);
                        }
                      });
  }
};

DescriptorIndex::DescriptorIndex(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DescriptorIndex::DescriptorIndex(DescriptorIndex&&) noexcept = default;
DescriptorIndex& DescriptorIndex::operator=(DescriptorIndex&&) noexcept = default;
DescriptorIndex::~DescriptorIndex() = default;

StatusOr<DescriptorIndex> DescriptorIndex::Build(const cv::Mat& descriptors,
                                                 const MatchOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (descriptors.empty()) {
    return InvalidArgument("descriptor index: no train descriptors");
  }
  if (Status s = ValidateDescriptors(descriptors, "train"); !s.ok()) {
    return s;
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->train = descriptors.clone();
  if (options.matcher == MatcherType::kFlannKdTree) {
    // The randomised trees draw split dimensions from rand(); seeding it
    // right before the build makes the index (and every answer) reproducible.
    cvflann::seed_random(options.flann_seed);
    impl->flann = std::make_unique<cv::flann::Index>(
        impl->train, cv::flann::KDTreeIndexParams(options.flann_trees), cvflann::FLANN_DIST_L2);
  }
  return DescriptorIndex(std::move(impl));
}

std::vector<std::vector<Neighbor>> DescriptorIndex::Knn(const cv::Mat& query, int k) const {
  VILC_CHECK(k >= 1, "Knn needs k >= 1, got {}", k);
  std::vector<std::vector<Neighbor>> out(query.rows);
  if (query.empty()) {
    return out;
  }
  VILC_CHECK(ValidateDescriptors(query, "query").ok(), "query descriptors must be CV_32FC1 x {}",
             kSiftDescriptorSize);
  k = std::min(k, impl_->train.rows);
  const cv::Mat contiguous = query.isContinuous() ? query : query.clone();
  if (impl_->options.matcher == MatcherType::kFlannKdTree) {
    impl_->KnnFlann(contiguous, k, &out);
  } else {
    impl_->KnnBruteForce(contiguous, k, &out);
  }
  return out;
}

int DescriptorIndex::size() const { return impl_->train.rows; }
MatcherType DescriptorIndex::matcher() const { return impl_->options.matcher; }

StatusOr<std::vector<FeatureMatch>> MatchFeatures(const cv::Mat& query_descriptors,
                                                  const cv::Mat& train_descriptors,
                                                  const MatchOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = ValidateDescriptors(query_descriptors, "query"); !s.ok()) {
    return s;
  }
  if (Status s = ValidateDescriptors(train_descriptors, "train"); !s.ok()) {
    return s;
  }
  std::vector<FeatureMatch> matches;
  if (query_descriptors.empty() || train_descriptors.empty()) {
    return matches;
  }
  StatusOr<DescriptorIndex> train_index = DescriptorIndex::Build(train_descriptors, options);
  if (!train_index.ok()) {
    return train_index.status();
  }
  const std::vector<std::vector<Neighbor>> forward = train_index->Knn(query_descriptors, 2);
  std::vector<int> reverse_best;
  if (options.cross_check) {
    StatusOr<DescriptorIndex> query_index = DescriptorIndex::Build(query_descriptors, options);
    if (!query_index.ok()) {
      return query_index.status();
    }
    for (const std::vector<Neighbor>& n : query_index->Knn(train_descriptors, 1)) {
      reverse_best.push_back(n.empty() ? -1 : n[0].index);
    }
  }
  const float inf = std::numeric_limits<float>::infinity();
  for (int q = 0; q < static_cast<int>(forward.size()); ++q) {
    const std::vector<Neighbor>& n = forward[q];
    if (n.empty() || n[0].distance > options.max_distance) {
      continue;
    }
    const float second = n.size() > 1 ? n[1].distance : inf;
    // Lowe's ratio test (thesis 2.7.1): the best match must be clearly
    // better than the second best. With one train descriptor it passes.
    if (options.ratio < 1.0 && !(n[0].distance < options.ratio * second)) {
      continue;
    }
    if (options.cross_check && reverse_best[n[0].index] != q) {
      continue;
    }
    matches.push_back({q, n[0].index, n[0].distance, second});
  }
  return matches;
}

}  // namespace vilc
