#include "vilc/odometry/pair_files.h"

#include <filesystem>
#include <utility>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/so3.h"
#include "vilc/mapping/feature_map.h"
#include "vilc/odometry/map_reference.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

using Json = nlohmann::ordered_json;

StatusOr<cv::Mat> ReadImage(const std::string& path, int flags, const char* what) {
  if (!std::filesystem::exists(path)) {
    return NotFound("{} '{}' does not exist", what, path);
  }
  cv::Mat image = cv::imread(path, flags);
  if (image.empty()) {
    return IoError("cannot read {} '{}' as an image", what, path);
  }
  return image;
}

// The reference side: its camera and view.
struct Reference {
  CameraModel camera;
  ReferenceView view;
};

StatusOr<Reference> LoadMapReference(const PairFilesRequest& request) {
  if (request.waypoint < 0) {
    return InvalidArgument("--reference-map needs --waypoint N (the reference image's index)");
  }
  StatusOr<FeatureMap> map = LoadFeatureMap(request.reference_map + "/map.vmap");
  if (!map.ok()) {
    return map.status();
  }
  if (!request.camera.empty()) {
    StatusOr<CameraModel> camera = ReadCameraModel(request.camera);
    if (!camera.ok()) {
      return camera.status();
    }
    if (Status s = CheckMapCamera(map->camera, request.reference_map + "/map.vmap", *camera,
                                  "--camera " + request.camera);
        !s.ok()) {
      return s;
    }
  }
  StatusOr<ReferenceView> view = ReferenceViewFromMap(*map, request.waypoint);
  if (!view.ok()) {
    return view.status();
  }
  return Reference{map->camera, std::move(view).value()};
}

StatusOr<Reference> LoadImageReference(const PairFilesRequest& request) {
  if (request.camera.empty()) {
    return InvalidArgument("--reference needs --camera");
  }
  StatusOr<CameraModel> camera = ReadCameraModel(request.camera);
  if (!camera.ok()) {
    return camera.status();
  }
  StatusOr<cv::Mat> reference =
      ReadImage(request.reference, cv::IMREAD_GRAYSCALE, "reference image");
  if (!reference.ok()) {
    return reference.status();
  }
  cv::Mat depth;
  if (!request.reference_depth.empty()) {
    StatusOr<cv::Mat> d =
        ReadImage(request.reference_depth, cv::IMREAD_ANYDEPTH, "reference depth");
    if (!d.ok()) {
      return d.status();
    }
    depth = *d;
    if (depth.type() != CV_16UC1) {
      return InvalidArgument("the reference depth must be a 16-bit single-channel PNG");
    }
  }
  StatusOr<ReferenceView> view = MakeReferenceView(*camera, *reference, depth, request.depth_scale);
  if (!view.ok()) {
    return view.status();
  }
  return Reference{*camera, std::move(view).value()};
}

StatusOr<Reference> LoadReference(const PairFilesRequest& request) {
  if (request.reference.empty() == request.reference_map.empty()) {
    return InvalidArgument("give either --reference (with --reference-depth) or --reference-map");
  }
  return request.reference_map.empty() ? LoadImageReference(request) : LoadMapReference(request);
}

PairOptions MakePairOptions(const PairFilesRequest& request) {
  PairOptions options;
  options.estimator.solver.residuals =
      request.residuals == "demo" ? ResidualForm::kDemo : ResidualForm::kMl;
  options.estimator.solver.pixel_sigma = request.sigma;
  options.estimator.solver.reference_pixel_sigma = request.sigma;
  options.estimator.ransac = !request.no_ransac;
  return options;
}

// The result as PairResultJson prints it.
Json PairJson(const PairResult& result) {
  const PoseEstimate& e = result.estimate;
  const Eigen::Vector3d r = LogSO3(e.current_from_reference.linear());
  const Eigen::Vector3d t = e.current_from_reference.translation();
  Json covariance = Json::array();
  for (int i = 0; i < 6; ++i) {
    Json row = Json::array();
    for (int j = 0; j < 6; ++j) {
      row.push_back(e.covariance(i, j));
    }
    covariance.push_back(row);
  }
  return {{"status", OdometryStatusName(e.status)},
          {"message", e.message},
          {"rotation_vector", {r.x(), r.y(), r.z()}},
          {"translation", {t.x(), t.y(), t.z()}},
          {"inliers", e.depth_inliers + e.bearing_inliers},
          {"inliers_with_depth", e.depth_inliers},
          {"inliers_without_depth", e.bearing_inliers},
          {"matches", result.matches},
          {"matches_with_depth", e.depth_matches},
          {"reference_features", result.reference_features},
          {"current_features", result.current_features},
          {"covariance", covariance},
          {"covariance_order", "tx ty tz rx ry rz (rotation as a left perturbation)"},
          {"rms_error_px", e.rms_error_px},
          {"median_error_px", e.median_error_px},
          {"iterations", e.iterations}};
}

}  // namespace

StatusOr<PairResult> EstimatePairFromFiles(const PairFilesRequest& request,
                                           std::vector<std::string>* warnings) {
  if (request.residuals != "ml" && request.residuals != "demo") {
    return InvalidArgument("--residuals must be demo or ml, not '{}'", request.residuals);
  }
  if (!(request.sigma > 0.0)) {
    return InvalidArgument("--sigma must be positive");
  }
  StatusOr<Reference> ref = LoadReference(request);
  if (!ref.ok()) {
    return ref.status();
  }
  StatusOr<cv::Mat> current = ReadImage(request.current, cv::IMREAD_GRAYSCALE, "current image");
  if (!current.ok()) {
    return current.status();
  }
  warnings->insert(warnings->end(), ref->view.warnings.begin(), ref->view.warnings.end());
  PairResult result = EstimatePair(ref->camera, ref->view, *current, MakePairOptions(request));
  if (result.estimate.status == OdometryStatus::kInvalidInput) {
    return InvalidArgument("{}", result.estimate.message);
  }
  // An estimate called ok is printed only when all of it is a number.
  if (result.estimate.ok()) {
    if (Status s = CheckJsonFinite(PairJson(result), "the estimate"); !s.ok()) {
      return s;
    }
  }
  return result;
}

std::string PairResultJson(const PairResult& result, int indent) {
  return PairJson(result).dump(indent);
}

}  // namespace vilc
