#include "vilc/mapping/feature_map.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <memory>
#include <numeric>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace vilc {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// CPU time of the whole process (all threads), seconds.
double ProcessCpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

std::string ImageLabel(int index, const std::string& name) {
  return name.empty() ? fmt::format("image {}", index) : fmt::format("image {} ({})", index, name);
}

Eigen::Matrix<uint8_t, 3, 1> SampleColor(const cv::Mat& image, const Eigen::Vector2d& pixel) {
  const int u = std::clamp(static_cast<int>(std::lround(pixel.x())), 0, image.cols - 1);
  const int v = std::clamp(static_cast<int>(std::lround(pixel.y())), 0, image.rows - 1);
  if (image.channels() == 1) {
    const uint8_t g = image.at<uint8_t>(v, u);
    return {g, g, g};
  }
  const cv::Vec3b bgr = image.at<cv::Vec3b>(v, u);
  return {bgr[2], bgr[1], bgr[0]};
}

std::vector<TriangulationStatus> TriangulateAll(const TriangulationOptions& options, uint64_t seed,
                                                FeatureMap* map, MapBuildReport* report);
// SplitUnsupportedTracks on valid options.
int SplitUnsupported(const MapOptions& options, FeatureMap* map);

// Per image, precomputed for matching and triangulation.
struct ImageGeometry {
  Pose camera_from_world = Pose::Identity();
  std::vector<Eigen::Vector3d> rays;  // undistorted normalised ray (x, y, 1) per keypoint
};

ImageGeometry MakeGeometry(const CameraModel& camera, const ReferenceImage& image) {
  ImageGeometry g;
  g.camera_from_world = image.world_from_camera.inverse();
  g.rays.reserve(image.features.keypoints.size());
  const Eigen::Matrix3d K_inv = camera.CameraMatrix().inverse();
  for (const Keypoint& k : image.features.keypoints) {
    StatusOr<Eigen::Vector3d> ray = camera.Unproject(k.pixel);
    // The undistortion can only fail far outside a calibrated lens' field
    // of view; the pinhole ray is then the best available.
    g.rays.push_back(ray.ok() ? *ray : K_inv * Eigen::Vector3d(k.pixel.x(), k.pixel.y(), 1.0));
  }
  return g;
}

TrackView MakeView(const ReferenceImage& image, const ImageGeometry& geometry, int keypoint) {
  TrackView v;
  v.pixel = image.features.keypoints[keypoint].pixel;
  v.ray = geometry.rays[keypoint];
  v.camera_from_world = geometry.camera_from_world;
  return v;
}

// Viewpoint dissimilarity of two cameras for choosing the reference views
// an image is matched against: distance of the centres over a nominal
// scene depth of 1 m plus the angle between the optical axes (rad).
double ViewDistance(const Pose& a, const Pose& b) {
  const double axes = std::clamp(a.linear().col(2).dot(b.linear().col(2)), -1.0, 1.0);
  return (a.translation() - b.translation()).norm() + std::acos(axes);
}

// The growing map during matching: tracks, their observations, and a
// linear triangulation of every track for the geometric gate.
class MatchingState {
 public:
  MatchingState(const CameraModel& camera, const MapOptions& options, FeatureMap* map,
                const std::vector<ImageGeometry>* geometry)
      : camera_(camera), options_(options), map_(map), geometry_(geometry) {}

  // Adds the image's features to the map: to the assigned tracks, or as new
  // tracks where assigned_track is -1 (or empty: all new).
  void AddImage(int image_index, const std::vector<int>& assigned_track) {
    ReferenceImage& image = map_->images[image_index];
    const int n = image.features.size();
    image.track.assign(n, -1);
    for (int q = 0; q < n; ++q) {
      int t = assigned_track.empty() ? -1 : assigned_track[q];
      if (t < 0) {
        t = static_cast<int>(map_->tracks.size());
        map_->tracks.emplace_back();
      }
      map_->tracks[t].observations.push_back({image_index, q});
      image.track[q] = t;
    }
    added_.push_back(image_index);
    track_point_.resize(map_->tracks.size());
    for (int q = 0; q < n; ++q) {
      track_point_[image.track[q]].stale = true;
    }
  }

  // Re-triangulates (linear) the tracks that gained an observation, for the
  // geometric gate; parallel over tracks.
  void RefreshTrackPoints() {
    if (options_.max_epipolar_px <= 0.0) {
      return;
    }
    const double min_angle = options_.triangulation.min_angle_deg * M_PI / 180.0;
    tbb::parallel_for(
        tbb::blocked_range<int>(0, static_cast<int>(track_point_.size()), 256),
        [&](const tbb::blocked_range<int>& r) {
          std::vector<TrackView> views;
          std::vector<int> all;
          for (int t = r.begin(); t < r.end(); ++t) {
            TrackPoint& tp = track_point_[t];
            const Track& track = map_->tracks[t];
            if (!tp.stale || track.observations.size() < 2) {
              continue;
            }
            tp.stale = false;
            views.clear();
            for (const Observation& o : track.observations) {
              views.push_back(MakeView(map_->images[o.image], (*geometry_)[o.image], o.keypoint));
            }
            all.resize(views.size());
            std::iota(all.begin(), all.end(), 0);
            const std::optional<Eigen::Vector3d> p = TriangulateDlt(views, all);
            tp.valid = false;
            if (p) {
              for (size_t a = 1; a < views.size() && !tp.valid; ++a) {
                tp.valid = RayAngle(*p, views[0], views[a]) >= min_angle;
              }
              tp.point = *p;
            }
          }
        });
  }

  // The track each feature of the image joins (-1: a new track), decided
  // against the map before this image.
  StatusOr<std::vector<int>> Match(int image_index) const {
    const ReferenceImage& image = map_->images[image_index];
    const int n = image.features.size();
    // One index over the descriptors of the reference views; each track has
    // at most one descriptor per view, so views + 1 neighbours include the
    // nearest descriptor of a second track.
    const std::vector<int> views = ReferenceViews(image_index);
    std::vector<cv::Mat> blocks;
    std::vector<int> row_track;
    for (int j : views) {
      blocks.push_back(map_->images[j].features.descriptors);
      row_track.insert(row_track.end(), map_->images[j].track.begin(), map_->images[j].track.end());
    }
    cv::Mat descriptors;
    cv::vconcat(blocks, descriptors);
    StatusOr<DescriptorIndex> index = DescriptorIndex::Build(descriptors, options_.match);
    if (!index.ok()) {
      return index.status();
    }
    const int k = std::min(static_cast<int>(views.size()) + 1, descriptors.rows);
    std::vector<std::vector<Neighbor>> candidates = index->Knn(image.features.descriptors, k);
    for (std::vector<Neighbor>& c : candidates) {
      for (Neighbor& nb : c) {
        nb.index = row_track[nb.index];  // (track, distance) from here on
      }
    }
    std::vector<int> candidate(n, -1);
    std::vector<float> best_distance(n, std::numeric_limits<float>::infinity());
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 64), [&](const tbb::blocked_range<int>& r) {
      for (int q = r.begin(); q < r.end(); ++q) {
        std::vector<Neighbor>& c = candidates[q];
        // Closest first, ties by track: independent of the view order.
        std::sort(c.begin(), c.end(), [](const Neighbor& a, const Neighbor& b) {
          return a.distance != b.distance ? a.distance < b.distance : a.index < b.index;
        });
        candidate[q] = Decide(image_index, q, c);
        if (!c.empty()) {
          best_distance[q] = c[0].distance;
        }
      }
    });
    // One feature per track and image: the closest claim wins; the order
    // (distance, then feature index) is unique, hence deterministic.
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return best_distance[a] != best_distance[b] ? best_distance[a] < best_distance[b] : a < b;
    });
    std::vector<int> assigned(n, -1);
    std::vector<bool> claimed(map_->tracks.size(), false);
    for (int q : order) {
      const int t = candidate[q];
      if (t >= 0 && !claimed[t]) {
        claimed[t] = true;
        assigned[q] = t;
      }
    }
    return assigned;
  }

 private:
  // The earlier images to match against: all of them, or the
  // options_.match_views most similar viewpoints.
  std::vector<int> ReferenceViews(int image_index) const {
    std::vector<int> views = added_;
    const int m = options_.match_views;
    if (m > 0 && static_cast<int>(views.size()) > m) {
      const Pose& pose = map_->images[image_index].world_from_camera;
      std::vector<std::pair<double, int>> by_distance;
      by_distance.reserve(views.size());
      for (int j : views) {
        by_distance.emplace_back(ViewDistance(pose, map_->images[j].world_from_camera), j);
      }
      std::sort(by_distance.begin(), by_distance.end());
      views.clear();
      for (int k = 0; k < m; ++k) {
        views.push_back(by_distance[k].second);
      }
      std::sort(views.begin(), views.end());
    }
    return views;
  }

  // The thesis' matching test for one image feature (feature_map.h, step
  // 2); `candidates` hold (track, distance), closest first.
  int Decide(int image_index, int q, const std::vector<Neighbor>& candidates) const {
    if (candidates.empty() || candidates[0].distance > options_.match.max_distance) {
      return -1;
    }
    const int t = candidates[0].index;
    float other = std::numeric_limits<float>::infinity();
    for (const Neighbor& c : candidates) {
      if (c.index != t) {
        other = c.distance;
        break;
      }
    }
    const Track& track = map_->tracks[t];
    if (track.observations.size() == 1) {
      // Lowe's ratio test against the second-best map feature.
      if (!(candidates[0].distance < options_.match.ratio * other)) {
        return -1;
      }
    } else {
      // Adapted test: mean distance to all of t's descriptors.
      const cv::Mat query = map_->images[image_index].features.descriptors.row(q);
      double sum = 0.0;
      for (const Observation& o : track.observations) {
        sum += cv::norm(query, map_->images[o.image].features.descriptors.row(o.keypoint),
                        cv::NORM_L2);
      }
      const double mean = sum / static_cast<double>(track.observations.size());
      if (!(mean < options_.multi_descriptor_ratio * other)) {
        return -1;
      }
    }
    if (options_.max_epipolar_px > 0.0 && !GeometricallyConsistent(image_index, q, t)) {
      return -1;
    }
    return t;
  }

  // The feature lies within max_epipolar_px of the epipolar line of every
  // observation of the track and, once the track's observations triangulate
  // with baseline (linear triangulation), within max_epipolar_px of the
  // projection of that point.
  bool GeometricallyConsistent(int image_index, int q, int t) const {
    const TrackView view = MakeView(map_->images[image_index], (*geometry_)[image_index], q);
    const double focal = 0.5 * (camera_.fx + camera_.fy);
    for (const Observation& o : map_->tracks[t].observations) {
      const TrackView other = MakeView(map_->images[o.image], (*geometry_)[o.image], o.keypoint);
      if (SampsonDistancePx(view, other, focal) > options_.max_epipolar_px) {
        return false;
      }
    }
    const TrackPoint& tp = track_point_[t];
    if (!tp.valid) {
      return true;
    }
    const std::optional<Eigen::Vector2d> predicted =
        camera_.Project(view.camera_from_world * tp.point);
    return predicted && (*predicted - view.pixel).norm() <= options_.max_epipolar_px;
  }

  struct TrackPoint {
    bool stale = true;
    bool valid = false;  // triangulated with baseline
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
  };

  const CameraModel& camera_;
  const MapOptions& options_;
  FeatureMap* map_;
  const std::vector<ImageGeometry>* geometry_;
  std::vector<int> added_;               // images in the map, in order
  std::vector<TrackPoint> track_point_;  // per track, for the geometric gate
};

// Camera centres within this share of the longest baseline from a line lie on it.
constexpr double kCollinearTolerance = 0.05;

// True if the camera centres of the track's inlier observations lie on one
// line: every centre within kCollinearTolerance (5 %) of the longest baseline
// from the line through the two farthest-apart centres (two views always do).
bool InlierCentresCollinear(const FeatureMap& map, const Track& track) {
  std::vector<Eigen::Vector3d> centres;
  for (size_t k = 0; k < track.observations.size(); ++k) {
    if (track.inlier[k]) {
      centres.push_back(map.images[track.observations[k].image].world_from_camera.translation());
    }
  }
  double longest = 0.0;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < centres.size(); ++i) {
    for (size_t j = i + 1; j < centres.size(); ++j) {
      if (const double d = (centres[i] - centres[j]).norm(); d > longest) {
        longest = d;
        a = centres[i];
        b = centres[j];
      }
    }
  }
  if (longest <= 0.0) {
    return true;
  }
  const Eigen::Vector3d direction = (b - a) / longest;
  return std::all_of(centres.begin(), centres.end(), [&](const Eigen::Vector3d& c) {
    return (c - a).cross(direction).norm() <= kCollinearTolerance * longest;
  });
}

// The features with a depth of one image in square cells of the support
// radius, for neighbour queries.
class DepthGrid {
 public:
  DepthGrid(const ReferenceImage& image, double cell) : image_(image), cell_(cell) {
    for (int k = 0; k < image.features.size(); ++k) {
      if (image.depth[k] != kNoDepth) {
        cells_[Key(image.features.keypoints[k].pixel)].push_back(k);
      }
    }
  }

  // Depths of the features of other tracks within `radius` of keypoint k.
  void Neighbours(int k, double radius, std::vector<float>* depths) const {
    depths->clear();
    const Eigen::Vector2d& p = image_.features.keypoints[k].pixel;
    const auto [cx, cy] = Cell(p);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const auto it = cells_.find(Pack(cx + dx, cy + dy));
        if (it == cells_.end()) {
          continue;
        }
        for (int j : it->second) {
          if (image_.track[j] != image_.track[k] &&
              (image_.features.keypoints[j].pixel - p).norm() <= radius) {
            depths->push_back(image_.depth[j]);
          }
        }
      }
    }
  }

 private:
  std::pair<int, int> Cell(const Eigen::Vector2d& p) const {
    return {static_cast<int>(std::floor(p.x() / cell_)),
            static_cast<int>(std::floor(p.y() / cell_))};
  }
  static int64_t Pack(int x, int y) { return (static_cast<int64_t>(x) << 32) ^ (y & 0xffffffffLL); }
  int64_t Key(const Eigen::Vector2d& p) const {
    const auto [x, y] = Cell(p);
    return Pack(x, y);
  }

  const ReferenceImage& image_;
  double cell_;
  std::unordered_map<int64_t, std::vector<int>> cells_;
};

// Every observation of track t but the first becomes a track of its own;
// none keeps a depth.
void SplitTrack(int t, FeatureMap* map) {
  const std::vector<Observation> observations = map->tracks[t].observations;
  const Eigen::Matrix<uint8_t, 3, 1> color = map->tracks[t].color;
  for (size_t k = 0; k < observations.size(); ++k) {
    const Observation& o = observations[k];
    map->images[o.image].depth[o.keypoint] = kNoDepth;
    if (k == 0) {
      continue;  // the first observation stays in track t
    }
    Track single;
    single.observations = {o};
    single.inlier = {false};
    single.color = color;
    map->images[o.image].track[o.keypoint] = static_cast<int>(map->tracks.size());
    map->tracks.push_back(std::move(single));
  }
  Track& track = map->tracks[t];
  track.observations.resize(1);
  track.inlier = {false};
  track.triangulated = false;
  track.mean_reprojection_px = 0.0;
}

// Largest distance between two camera centres of usable images (m).
double LargestBaseline(const FeatureMap& map) {
  double best = 0.0;
  for (size_t a = 0; a < map.images.size(); ++a) {
    for (size_t b = a + 1; b < map.images.size(); ++b) {
      if (map.images[a].usable && map.images[b].usable) {
        best = std::max(best, (map.images[a].world_from_camera.translation() -
                               map.images[b].world_from_camera.translation())
                                  .norm());
      }
    }
  }
  return best;
}

// An input pose is a rigid motion when its linear part is a rotation to this tolerance
// (IsValidPose).
constexpr double kPoseTolerance = 1e-6;

// Building step 0: the map's images from the inputs, their features moved in; images that
// cannot be used keep no features and leave a warning. Fails for a pose that is not a rigid
// motion; returns the number of usable images.
StatusOr<int> InitialiseImages(const std::vector<MapInputImage>& inputs,
                               std::vector<ImageFeatures>* features,
                               std::vector<std::string>* skip_reason, FeatureMap* map,
                               MapBuildReport* report) {
  map->images.resize(inputs.size());
  int usable = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    ReferenceImage& image = map->images[i];
    image.name = inputs[i].name;
    image.world_from_camera = inputs[i].world_from_camera;
    if (!IsValidPose(image.world_from_camera, kPoseTolerance)) {
      return InvalidArgument("{}: the camera pose is not a rigid motion",
                             ImageLabel(static_cast<int>(i), image.name));
    }
    image.features = std::move((*features)[i]);
    std::string& skip = (*skip_reason)[i];
    if (skip.empty() && image.features.empty()) {
      skip = "no SIFT features (an image without texture?)";
    }
    image.usable = skip.empty();
    if (!image.usable) {
      image.features = ImageFeatures{};
      image.features.descriptors = cv::Mat(0, kSiftDescriptorSize, CV_32FC1);
      report->warnings.push_back(
          fmt::format("{}: {}; skipped", ImageLabel(static_cast<int>(i), image.name), skip));
    }
    usable += image.usable ? 1 : 0;
  }
  return usable;
}

// A map needs two usable images whose camera centres lie min_baseline apart.
Status CheckBaseline(const FeatureMap& map, int usable, const MapOptions& options) {
  if (usable < 2) {
    return Status(StatusCode::kFailedPrecondition,
                  fmt::format("only {} of {} images are usable: a map needs at least two", usable,
                              map.images.size()));
  }
  if (const double baseline = LargestBaseline(map); baseline < options.min_baseline) {
    return Status(
        StatusCode::kFailedPrecondition,
        fmt::format("all {} usable camera positions lie within {:.3g} m of each other "
                    "(minimum baseline {} m): no baseline, nothing can be triangulated; are "
                    "the poses identical?",
                    usable, baseline, options.min_baseline));
  }
  return Status::Ok();
}

// Building step 2: incremental matching, image by image in order (feature_map.h), then the
// colour of every track from its first observation.
Status MatchImages(const CameraModel& camera, const std::vector<MapInputImage>& inputs,
                   const MapOptions& options, FeatureMap* map, MapBuildReport* report) {
  const auto matching_start = std::chrono::steady_clock::now();
  const double matching_cpu_start = ProcessCpuSeconds();
  std::vector<ImageGeometry> geometry(map->images.size());
  tbb::parallel_for(0, static_cast<int>(map->images.size()),
                    [&](int i) { geometry[i] = MakeGeometry(camera, map->images[i]); });
  MatchingState state(camera, options, map, &geometry);
  bool first = true;
  for (int i = 0; i < static_cast<int>(map->images.size()); ++i) {
    if (!map->images[i].usable) {
      continue;
    }
    state.RefreshTrackPoints();
    std::vector<int> assigned;
    if (!first) {
      StatusOr<std::vector<int>> matched = state.Match(i);
      if (!matched.ok()) {
        return matched.status();
      }
      assigned = std::move(matched).value();
    }
    state.AddImage(i, assigned);
    first = false;
  }
  for (Track& track : map->tracks) {
    const Observation& o = track.observations.front();
    track.color = SampleColor(inputs[o.image].image,
                              map->images[o.image].features.keypoints[o.keypoint].pixel);
  }
  report->matching_s = SecondsSince(matching_start);
  report->matching_cpu_s = ProcessCpuSeconds() - matching_cpu_start;
  return Status::Ok();
}

// Building step 3: triangulation of every track, then the track checks: tracks without a
// point in front of all their cameras, or without one within the reprojection tolerance of
// two observations, are not of one scene point and are split (split_inconsistent); rejected
// observations leave their track (detach_outliers); the surface check.
void TriangulateAndCheck(const MapOptions& options, FeatureMap* map, MapBuildReport* report) {
  const auto triangulation_start = std::chrono::steady_clock::now();
  const double triangulation_cpu_start = ProcessCpuSeconds();
  const std::vector<TriangulationStatus> status =
      TriangulateAll(options.triangulation, options.seed, map, report);
  if (options.split_inconsistent) {
    for (size_t t = 0; t < status.size(); ++t) {
      if (status[t] == TriangulationStatus::kBehindCamera ||
          status[t] == TriangulationStatus::kReprojection ||
          status[t] == TriangulationStatus::kNoConsensus) {
        SplitTrack(static_cast<int>(t), map);
        ++report->split_inconsistent;
      }
    }
  }
  if (options.detach_outliers) {
    DetachOutliers(map);
  }
  report->split_unsupported = SplitUnsupported(options, map);
  // The triangulation stage includes the track checks after it.
  report->triangulation_s = SecondsSince(triangulation_start);
  report->triangulation_cpu_s = ProcessCpuSeconds() - triangulation_cpu_start;
}

// Building step 4: the bundle adjustment. A failed adjustment leaves the map as
// triangulated, with a warning; after a successful one the observations it rejected leave
// their tracks (detach_outliers).
void Adjust(const MapOptions& options, FeatureMap* map, MapBuildReport* report) {
  const auto adjustment_start = std::chrono::steady_clock::now();
  const double adjustment_cpu_start = ProcessCpuSeconds();
  if (Status s = AdjustFeatureMap(options.adjustment, map, &report->adjustment); !s.ok()) {
    report->warnings.push_back(s.message() + "; the map keeps the known poses");
  } else if (options.detach_outliers) {
    DetachOutliers(map);
  }
  report->adjustment_s = SecondsSince(adjustment_start);
  report->adjustment_cpu_s = ProcessCpuSeconds() - adjustment_cpu_start;
}

StatusOr<FeatureMap> BuildFromFeatures(const CameraModel& camera,
                                       const std::vector<MapInputImage>& inputs,
                                       std::vector<ImageFeatures> features,
                                       std::vector<std::string> skip_reason,
                                       const MapOptions& options, MapBuildReport* report) {
  VILC_CHECK(features.size() == inputs.size() && skip_reason.size() == inputs.size(),
             "one feature set and skip reason per input image");
  FeatureMap map;
  map.camera = camera;
  map.method = options.triangulation.method;
  const StatusOr<int> usable = InitialiseImages(inputs, &features, &skip_reason, &map, report);
  if (!usable.ok()) {
    return usable.status();
  }
  if (Status s = CheckBaseline(map, *usable, options); !s.ok()) {
    return s;
  }
  if (Status s = MatchImages(camera, inputs, options, &map, report); !s.ok()) {
    return s;
  }
  TriangulateAndCheck(options, &map, report);
  if (options.adjustment.enabled) {
    Adjust(options, &map, report);
  }
  return map;
}

}  // namespace

Status MapOptions::Validate() const {
  if (Status s = sift.Validate(); !s.ok()) {
    return InvalidArgument("sift.{}", s.message());
  }
  if (Status s = match.Validate(); !s.ok()) {
    return InvalidArgument("match.{}", s.message());
  }
  if (Status s = triangulation.Validate(); !s.ok()) {
    return InvalidArgument("triangulation.{}", s.message());
  }
  if (Status s = adjustment.Validate(); adjustment.enabled && !s.ok()) {
    return InvalidArgument("adjustment.{}", s.message());
  }
  if (!(multi_descriptor_ratio > 0.0 && multi_descriptor_ratio <= 1.0)) {
    return InvalidArgument("multi_descriptor_ratio must lie in (0, 1], got {}",
                           multi_descriptor_ratio);
  }
  if (!(max_epipolar_px >= 0.0)) {
    return InvalidArgument("max_epipolar_px must be >= 0 (0 disables), got {}", max_epipolar_px);
  }
  if (match_views < 0) {
    return InvalidArgument("match_views must be >= 0 (0 = all earlier images), got {}",
                           match_views);
  }
  if (!(depth_support_radius_px >= 0.0)) {
    return InvalidArgument("depth_support_radius_px must be >= 0 (0 disables), got {}",
                           depth_support_radius_px);
  }
  if (!(depth_support_tolerance > 0.0)) {
    return InvalidArgument("depth_support_tolerance must be > 0, got {}", depth_support_tolerance);
  }
  if (depth_support_min < 1) {
    return InvalidArgument("depth_support_min must be >= 1, got {}", depth_support_min);
  }
  if (!(min_baseline >= 0.0)) {
    return InvalidArgument("min_baseline must be >= 0, got {}", min_baseline);
  }
  return Status::Ok();
}

int ReferenceImage::NumWithDepth() const {
  return static_cast<int>(
      std::count_if(depth.begin(), depth.end(), [](float d) { return d != kNoDepth; }));
}

int FeatureMap::NumTriangulated() const {
  return static_cast<int>(
      std::count_if(tracks.begin(), tracks.end(), [](const Track& t) { return t.triangulated; }));
}

int FeatureMap::NumMultiView() const {
  return static_cast<int>(std::count_if(tracks.begin(), tracks.end(),
                                        [](const Track& t) { return t.observations.size() >= 2; }));
}

Status TriangulateFeatureMap(const TriangulationOptions& options, uint64_t seed, FeatureMap* map,
                             MapBuildReport* report) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  TriangulateAll(options, seed, map, report);
  return Status::Ok();
}

namespace {

// Triangulates every track; returns the status per track.
std::vector<TriangulationStatus> TriangulateAll(const TriangulationOptions& options, uint64_t seed,
                                                FeatureMap* map, MapBuildReport* report) {
  const auto start = std::chrono::steady_clock::now();
  map->method = options.method;
  std::vector<ImageGeometry> geometry(map->images.size());
  tbb::parallel_for(0, static_cast<int>(map->images.size()), [&](int i) {
    geometry[i] = MakeGeometry(map->camera, map->images[i]);
    map->images[i].depth.assign(map->images[i].features.keypoints.size(), kNoDepth);
  });
  const int n = static_cast<int>(map->tracks.size());
  std::vector<TriangulationStatus> status(n, TriangulationStatus::kTooFewViews);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& r) {
    std::vector<TrackView> views;
    for (int t = r.begin(); t < r.end(); ++t) {
      Track& track = map->tracks[t];
      track.triangulated = false;
      track.inlier.assign(track.observations.size(), false);
      if (track.observations.size() < 2) {
        continue;
      }
      views.clear();
      for (const Observation& o : track.observations) {
        views.push_back(MakeView(map->images[o.image], geometry[o.image], o.keypoint));
      }
      const TriangulationResult result =
          TriangulateTrack(map->camera, views, options, seed + static_cast<uint64_t>(t));
      status[t] = result.status;
      if (!result.ok()) {
        continue;
      }
      track.triangulated = true;
      track.point_in_world = result.point_in_world;
      track.mean_reprojection_px = result.mean_reprojection_px;
      track.inlier = result.inlier;
      // Each (image, keypoint) belongs to one track: no two tasks write the
      // same depth entry.
      for (size_t k = 0; k < views.size(); ++k) {
        if (result.inlier[k]) {
          const Observation& o = track.observations[k];
          map->images[o.image].depth[o.keypoint] = static_cast<float>(result.depth[k]);
        }
      }
    }
  });
  if (report != nullptr) {
    report->triangulation_s = SecondsSince(start);
    report->triangulation_status_counts.assign(
        static_cast<int>(TriangulationStatus::kInvalidOptions) + 1, 0);
    for (int t = 0; t < n; ++t) {
      if (map->tracks[t].observations.size() >= 2) {
        ++report->triangulation_status_counts[static_cast<int>(status[t])];
      }
    }
  }
  return status;
}

}  // namespace

void DetachOutliers(FeatureMap* map) {
  const size_t n = map->tracks.size();
  for (size_t t = 0; t < n; ++t) {
    if (map->tracks[t].observations.size() < 2 || !map->tracks[t].triangulated) {
      continue;
    }
    // Copies: adding tracks below may reallocate map->tracks.
    const std::vector<Observation> observations = map->tracks[t].observations;
    const std::vector<bool> inlier = map->tracks[t].inlier;
    const Eigen::Matrix<uint8_t, 3, 1> color = map->tracks[t].color;
    std::vector<Observation> kept;
    for (size_t k = 0; k < observations.size(); ++k) {
      const Observation& o = observations[k];
      if (inlier[k]) {
        kept.push_back(o);
        continue;
      }
      // The rejected observation becomes a map feature of its own.
      Track single;
      single.observations = {o};
      single.inlier = {false};
      single.color = color;
      map->images[o.image].track[o.keypoint] = static_cast<int>(map->tracks.size());
      map->images[o.image].depth[o.keypoint] = kNoDepth;
      map->tracks.push_back(std::move(single));
    }
    map->tracks[t].inlier.assign(kept.size(), true);
    map->tracks[t].observations = std::move(kept);
  }
}

StatusOr<int> SplitUnsupportedTracks(const MapOptions& options, FeatureMap* map) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  return SplitUnsupported(options, map);
}

namespace {

int SplitUnsupported(const MapOptions& options, FeatureMap* map) {
  const double radius = options.depth_support_radius_px;
  if (radius <= 0.0) {
    return 0;
  }
  std::vector<std::unique_ptr<DepthGrid>> grids(map->images.size());
  tbb::parallel_for(0, static_cast<int>(map->images.size()),
                    [&](int i) { grids[i] = std::make_unique<DepthGrid>(map->images[i], radius); });
  // Decided on the map before any split, in parallel; applied in track order.
  const int n = static_cast<int>(map->tracks.size());
  std::vector<char> split(n, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& r) {
    std::vector<float> depths;
    for (int t = r.begin(); t < r.end(); ++t) {
      const Track& track = map->tracks[t];
      if (!track.triangulated || !InlierCentresCollinear(*map, track)) {
        continue;
      }
      for (size_t k = 0; k < track.observations.size() && split[t] == 0; ++k) {
        const Observation& o = track.observations[k];
        const float depth = map->images[o.image].depth[o.keypoint];
        if (!track.inlier[k] || depth == kNoDepth) {
          continue;
        }
        grids[o.image]->Neighbours(o.keypoint, radius, &depths);
        if (static_cast<int>(depths.size()) <= options.depth_support_min) {
          continue;  // too few neighbours to judge
        }
        const auto agree = std::count_if(depths.begin(), depths.end(), [&](float d) {
          return std::abs(d - depth) <= options.depth_support_tolerance * depth;
        });
        split[t] = agree < options.depth_support_min ? 1 : 0;
      }
    }
  });
  int count = 0;
  for (int t = 0; t < n; ++t) {
    if (split[t] == 0) {
      continue;
    }
    ++count;
    SplitTrack(t, map);
  }
  return count;
}

}  // namespace

StatusOr<FeatureMap> BuildFeatureMapFromFeatures(const CameraModel& camera,
                                                 const std::vector<MapInputImage>& inputs,
                                                 std::vector<ImageFeatures> features,
                                                 const MapOptions& options,
                                                 MapBuildReport* report) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = camera.Validate(); !s.ok()) {
    return s;
  }
  if (features.size() != inputs.size()) {
    return InvalidArgument("{} feature sets for {} images", features.size(), inputs.size());
  }
  MapBuildReport local;
  MapBuildReport* r = report != nullptr ? report : &local;
  std::vector<std::string> skip(inputs.size());
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (inputs[i].image.empty()) {
      skip[i] = "could not be read (empty image)";
    }
  }
  return BuildFromFeatures(camera, inputs, std::move(features), std::move(skip), options, r);
}

StatusOr<FeatureMap> BuildFeatureMap(const CameraModel& camera,
                                     const std::vector<MapInputImage>& inputs,
                                     const MapOptions& options, MapBuildReport* report) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = camera.Validate(); !s.ok()) {
    return s;
  }
  MapBuildReport local;
  MapBuildReport* r = report != nullptr ? report : &local;
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  const int n = static_cast<int>(inputs.size());
  std::vector<ImageFeatures> features(n);
  std::vector<std::string> skip(n);
  tbb::parallel_for(0, n, [&](int i) {
    const cv::Mat& image = inputs[i].image;
    if (image.empty()) {
      skip[i] = "could not be read (empty image)";
      return;
    }
    if (image.cols != camera.width || image.rows != camera.height) {
      skip[i] = fmt::format("the image is {}x{} but the camera is {}x{}", image.cols, image.rows,
                            camera.width, camera.height);
      return;
    }
    StatusOr<ImageFeatures> f = ExtractSift(image, options.sift);
    if (!f.ok()) {
      skip[i] = f.status().message();
      return;
    }
    features[i] = std::move(f).value();
  });
  r->extraction_s = SecondsSince(start);
  r->extraction_cpu_s = ProcessCpuSeconds() - cpu_start;
  return BuildFromFeatures(camera, inputs, std::move(features), std::move(skip), options, r);
}

}  // namespace vilc
