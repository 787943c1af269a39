#pragma once

// The global feature map of the reference run (thesis 3.2.1, Fig. 3.6).
//
// Input: one image and one known camera pose `world_from_camera`
// (= FK(q) * flange_from_camera) per waypoint. Output: SIFT features of
// every reference image, map features ("tracks") linking the image features
// that see the same scene point, a triangulated world point per track seen
// in two or more views, and for every reference image the depth of each of
// its features in that camera (what the visual odometry uses: features with
// and without depth).
//
// Building (BuildFeatureMap):
//  1. Extraction: SIFT on every image (parallel over images).
//  2. Incremental matching: the first usable image's features start the
//     map, one track each. Every later image is matched against the
//     descriptors of the map with kNN: one index over the descriptors of all
//     earlier images (the whole map) or of the `match_views` earlier images
//     with the most similar viewpoints, queried for views + 1 neighbours (a
//     track has at most one descriptor per image, so these include the
//     nearest descriptor of a second track). For each
//     image feature with nearest map descriptor at distance d1, belonging to
//     track t, and nearest descriptor of any other track at d_other:
//       - t has one descriptor: Lowe's ratio test d1 < ratio * d_other;
//       - t has several: the thesis' adapted test
//         mean_k ||f - f_t,k|| < multi_descriptor_ratio * d_other,
//         the average distance to all of t's descriptors against the best
//         distance to any other map feature.
//     Optionally (max_epipolar_px > 0, not in the thesis) the feature must
//     also lie within max_epipolar_px (Sampson distance) of the epipolar
//     lines of all of t's observations under the known poses. Two features
//     of one image never join the same track: the closer one (d1) wins.
//     Unmatched features become new tracks. The decisions for one image are
//     computed in parallel against the map as it was before that image, then
//     applied in feature order, so the result does not depend on threads.
//  3. Triangulation of every track with two or more observations
//     (triangulation.h; parallel over tracks, per-track seeds); observations
//     rejected by it leave their track (detach_outliers).
//  4. Bundle adjustment of the poses and points with the known poses as
//     priors (bundle_adjustment.h; not in the thesis), which makes the
//     depths consistent with the images where the robot's poses are not.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "vilc/camera/camera_model.h"
#include "vilc/features/features.h"
#include "vilc/geometry/se3.h"
#include "vilc/mapping/bundle_adjustment.h"
#include "vilc/mapping/triangulation.h"
#include "vilc/util/status.h"

namespace vilc {

struct MapOptions {
  SiftOptions sift;
  // Matcher and the single-descriptor ratio (match.ratio); cross_check is
  // not used by the map (a map feature has many descriptors). One k-d tree
  // and 16 checks: the map queries a new index per image, and OpenCV's tree
  // construction dominates otherwise; 16 instead of 32 checks and 4 instead
  // of 6 reference views cut the matching's CPU time by a third at the same
  // accuracy (docs/mapping.md, measurements).
  MatchOptions match = {.matcher = MatcherType::kFlannKdTree,
                        .ratio = 0.7,
                        .cross_check = false,
                        .max_distance = 1e9,
                        .flann_trees = 1,
                        .flann_checks = 16,
                        .flann_seed = 1};
  // The thesis' adapted test for map features with several descriptors.
  double multi_descriptor_ratio = 0.7;
  // Geometric gate on the known poses (pixels); 0 disables it (pure thesis).
  double max_epipolar_px = 1.5;
  // Match each image against the map features seen in this many earlier
  // images with the most similar viewpoints; 0 = all earlier images (the
  // whole map, as in the thesis).
  int match_views = 4;
  TriangulationOptions triangulation;
  // Step 4; adjustment.enabled = false gives the thesis' map (points from
  // the known poses as they are).
  BundleAdjustmentOptions adjustment;
  // After triangulation, observations the triangulation rejected leave
  // their track and become map features of their own (DetachOutliers).
  bool detach_outliers = true;
  // Tracks whose triangulation finds no point in front of all their cameras
  // or none within the reprojection tolerance of two observations
  // (kBehindCamera, kReprojection, kNoConsensus) are split into
  // single-observation tracks: their observations are not of one point.
  bool split_inconsistent = true;
  // Surface check of tracks whose inlier cameras lie on one line (two views,
  // or views along one straight stretch of the path): along such a baseline
  // a repeated texture element shifted along the epipolar line is
  // geometrically consistent in every view, at a wrong depth. Such a track
  // is split into single-observation tracks when, in one of its images, its
  // depth disagrees (by more than depth_support_tolerance, relative) with
  // all but fewer than depth_support_min of the depths of the other map
  // features within depth_support_radius_px, and at least
  // depth_support_min + 1 such neighbours exist. 0 radius disables it.
  double depth_support_radius_px = 40.0;
  double depth_support_tolerance = 0.04;
  int depth_support_min = 2;
  // Camera centres closer than this (m) to each other all over the run give
  // no baseline: BuildFeatureMap fails.
  double min_baseline = 1e-3;
  // Seed of the triangulation RANSAC (per track: seed + track index).
  uint64_t seed = 1;

  // Every part (sift, match, triangulation, and adjustment when enabled; their
  // messages prefixed with the part's name, "triangulation.min_angle_deg ...")
  // and every field of its own; the message names the field.
  Status Validate() const;
};

struct MapInputImage {
  std::string name;  // for messages (e.g. the file name)
  cv::Mat image;     // 8-bit grey or BGR; empty = could not be loaded
  Pose world_from_camera = Pose::Identity();
};

// A feature of a reference image that belongs to track `track` (-1 if none).
struct Observation {
  int image = -1;
  int keypoint = -1;
};

struct Track {
  std::vector<Observation> observations;  // at most one per image, in image order
  bool triangulated = false;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  double mean_reprojection_px = 0.0;  // over the observations used (inliers)
  std::vector<bool> inlier;           // per observation
  Eigen::Matrix<uint8_t, 3, 1> color = Eigen::Matrix<uint8_t, 3, 1>::Zero();  // RGB
};

inline constexpr float kNoDepth = 0.0f;

struct ReferenceImage {
  std::string name;
  // The known pose, refined by the bundle adjustment when it ran.
  Pose world_from_camera = Pose::Identity();
  ImageFeatures features;
  // Per keypoint: its track and its depth in this camera (m, the z
  // coordinate; kNoDepth where the track is not triangulated or this
  // observation is an outlier).
  std::vector<int> track;
  std::vector<float> depth;
  bool usable = false;  // loaded, with features

  int NumWithDepth() const;
};

struct FeatureMap {
  CameraModel camera;
  TriangulationMethod method = TriangulationMethod::kStrong;
  std::vector<ReferenceImage> images;
  std::vector<Track> tracks;

  int NumTriangulated() const;
  // Tracks with two or more observations.
  int NumMultiView() const;
};

struct MapBuildReport {
  double extraction_s = 0.0;
  double matching_s = 0.0;
  double triangulation_s = 0.0;
  // CPU time of the process (all threads) in each stage, seconds.
  double extraction_cpu_s = 0.0;
  double matching_cpu_s = 0.0;
  double triangulation_cpu_s = 0.0;
  double adjustment_s = 0.0;  // step 4, wall and CPU
  double adjustment_cpu_s = 0.0;
  BundleAdjustmentReport adjustment;
  // Per-image problems that did not stop the build (unreadable image, no
  // features), in image order.
  std::vector<std::string> warnings;
  // Per triangulation status (index = TriangulationStatus) over tracks with
  // two or more observations.
  std::vector<int> triangulation_status_counts;
  // Tracks split by the surface check (MapOptions::depth_support_radius_px).
  int split_unsupported = 0;
  // Tracks split because their triangulation failed (split_inconsistent).
  int split_inconsistent = 0;
};

// Extraction, matching and triangulation (see above). Errors: invalid
// options or camera, fewer than two usable images, invalid poses, or all
// camera centres within min_baseline (no baseline). Unreadable or empty
// images and images without features are skipped with a warning.
StatusOr<FeatureMap> BuildFeatureMap(const CameraModel& camera,
                                     const std::vector<MapInputImage>& inputs,
                                     const MapOptions& options, MapBuildReport* report = nullptr);

// The matching and triangulation steps on already extracted features
// (features[i] for inputs[i]; an empty ImageFeatures marks an unusable
// image). BuildFeatureMap = extraction + this.
StatusOr<FeatureMap> BuildFeatureMapFromFeatures(const CameraModel& camera,
                                                 const std::vector<MapInputImage>& inputs,
                                                 std::vector<ImageFeatures> features,
                                                 const MapOptions& options,
                                                 MapBuildReport* report = nullptr);

// Re-runs only the triangulation (e.g. with the other method) on a map.
// Invalid options are an error (map unchanged).
Status TriangulateFeatureMap(const TriangulationOptions& options, uint64_t seed, FeatureMap* map,
                             MapBuildReport* report = nullptr);

// Moves every observation that its track's triangulation marked as an
// outlier into a new single-observation track, so every track of the map is
// consistent with its point.
void DetachOutliers(FeatureMap* map);

// The surface check of MapOptions::depth_support_radius_px on a triangulated
// map; returns the number of tracks split. Invalid options are an error (map
// unchanged).
StatusOr<int> SplitUnsupportedTracks(const MapOptions& options, FeatureMap* map);

// Binary map file (docs/mapping.md, "Files"), little-endian: a header of
// the magic "VILCMAP\0", a uint32 format version (kFeatureMapVersion), the
// uint64 size of the payload and its uint32 CRC-32 (zlib's, as in gzip and
// PNG), then the payload: the camera, images (name, pose, keypoints,
// descriptors, track and depth per keypoint) and tracks. Written atomically.
inline constexpr uint32_t kFeatureMapVersion = 2;
Status SaveFeatureMap(const FeatureMap& map, const std::string& path);
// kParseError for a wrong magic, another version (version 1, without a
// checksum, with the way to rebuild it), a truncated file, a checksum that
// does not match, or contents that ValidateFeatureMap refuses; every
// message names the file.
StatusOr<FeatureMap> LoadFeatureMap(const std::string& path);

// Ok when the map is consistent: a camera that passes
// CheckPlausibleIntrinsics (the ranges of a real camera); per image one track, depth
// and descriptor per keypoint, a finite camera position, keypoints finite
// and inside the image (1 px of slack), depths finite and >= 0, finite
// descriptors, track indices in range; per track a finite point and
// reprojection error and observations of existing keypoints. The message
// names the image or track.
Status ValidateFeatureMap(const FeatureMap& map);

// Intrinsics of a map and of a camera file agree to this relative tolerance
// (the map stores the camera's doubles, so they agree to the bit unless the
// camera file changed).
inline constexpr double kMapCameraTolerance = 1e-9;
// Ok when `camera` (the camera file `camera_source`) has the size and the
// intrinsics the map at `map_source` was built with; otherwise an error
// naming the first value that differs, in both.
Status CheckMapCamera(const CameraModel& map_camera, const std::string& map_source,
                      const CameraModel& camera, const std::string& camera_source);

// ASCII PLY of the triangulated points with their colours (x y z in the
// world frame, m; red green blue), written atomically.
Status ExportPly(const FeatureMap& map, const std::string& path);

}  // namespace vilc
