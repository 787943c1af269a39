#include "vilc/mapping/bundle_adjustment.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "vilc/mapping/feature_map.h"

namespace vilc {
namespace {

// The solver stops when the cost changes by less than this share, or the step by less than
// this share of the parameters.
constexpr double kFunctionTolerance = 1e-9;
constexpr double kParameterTolerance = 1e-10;
// A point at a depth below this (m) counts as behind the camera: the step is rejected.
constexpr double kMinDepth = 1e-6;

// Reprojection residual of one observation in pixels / sigma: the point X
// in world, the camera's camera_from_world as quaternion q (Eigen order x,
// y, z, w) and translation t, the undistorted normalised ray of the keypoint.
struct ReprojectionResidual {
  Eigen::Vector2d ray;
  double fx_over_sigma;
  double fy_over_sigma;

  template <typename T>
  bool operator()(const T* q, const T* t, const T* x, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(q);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> translation(t);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> point(x);
    const Eigen::Matrix<T, 3, 1> p = rotation * point + translation;
    if (p.z() < T(kMinDepth)) {
      return false;  // behind the camera: Ceres rejects the step
    }
    residual[0] = T(fx_over_sigma) * (p.x() / p.z() - T(ray.x()));
    residual[1] = T(fy_over_sigma) * (p.y() / p.z() - T(ray.y()));
    return true;
  }
};

// Prior on one camera: the rotation log(R0^T R) / sigma_r and the centre
// (c - c0) / sigma_c, with c = -R^T t (camera_from_world = (R, t)).
struct PosePriorResidual {
  Eigen::Quaterniond prior_rotation;  // R0 (camera_from_world)
  Eigen::Vector3d prior_centre;       // c0 (world)
  double inv_rotation_sigma;
  double inv_position_sigma;

  template <typename T>
  bool operator()(const T* q, const T* t, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(q);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> translation(t);
    const Eigen::Quaternion<T> delta = prior_rotation.conjugate().cast<T>() * rotation;
    const T wxyz[4] = {delta.w(), delta.x(), delta.y(), delta.z()};
    T angle_axis[3];
    ceres::QuaternionToAngleAxis(wxyz, angle_axis);
    const Eigen::Matrix<T, 3, 1> centre = -(rotation.conjugate() * translation);
    for (int k = 0; k < 3; ++k) {
      residual[k] = T(inv_rotation_sigma) * angle_axis[k];
      residual[3 + k] = T(inv_position_sigma) * (centre[k] - T(prior_centre[k]));
    }
    return true;
  }
};

struct CameraBlock {
  Eigen::Quaterniond rotation;  // camera_from_world
  Eigen::Vector3d translation;
};

struct ObservationRef {
  int track = 0;
  int index = 0;  // into track.observations
  Eigen::Vector2d ray;
};

double ReprojectionPx(const CameraModel& camera, const CameraBlock& c, const Eigen::Vector3d& x,
                      const Eigen::Vector2d& ray) {
  const Eigen::Vector3d p = c.rotation * x + c.translation;
  if (!(p.z() > 0.0)) {
    return std::numeric_limits<double>::infinity();
  }
  return std::hypot(camera.fx * (p.x() / p.z() - ray.x()), camera.fy * (p.y() / p.z() - ray.y()));
}

std::vector<ObservationRef> CollectObservations(const FeatureMap& map) {
  std::vector<ObservationRef> out;
  const Eigen::Matrix3d k_inverse = map.camera.CameraMatrix().inverse();
  for (int t = 0; t < static_cast<int>(map.tracks.size()); ++t) {
    const Track& track = map.tracks[t];
    if (!track.triangulated) {
      continue;
    }
    for (int k = 0; k < static_cast<int>(track.observations.size()); ++k) {
      const Observation& o = track.observations[k];
      if (!track.inlier[k] || !map.images[o.image].usable) {
        continue;
      }
      const Eigen::Vector2d pixel = map.images[o.image].features.keypoints[o.keypoint].pixel;
      // The triangulation's ray (feature_map.cc MakeGeometry): the pinhole
      // ray where the undistortion fails far outside the calibrated field.
      StatusOr<Eigen::Vector3d> ray = map.camera.Unproject(pixel);
      const Eigen::Vector3d pinhole = k_inverse * Eigen::Vector3d(pixel.x(), pixel.y(), 1.0);
      const Eigen::Vector2d normalised =
          ray.ok() ? Eigen::Vector2d(ray->head<2>()) : Eigen::Vector2d(pinhole.head<2>());
      out.push_back({t, k, normalised});
    }
  }
  return out;
}

double RmsPx(const FeatureMap& map, const std::vector<CameraBlock>& cameras,
             const std::vector<Eigen::Vector3d>& points, const std::vector<ObservationRef>& refs) {
  // Over the observations in front of their camera.
  double sum = 0.0;
  int count = 0;
  for (const ObservationRef& r : refs) {
    const int image = map.tracks[r.track].observations[r.index].image;
    const double e = ReprojectionPx(map.camera, cameras[image], points[r.track], r.ray);
    if (std::isfinite(e)) {
      sum += e * e;
      ++count;
    }
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

// Writes the refined poses, points and depths back; observations above the
// reprojection limit lose their depth and their inlier flag.
int WriteBack(const BundleAdjustmentOptions& options, const std::vector<CameraBlock>& cameras,
              const std::vector<Eigen::Vector3d>& points, const std::vector<ObservationRef>& refs,
              FeatureMap* map, BundleAdjustmentReport* report) {
  for (size_t i = 0; i < map->images.size(); ++i) {
    if (!map->images[i].usable) {
      continue;
    }
    Pose camera_from_world = Pose::Identity();
    camera_from_world.linear() = cameras[i].rotation.normalized().toRotationMatrix();
    camera_from_world.translation() = cameras[i].translation;
    const Pose refined = camera_from_world.inverse();
    const Pose& before = map->images[i].world_from_camera;
    report->largest_position_change = std::max(
        report->largest_position_change, (refined.translation() - before.translation()).norm());
    report->largest_rotation_change =
        std::max(report->largest_rotation_change,
                 Eigen::AngleAxisd(before.linear().transpose() * refined.linear()).angle());
    map->images[i].world_from_camera = refined;
  }
  std::vector<double> error_sum(map->tracks.size(), 0.0);
  std::vector<int> error_count(map->tracks.size(), 0);
  int removed = 0;
  for (const ObservationRef& r : refs) {
    Track& track = map->tracks[r.track];
    track.point_in_world = points[r.track];
    const Observation& o = track.observations[r.index];
    const CameraBlock& c = cameras[o.image];
    const double e = ReprojectionPx(map->camera, c, points[r.track], r.ray);
    if (!(e <= options.max_reprojection_px)) {
      track.inlier[r.index] = false;
      map->images[o.image].depth[o.keypoint] = kNoDepth;
      ++removed;
      continue;
    }
    const double z = (c.rotation * points[r.track] + c.translation).z();
    map->images[o.image].depth[o.keypoint] = static_cast<float>(z);
    error_sum[r.track] += e;
    ++error_count[r.track];
  }
  for (size_t t = 0; t < map->tracks.size(); ++t) {
    Track& track = map->tracks[t];
    if (!track.triangulated) {
      continue;
    }
    if (error_count[t] < 2) {
      // Fewer than two consistent observations: no longer a triangulated point.
      track.triangulated = false;
      for (size_t k = 0; k < track.observations.size(); ++k) {
        const Observation& o = track.observations[k];
        removed += map->images[o.image].depth[o.keypoint] != kNoDepth ? 1 : 0;
        map->images[o.image].depth[o.keypoint] = kNoDepth;
        track.inlier[k] = false;
      }
      continue;
    }
    track.mean_reprojection_px = error_sum[t] / error_count[t];
  }
  return removed;
}

// The parameter blocks at the map's state: every image's camera_from_world and every
// track's point.
void InitialBlocks(const FeatureMap& map, std::vector<CameraBlock>* cameras,
                   std::vector<Eigen::Vector3d>* points) {
  cameras->resize(map.images.size());
  for (size_t i = 0; i < map.images.size(); ++i) {
    const Pose camera_from_world = map.images[i].world_from_camera.inverse();
    (*cameras)[i] = {Eigen::Quaterniond(camera_from_world.linear()).normalized(),
                     camera_from_world.translation()};
  }
  points->resize(map.tracks.size());
  for (size_t t = 0; t < map.tracks.size(); ++t) {
    (*points)[t] = map.tracks[t].point_in_world;
  }
}

// The problem of bundle_adjustment.h: a Huber-robust reprojection residual per observation
// (over pixel_sigma), and the prior on the pose of every observed camera, which also puts
// its rotation on the quaternion manifold. Counts the cameras and points in `report`.
void AddResiduals(const BundleAdjustmentOptions& options, const FeatureMap& map,
                  const std::vector<ObservationRef>& refs, std::vector<CameraBlock>* cameras,
                  std::vector<Eigen::Vector3d>* points, ceres::Problem* problem,
                  BundleAdjustmentReport* report) {
  ceres::HuberLoss* loss = new ceres::HuberLoss(options.huber_sigmas);  // owned by the problem
  const double inv_sigma = 1.0 / options.pixel_sigma;
  std::vector<bool> observed(map.images.size(), false);
  std::vector<bool> point_used(map.tracks.size(), false);
  for (const ObservationRef& r : refs) {
    const int image = map.tracks[r.track].observations[r.index].image;
    auto* cost = new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 4, 3, 3>(
        new ReprojectionResidual{r.ray, map.camera.fx * inv_sigma, map.camera.fy * inv_sigma});
    problem->AddResidualBlock(cost, loss, (*cameras)[image].rotation.coeffs().data(),
                              (*cameras)[image].translation.data(), (*points)[r.track].data());
    observed[image] = true;
    point_used[r.track] = true;
  }
  for (size_t i = 0; i < map.images.size(); ++i) {
    if (!observed[i]) {
      continue;
    }
    CameraBlock& camera = (*cameras)[i];
    auto* prior = new ceres::AutoDiffCostFunction<PosePriorResidual, 6, 4, 3>(new PosePriorResidual{
        camera.rotation, map.images[i].world_from_camera.translation(),
        1.0 / options.prior_rotation_sigma, 1.0 / options.prior_position_sigma});
    problem->AddResidualBlock(prior, nullptr, camera.rotation.coeffs().data(),
                              camera.translation.data());
    problem->SetManifold(camera.rotation.coeffs().data(), new ceres::EigenQuaternionManifold);
    ++report->cameras;
  }
  report->points = static_cast<int>(std::count(point_used.begin(), point_used.end(), true));
  report->observations = static_cast<int>(refs.size());
}

ceres::Solver::Options AdjustmentSolverOptions(const BundleAdjustmentOptions& options) {
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_SCHUR;
  solver_options.num_threads = 1;  // deterministic
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = kFunctionTolerance;
  solver_options.parameter_tolerance = kParameterTolerance;
  return solver_options;
}

}  // namespace

Status BundleAdjustmentOptions::Validate() const {
  for (const auto& [field, value] :
       {std::pair{"pixel_sigma", pixel_sigma}, std::pair{"huber_sigmas", huber_sigmas},
        std::pair{"prior_position_sigma", prior_position_sigma},
        std::pair{"prior_rotation_sigma", prior_rotation_sigma},
        std::pair{"max_reprojection_px", max_reprojection_px}}) {
    if (!(value > 0.0)) {
      return InvalidArgument("{} must be > 0, got {}", field, value);
    }
    if (!std::isfinite(value)) {
      return InvalidArgument("{} must be finite, got {}", field, value);
    }
  }
  if (max_iterations < 1) {
    return InvalidArgument("max_iterations must be >= 1, got {}", max_iterations);
  }
  return Status::Ok();
}

Status AdjustFeatureMap(const BundleAdjustmentOptions& options, FeatureMap* map,
                        BundleAdjustmentReport* report) {
  VILC_CHECK(map != nullptr, "AdjustFeatureMap needs a map");
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  BundleAdjustmentReport local;
  BundleAdjustmentReport& out = report != nullptr ? *report : local;
  out = BundleAdjustmentReport{};
  const std::vector<ObservationRef> refs = CollectObservations(*map);
  if (refs.empty()) {
    return Status(StatusCode::kFailedPrecondition, "bundle adjustment: no triangulated point");
  }
  std::vector<CameraBlock> cameras;
  std::vector<Eigen::Vector3d> points;
  InitialBlocks(*map, &cameras, &points);
  out.initial_rms_px = RmsPx(*map, cameras, points, refs);

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  AddResiduals(options, *map, refs, &cameras, &points, &problem, &out);
  ceres::Solver::Summary summary;
  ceres::Solve(AdjustmentSolverOptions(options), &problem, &summary);
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;  // without iteration 0
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  if (!summary.IsSolutionUsable()) {
    out.message = summary.message;
    return Status(StatusCode::kFailedPrecondition,
                  fmt::format("bundle adjustment failed: {}", summary.message));
  }
  out.final_rms_px = RmsPx(*map, cameras, points, refs);
  out.depths_removed = WriteBack(options, cameras, points, refs, map, &out);
  out.ran = true;
  out.message = fmt::format(
      "{} cameras, {} points, {} observations: {:.3f} -> {:.3f} px RMS in {} "
      "iterations",
      out.cameras, out.points, out.observations, out.initial_rms_px, out.final_rms_px,
      out.iterations);
  return Status::Ok();
}

}  // namespace vilc
