#include "vilc/odometry/map_reference.h"

#include <cmath>
#include <limits>

namespace vilc {

StatusOr<ReferenceView> ReferenceViewFromMap(const FeatureMap& map, int index) {
  if (index < 0 || index >= static_cast<int>(map.images.size())) {
    return InvalidArgument("the map has {} reference images, not an image {}", map.images.size(),
                           index);
  }
  const ReferenceImage& image = map.images[static_cast<size_t>(index)];
  if (!image.usable) {
    return InvalidArgument("reference image {} ('{}') has no features in the map", index,
                           image.name);
  }
  ReferenceView view;
  view.features = image.features;
  const Eigen::Matrix3d k = map.camera.Undistorted().CameraMatrix();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i < image.features.keypoints.size(); ++i) {
    Eigen::Vector3d point = Eigen::Vector3d::Constant(nan);
    Eigen::Vector2d undistorted = Eigen::Vector2d::Constant(nan);
    const StatusOr<Eigen::Vector3d> ray = map.camera.Unproject(image.features.keypoints[i].pixel);
    if (ray.ok()) {
      undistorted = (k * *ray).head<2>();
      const float depth = i < image.depth.size() ? image.depth[i] : kNoDepth;
      if (depth != kNoDepth && std::isfinite(depth) && depth > 0.0F) {
        point = static_cast<double>(depth) * *ray;
        ++view.with_depth;
      }
    }
    view.points.push_back(point);
    view.undistorted_pixels.push_back(undistorted);
  }
  return view;
}

}  // namespace vilc
