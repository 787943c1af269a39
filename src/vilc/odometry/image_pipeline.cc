#include "vilc/odometry/image_pipeline.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace vilc {
namespace {

Status CheckImage(const CameraModel& camera, const cv::Mat& image, const char* name) {
  if (image.empty()) {
    return InvalidArgument("the {} image is empty", name);
  }
  if (image.cols != camera.width || image.rows != camera.height) {
    return InvalidArgument("the {} image is {}x{}, the camera {}x{}", name, image.cols, image.rows,
                           camera.width, camera.height);
  }
  return Status::Ok();
}

double DepthAt(const cv::Mat& depth, double depth_scale, int u, int v) {
  if (depth.type() == CV_16UC1) {
    return depth_scale * depth.at<uint16_t>(v, u);
  }
  return depth.at<float>(v, u);
}

}  // namespace

Status PairOptions::Validate() const {
  if (Status s = estimator.Validate(); !s.ok()) {
    return InvalidArgument("estimator.{}", s.message());
  }
  if (Status s = sift.Validate(); !s.ok()) {
    return InvalidArgument("sift.{}", s.message());
  }
  if (Status s = match.Validate(); !s.ok()) {
    return InvalidArgument("match.{}", s.message());
  }
  return Status::Ok();
}

StatusOr<ReferenceView> MakeReferenceView(const CameraModel& camera, const cv::Mat& image,
                                          const cv::Mat& depth, double depth_scale,
                                          const SiftOptions& sift) {
  if (Status s = sift.Validate(); !s.ok()) {
    return InvalidArgument("sift.{}", s.message());
  }
  if (Status s = camera.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = CheckImage(camera, image, "reference"); !s.ok()) {
    return s;
  }
  if (!depth.empty()) {
    if (depth.cols != image.cols || depth.rows != image.rows) {
      return InvalidArgument("the depth image is {}x{}, the reference image {}x{}", depth.cols,
                             depth.rows, image.cols, image.rows);
    }
    if (depth.type() != CV_16UC1 && depth.type() != CV_32FC1) {
      return InvalidArgument(
          "the depth image must be 16-bit (with a depth scale) or 32-bit float metres");
    }
    if (depth.type() == CV_16UC1 && !(depth_scale > 0.0 && std::isfinite(depth_scale))) {
      return InvalidArgument("the depth scale must be positive (got {})", depth_scale);
    }
  }
  StatusOr<ImageFeatures> features = ExtractSift(image, sift);
  if (!features.ok()) {
    return features.status();
  }
  ReferenceView view;
  view.features = std::move(features).value();
  const Eigen::Matrix3d k = camera.Undistorted().CameraMatrix();
  int invalid_depth = 0;
  int undistortion_failures = 0;
  for (const Keypoint& kp : view.features.keypoints) {
    Eigen::Vector3d point = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    Eigen::Vector2d undistorted = point.head<2>();
    const StatusOr<Eigen::Vector3d> ray = camera.Unproject(kp.pixel);
    if (ray.ok()) {
      undistorted = (k * *ray).head<2>();
      if (!depth.empty()) {
        const int u = std::clamp(static_cast<int>(std::lround(kp.pixel.x())), 0, depth.cols - 1);
        const int v = std::clamp(static_cast<int>(std::lround(kp.pixel.y())), 0, depth.rows - 1);
        const double z = DepthAt(depth, depth_scale, u, v);
        if (std::isfinite(z) && z > 0.0) {
          point = z * *ray;
          ++view.with_depth;
        } else if (!std::isfinite(z) || z < 0.0) {
          ++invalid_depth;
        }
      }
    } else {
      ++undistortion_failures;
    }
    view.points.push_back(point);
    view.undistorted_pixels.push_back(undistorted);
  }
  if (invalid_depth > 0) {
    view.warnings.push_back(fmt::format(
        "{} keypoints have a NaN, infinite or negative depth; they are used without depth",
        invalid_depth));
  }
  if (undistortion_failures > 0) {
    view.warnings.push_back(fmt::format("{} keypoints could not be undistorted and are not used",
                                        undistortion_failures));
  }
  return view;
}

Correspondences MakeCorrespondences(const CameraModel& camera, const ReferenceView& reference,
                                    const ImageFeatures& current,
                                    const std::vector<FeatureMatch>& matches) {
  const Eigen::Matrix3d k = camera.Undistorted().CameraMatrix();
  Correspondences out;
  for (const FeatureMatch& m : matches) {
    const StatusOr<Eigen::Vector3d> ray =
        camera.Unproject(current.keypoints[static_cast<size_t>(m.query)].pixel);
    const auto train = static_cast<size_t>(m.train);
    if (!ray.ok() || !reference.undistorted_pixels[train].allFinite()) {
      continue;
    }
    const Eigen::Vector2d current_pixel = (k * *ray).head<2>();
    if (reference.points[train].allFinite()) {
      out.with_depth.push_back({reference.points[train], current_pixel});
    } else {
      out.without_depth.push_back({reference.undistorted_pixels[train], current_pixel});
    }
  }
  return out;
}

PairResult EstimatePair(const CameraModel& camera, const ReferenceView& reference,
                        const cv::Mat& current_image, const PairOptions& options) {
  PairResult result;
  result.reference_features = reference.features.size();
  result.estimate.status = OdometryStatus::kInvalidInput;
  if (Status s = options.Validate(); !s.ok()) {
    result.estimate.message = s.message();
    return result;
  }
  if (Status s = CheckImage(camera, current_image, "current"); !s.ok()) {
    result.estimate.message = s.message();
    return result;
  }
  StatusOr<ImageFeatures> current = ExtractSift(current_image, options.sift);
  if (!current.ok()) {
    result.estimate.message = current.status().message();
    return result;
  }
  result.current_features = current->size();
  if (current->empty() || reference.features.empty()) {
    result.estimate.status = OdometryStatus::kTooFewMatches;
    result.estimate.message = fmt::format("no features to match ({} reference, {} current)",
                                          result.reference_features, result.current_features);
    return result;
  }
  StatusOr<std::vector<FeatureMatch>> matches =
      MatchFeatures(current->descriptors, reference.features.descriptors, options.match);
  if (!matches.ok()) {
    result.estimate.message = matches.status().message();
    return result;
  }
  result.matches = static_cast<int>(matches->size());
  const Correspondences correspondences =
      MakeCorrespondences(camera, reference, *current, *matches);
  result.estimate =
      EstimatePose(camera.Undistorted().CameraMatrix(), correspondences, options.estimator);
  return result;
}

}  // namespace vilc
