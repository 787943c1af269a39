#include "vilc/sim/synthetic.h"

#include <cmath>

namespace vilc {

SyntheticFeatures MakeSyntheticFeatures(const CameraModel& camera,
                                        const Pose& current_from_reference,
                                        const SyntheticOptions& options,
                                        DeterministicRandom* random) {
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
