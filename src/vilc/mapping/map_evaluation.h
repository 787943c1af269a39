#pragma once

// Accuracy of a feature map against a metric depth truth per reference
// image (the simulator's depth buffer, or a depth sensor): depth errors of
// the features with depth, and map tracks that mix different scene points.

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "vilc/mapping/feature_map.h"

namespace vilc {

// Bilinear depth at a sub-pixel position of a CV_32FC1 depth image (m,
// 0 = no geometry); nullopt outside the image, where a neighbour has no
// geometry, or across a depth edge (the four neighbours differ by more than
// `max_relative_step`), where interpolation would mix surfaces.
std::optional<double> TruthDepthAt(const cv::Mat& depth, const Eigen::Vector2d& pixel,
                                   double max_relative_step = 0.01);

struct DepthErrorStats {
  int features = 0;              // keypoints of usable images
  int with_depth = 0;            // of those, with a map depth
  int compared = 0;              // with depth and a truth depth (not on an edge)
  double median_relative = 0.0;  // |d - d_true| / d_true
  double p95_relative = 0.0;
  double max_relative = 0.0;
  std::vector<double> fraction_with_depth;  // per image (0 for unusable images)
};

// `truth[i]` is the depth image of map.images[i] (same size as the camera).
DepthErrorStats EvaluateDepths(const FeatureMap& map, const std::vector<cv::Mat>& truth);

struct AssociationStats {
  int tracks = 0;      // tracks with two or more observations
  int verifiable = 0;  // of those, with truth depth for two or more observations
  int wrong =
      0;  // verifiable tracks whose observations back-project farther apart than the threshold
  int triangulated_verifiable = 0;
  int triangulated_wrong = 0;
  double wrong_fraction() const {
    return verifiable > 0 ? static_cast<double>(wrong) / verifiable : 0.0;
  }
};

// Back-projects every observation of a track with its truth depth to a world
// point; the track mixes scene points if two of them, a and b, are farther
// apart than max(threshold_m, region_fraction * max(r_a, r_b)), where r is
// the radius of the keypoint's SIFT region on the surface (size / 2 pixels
// at its depth: r = size / 2 * depth / f). The second term accepts the
// view-dependent drift of large blobs' centres; region_fraction = 0 gives a
// purely metric threshold.
AssociationStats EvaluateAssociations(const FeatureMap& map, const std::vector<cv::Mat>& truth,
                                      double threshold_m, double region_fraction = 0.0);

// The same question asked in the images, where SIFT localises a feature:
// observations a and b are of one scene point if the truth point of one of
// them (its pixel back-projected with the depth buffer) projects into the
// other image within max(tolerance_px, region_fraction * size / 2) of the
// other keypoint, where size is that keypoint's SIFT size. Either direction
// suffices: at a depth edge the depth buffer under a keypoint may belong to
// the surface behind the point the other view sees, while the other
// direction is exact. A track is wrong if any pair fails. Repeated texture
// matched along the epipolar line fails in both directions (the offset is
// the texture's period). `wrong_tracks`, if given, receives the indices of
// the wrong tracks.
AssociationStats EvaluateAssociationsInImage(const FeatureMap& map,
                                             const std::vector<cv::Mat>& truth, double tolerance_px,
                                             double region_fraction = 1.0,
                                             std::vector<int>* wrong_tracks = nullptr);

}  // namespace vilc
