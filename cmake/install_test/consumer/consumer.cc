// Links vilc::odometry from an installed vilc and recovers a known camera
// motion from exact correspondences with depth (thesis eq. 3.6): the motion
// the solver returns must be the one the pixels were made with. Exit code 0
// when it is, and when the package's configuration directory is there.

#include <cstdio>
#include <filesystem>

#include <Eigen/Core>

#include "vilc/geometry/se3.h"
#include "vilc/odometry/pose_solver.h"

namespace {

// Noise-free data: the solve stops at Ceres' tolerances (thesis Table 3.3),
// far below these.
constexpr double kPositionTolerance = 1e-7;  // m
constexpr double kRotationTolerance = 1e-7;  // rad

}  // namespace

int main() {
  Eigen::Matrix3d camera_matrix;
  camera_matrix << 800.0, 0.0, 320.0, 0.0, 800.0, 240.0, 0.0, 0.0, 1.0;
  const vilc::Pose current_from_reference = vilc::PoseFromPositionRotationVector(
      Eigen::Vector3d(0.010, -0.020, 0.005), Eigen::Vector3d(0.02, -0.01, 0.03));

  // A 5x5 grid of points at 1.5-1.7 m in front of the reference camera, and
  // their pixels in the current camera: u = K (R p + t) / z.
  vilc::Correspondences matches;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      const Eigen::Vector3d point(-0.4 + 0.2 * i, -0.3 + 0.15 * j, 1.5 + 0.1 * ((i + j) % 3));
      const Eigen::Vector3d pixel = camera_matrix * (current_from_reference * point);
      matches.with_depth.push_back({point, pixel.hnormalized()});
    }
  }

  const vilc::PoseEstimate estimate =
      vilc::SolvePose(camera_matrix, matches, vilc::Pose::Identity(), vilc::SolverOptions{});
  const vilc::PoseDistance error =
      vilc::Distance(estimate.current_from_reference, current_from_reference);
  std::printf("status %s, %d iterations, position error %.3g m, rotation error %.3g rad\n",
              vilc::OdometryStatusName(estimate.status), estimate.iterations, error.position,
              error.rotation);
  const bool configs = std::filesystem::is_directory(VILC_INSTALLED_CONFIG_DIR "/scenarios");
  std::printf("configurations in %s: %s\n", VILC_INSTALLED_CONFIG_DIR, configs ? "yes" : "no");
  const bool recovered =
      estimate.ok() && error.position < kPositionTolerance && error.rotation < kRotationTolerance;
  return recovered && configs ? 0 : 1;
}
