#include "vilc/sim/synthetic.h"

#include <cmath>

namespace vilc {

Status SyntheticOptions::Validate() const {
  if (num_points < 0) {
    return InvalidArgument("num_points must be >= 0, got {}", num_points);
  }
  if (!box_min.allFinite() || !box_max.allFinite() || !(box_min.array() <= box_max.array()).all()) {
    return InvalidArgument("box_min and box_max must be finite with box_min <= box_max");
  }
  if (!(depth_ratio >= 0.0 && depth_ratio <= 1.0)) {
    return InvalidArgument("depth_ratio must be in [0, 1], got {}", depth_ratio);
  }
  if (!(pixel_sigma >= 0.0) || !std::isfinite(pixel_sigma)) {
    return InvalidArgument("pixel_sigma must be finite and >= 0, got {}", pixel_sigma);
  }
  return Status::Ok();
}

SyntheticFeatures MakeSyntheticFeatures(const CameraModel& camera,
                                        const Pose& current_from_reference,
                                        const SyntheticOptions& options,
                                        DeterministicRandom* random) {
  const Status valid = options.Validate();
  VILC_CHECK(valid.ok(), "invalid synthetic options: {}", valid.message());
  const CameraModel pinhole = camera.Undistorted();
  const Eigen::Matrix3d kinv = pinhole.CameraMatrix().inverse();
  struct Visible {
    Eigen::Vector3d point;
    Eigen::Vector2d reference;
    Eigen::Vector2d current;
  };
  std::vector<Visible> visible;
  for (int i = 0; i < options.num_points; ++i) {
    Eigen::Vector3d point;
    for (int k = 0; k < 3; ++k) {
      point[k] = random->Uniform(options.box_min[k], options.box_max[k]);
    }
    Eigen::Vector2d noise_ref(random->Normal(), random->Normal());
    Eigen::Vector2d noise_cur(random->Normal(), random->Normal());
    const std::optional<Eigen::Vector2d> reference = pinhole.Project(point);
    const std::optional<Eigen::Vector2d> current = pinhole.Project(current_from_reference * point);
    if (!reference || !current) {
      continue;
    }
    const Eigen::Vector2d u_ref = *reference + options.pixel_sigma * noise_ref;
    const Eigen::Vector2d u_cur = *current + options.pixel_sigma * noise_cur;
    if (!pinhole.InImage(u_ref) || !pinhole.InImage(u_cur)) {
      continue;
    }
    visible.push_back({point, u_ref, u_cur});
  }
  SyntheticFeatures out;
  out.projected = static_cast<int>(visible.size());
  const auto with_depth =
      static_cast<size_t>(std::lround(options.depth_ratio * static_cast<double>(visible.size())));
  for (size_t i = 0; i < visible.size(); ++i) {
    const Visible& v = visible[i];
    if (i < with_depth) {
      const Eigen::Vector3d ray = kinv * Eigen::Vector3d(v.reference.x(), v.reference.y(), 1.0);
      out.matches.with_depth.push_back({v.point.z() * ray / ray.z(), v.current});
      out.truth.push_back({v.point, true});
    }
  }
  for (size_t i = with_depth; i < visible.size(); ++i) {
    out.matches.without_depth.push_back({visible[i].reference, visible[i].current});
    out.truth.push_back({visible[i].point, false});
  }
  return out;
}

}  // namespace vilc
