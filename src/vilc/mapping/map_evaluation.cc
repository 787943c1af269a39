#include "vilc/mapping/map_evaluation.h"

#include <algorithm>
#include <cmath>

namespace vilc {
namespace {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) {
    return 0.0;
  }
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

std::optional<double> TruthDepthAt(const cv::Mat& depth, const Eigen::Vector2d& pixel,
                                   double max_relative_step) {
  const int u0 = static_cast<int>(std::floor(pixel.x()));
  const int v0 = static_cast<int>(std::floor(pixel.y()));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= depth.cols || v0 + 1 >= depth.rows) {
    return std::nullopt;
  }
  const double a = depth.at<float>(v0, u0);
  const double b = depth.at<float>(v0, u0 + 1);
  const double c = depth.at<float>(v0 + 1, u0);
  const double d = depth.at<float>(v0 + 1, u0 + 1);
  const double lo = std::min({a, b, c, d});
  const double hi = std::max({a, b, c, d});
  if (lo <= 0.0 || hi > lo * (1.0 + max_relative_step)) {
    return std::nullopt;
  }
  const double fu = pixel.x() - u0;
  const double fv = pixel.y() - v0;
  return (1 - fv) * ((1 - fu) * a + fu * b) + fv * ((1 - fu) * c + fu * d);
}

DepthErrorStats EvaluateDepths(const FeatureMap& map, const std::vector<cv::Mat>& truth) {
  VILC_CHECK(truth.size() == map.images.size(), "one truth depth image per map image");
  DepthErrorStats stats;
  std::vector<double> errors;
  for (size_t i = 0; i < map.images.size(); ++i) {
    const ReferenceImage& image = map.images[i];
    const int n = image.features.size();
    stats.fraction_with_depth.push_back(0.0);
    if (!image.usable || n == 0) {
      continue;
    }
    stats.features += n;
    int with = 0;
    for (int k = 0; k < n; ++k) {
      if (image.depth[k] == kNoDepth) {
        continue;
      }
      ++with;
      if (const std::optional<double> d =
              TruthDepthAt(truth[i], image.features.keypoints[k].pixel)) {
        errors.push_back(std::abs(image.depth[k] - *d) / *d);
      }
    }
    stats.with_depth += with;
    stats.fraction_with_depth.back() = static_cast<double>(with) / n;
  }
  stats.compared = static_cast<int>(errors.size());
  stats.median_relative = Quantile(errors, 0.5);
  stats.p95_relative = Quantile(errors, 0.95);
  stats.max_relative = errors.empty() ? 0.0 : *std::max_element(errors.begin(), errors.end());
  return stats;
}

namespace {

// An observation of a track with its truth point: the keypoint
// back-projected with the depth buffer.
struct TruthObservation {
  const ReferenceImage* image = nullptr;
  const Keypoint* keypoint = nullptr;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  double depth = 0.0;
};

// Counts the tracks with two or more truth observations of which some pair
// is `mixed` (a predicate on two TruthObservations).
template <typename Mixed>
AssociationStats CountMixedTracks(const FeatureMap& map, const std::vector<cv::Mat>& truth,
                                  const Mixed& mixed, std::vector<int>* wrong_tracks) {
  VILC_CHECK(truth.size() == map.images.size(), "one truth depth image per map image");
  AssociationStats stats;
  std::vector<TruthObservation> seen;
  for (size_t t = 0; t < map.tracks.size(); ++t) {
    const Track& track = map.tracks[t];
    if (track.observations.size() < 2) {
      continue;
    }
    ++stats.tracks;
    seen.clear();
    for (const Observation& o : track.observations) {
      const ReferenceImage& image = map.images[o.image];
      const Keypoint& keypoint = image.features.keypoints[o.keypoint];
      const std::optional<double> d = TruthDepthAt(truth[o.image], keypoint.pixel);
      StatusOr<Eigen::Vector3d> ray = map.camera.Unproject(keypoint.pixel);
      if (d && ray.ok()) {
        // The ray has z = 1.
        seen.push_back({&image, &keypoint, image.world_from_camera * (*ray * *d), *d});
      }
    }
    if (seen.size() < 2) {
      continue;
    }
    ++stats.verifiable;
    stats.triangulated_verifiable += track.triangulated ? 1 : 0;
    bool wrong = false;
    for (size_t a = 0; a < seen.size() && !wrong; ++a) {
      for (size_t b = a + 1; b < seen.size() && !wrong; ++b) {
        wrong = mixed(seen[a], seen[b]);
      }
    }
    if (wrong) {
      ++stats.wrong;
      stats.triangulated_wrong += track.triangulated ? 1 : 0;
      if (wrong_tracks != nullptr) {
        wrong_tracks->push_back(static_cast<int>(t));
      }
    }
  }
  return stats;
}

}  // namespace

AssociationStats EvaluateAssociations(const FeatureMap& map, const std::vector<cv::Mat>& truth,
                                      double threshold_m, double region_fraction) {
  const double focal = 0.5 * (map.camera.fx + map.camera.fy);
  // Radius of the keypoint's SIFT region on the surface.
  const auto radius = [focal](const TruthObservation& o) {
    return 0.5 * o.keypoint->size * o.depth / focal;
  };
  const auto mixed = [&](const TruthObservation& a, const TruthObservation& b) {
    const double allowed = std::max(threshold_m, region_fraction * std::max(radius(a), radius(b)));
    return (a.point_in_world - b.point_in_world).norm() > allowed;
  };
  return CountMixedTracks(map, truth, mixed, nullptr);
}

AssociationStats EvaluateAssociationsInImage(const FeatureMap& map,
                                             const std::vector<cv::Mat>& truth, double tolerance_px,
                                             double region_fraction,
                                             std::vector<int>* wrong_tracks) {
  // True if `point` projects within the tolerance of the keypoint of `to`.
  const auto lands_on = [&](const Eigen::Vector3d& point, const TruthObservation& to) {
    const std::optional<Eigen::Vector2d> p =
        map.camera.Project(to.image->world_from_camera.inverse() * point);
    const double allowed = std::max(tolerance_px, region_fraction * 0.5 * to.keypoint->size);
    return p && (*p - to.keypoint->pixel).norm() <= allowed;
  };
  const auto mixed = [&](const TruthObservation& a, const TruthObservation& b) {
    return !lands_on(a.point_in_world, b) && !lands_on(b.point_in_world, a);
  };
  return CountMixedTracks(map, truth, mixed, wrong_tracks);
}

}  // namespace vilc
