#include "vilc/metrics/trajectory_error.h"

#include <cmath>

#include "vilc/geometry/so3.h"

namespace vilc {

StatusOr<TrajectoryError> ComputeTrajectoryError(
    const std::vector<Pose>& truth, const std::vector<Pose>& estimate,
    const std::vector<Eigen::Vector3d>& true_velocity,
    const std::vector<Eigen::Vector3d>& estimated_velocity) {
  if (truth.empty() || truth.size() != estimate.size()) {
    return InvalidArgument(
        "trajectory error needs equally many (>= 1) true and estimated poses, "
        "got {} and {}",
        truth.size(), estimate.size());
  }
  const bool with_velocity = !true_velocity.empty() || !estimated_velocity.empty();
  if (with_velocity &&
      (true_velocity.size() != truth.size() || estimated_velocity.size() != truth.size())) {
    return InvalidArgument("velocities must be given for all {} waypoints or for none",
                           truth.size());
  }
  TrajectoryError error;
  double position_sq = 0.0;
  double rotation_sq = 0.0;
  double velocity_sq = 0.0;
  double difference_sq = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const Eigen::Matrix3d delta_R =
        truth[i].linear() * estimate[i].linear().transpose();  // eq. 2.36
    const Eigen::Vector3d dp =
        truth[i].translation() - delta_R * estimate[i].translation();  // eq. 2.37
    const double angle = RotationAngle(delta_R);
    error.position_errors.push_back(dp.norm());
    error.rotation_errors.push_back(angle);
    position_sq += dp.squaredNorm();
    rotation_sq += angle * angle;
    difference_sq += (truth[i].translation() - estimate[i].translation()).squaredNorm();
    if (with_velocity) {
      velocity_sq +=
          (true_velocity[i] - delta_R * estimated_velocity[i]).squaredNorm();  // eq. 2.38
    }
  }
  const double n = static_cast<double>(truth.size());
  error.ate_position = std::sqrt(position_sq / n);
  error.ate_rotation = std::sqrt(rotation_sq / n);
  error.ate_velocity = std::sqrt(velocity_sq / n);
  error.rms_position_difference = std::sqrt(difference_sq / n);
  return error;
}

}  // namespace vilc
