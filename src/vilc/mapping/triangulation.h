#pragma once

// Triangulation of one map feature (track) from its observations in views
// with known camera poses (thesis 2.6.1, 3.2.1). Two methods:
//
// kThesis (thesis 3.2.1): every pair of observations (a, b) gives a depth
// estimate by two-view linear triangulation. RANSAC over the observations
// with the fundamental matrices of the known poses removes wrong ones: a
// hypothesis is a pair (a, b); an observation c is an inlier when its
// Sampson distance to both a and b under F_ca, F_cb is within
// `epipolar_tolerance_px`. The largest consensus set wins (ties: the first
// hypothesis). The point is the average of the points of all inlier pairs,
// and the depth of the feature in view j is the average of the depths in
// camera j of the inlier pairs containing j.
//
// kStrong: multi-view DLT (Hartley & Zisserman 12.2) on all observations,
// then Gauss-Newton (Levenberg-Marquardt damped) refinement of the point on
// the pixel reprojection errors through the full camera model,
//
//   X* = argmin_X sum_j || pi(camera_j_from_world X) - u_j ||^2,
//
// and then the checks: the worst observation is dropped and the point
// re-solved while any reprojection error exceeds `max_reprojection_px`;
// the point must lie in front of every inlier camera and the largest angle
// between two inlier rays must reach `min_angle_deg`. The depth in view j
// is the z coordinate of X* in camera j.
//
// Both methods skip pairs whose rays meet at less than `min_angle_deg`
// (their depth is unconstrained) and points behind a camera.
// The thesis method's RANSAC draws hypotheses from a generator seeded with
// `seed`, or enumerates all pairs when there are at most
// `ransac_iterations` of them, so a result depends only on its inputs.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/camera/camera_model.h"
#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

enum class TriangulationMethod { kThesis, kStrong };
const char* TriangulationMethodName(TriangulationMethod method);
StatusOr<TriangulationMethod> ParseTriangulationMethod(const std::string& name);

struct TriangulationOptions {
  TriangulationMethod method = TriangulationMethod::kStrong;
  // Smallest angle between two rays that constrains a depth, degrees.
  double min_angle_deg = 1.0;
  // kStrong: largest reprojection error of an inlier observation, pixels.
  double max_reprojection_px = 2.0;
  // kStrong: Gauss-Newton iterations per solve.
  int max_refine_iterations = 10;
  // kThesis: RANSAC tolerance on the Sampson (first-order geometric)
  // epipolar distance, pixels, and the number of hypotheses.
  double epipolar_tolerance_px = 2.0;
  int ransac_iterations = 50;

  // A known method, min_angle_deg in [0, 90), max_reprojection_px and
  // epipolar_tolerance_px > 0, max_refine_iterations >= 0, ransac_iterations
  // >= 1. The message names the field: "ransac_iterations must be >= 1, got 0".
  Status Validate() const;
};

// One observation: the pixel (distorted, as detected), its undistorted
// normalised ray (x, y, 1) and the pose of the observing camera.
struct TrackView {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();
  Pose camera_from_world = Pose::Identity();
};

enum class TriangulationStatus {
  kOk,
  kTooFewViews,     // fewer than two observations
  kNoBaseline,      // no pair of rays meets at min_angle_deg or more
  kNoConsensus,     // kThesis: no pair passes its own epipolar test
  kBehindCamera,    // kStrong: the point is behind an inlier camera
  kReprojection,    // kStrong: fewer than two observations within max_reprojection_px
  kSolverFailure,   // a degenerate linear system
  kInvalidOptions,  // TriangulationOptions::Validate failed (the result's message says why)
};
const char* TriangulationStatusName(TriangulationStatus status);

struct TriangulationResult {
  TriangulationStatus status = TriangulationStatus::kTooFewViews;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  std::vector<bool> inlier;           // per view
  std::vector<double> depth;          // per view: depth in that camera (m), NaN for outliers
  double mean_reprojection_px = 0.0;  // over inlier views, of point_in_world
  double max_angle_deg = 0.0;         // largest angle between two inlier rays
  std::string message;                // kInvalidOptions: the invalid field
  bool ok() const { return status == TriangulationStatus::kOk; }
};

// kInvalidOptions (with the message) when options.Validate() fails.
TriangulationResult TriangulateTrack(const CameraModel& camera, const std::vector<TrackView>& views,
                                     const TriangulationOptions& options, uint64_t seed);

// Linear (DLT) triangulation from two or more views in normalised
// coordinates; nullopt for a degenerate system (H&Z 12.2, homogeneous
// least-squares solution).
std::optional<Eigen::Vector3d> TriangulateDlt(const std::vector<TrackView>& views,
                                              const std::vector<int>& subset);

// Sampson distance (pixels, with the mean focal length `focal_px`) of the
// ray pair under the essential matrix of the known relative pose.
double SampsonDistancePx(const TrackView& a, const TrackView& b, double focal_px);

// Angle between the two viewing rays of a world point, radians.
double RayAngle(const Eigen::Vector3d& point_in_world, const TrackView& a, const TrackView& b);

}  // namespace vilc
