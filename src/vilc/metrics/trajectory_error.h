#pragma once

// Absolute trajectory error between an estimated and a true trajectory given
// as poses at the same waypoints (thesis 2.7.2, eqs. 2.35-2.41):
//
//   dR_i = R_i R^_i^T,  dp_i = p_i - dR_i p^_i,  dv_i = v_i - dR_i v^_i
//   ATE_rot = sqrt(mean |angle(dR_i)|^2), ATE_pos = sqrt(mean |dp_i|^2),
//   ATE_vel = sqrt(mean |dv_i|^2)
//
// (R_i, p_i) is the true pose, (R^_i, p^_i) the estimate; dR_i and dp_i are
// the rotation and translation of T_i T^_i^-1, so dp_i depends on where the
// world origin is. The plain position difference |p_i - p^_i|, which does
// not, is reported too.

#include <vector>

#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

struct TrajectoryError {
  double ate_position = 0.0;             // m, eq. 2.40
  double ate_rotation = 0.0;             // rad, eq. 2.39
  double ate_velocity = 0.0;             // m/s, eq. 2.41 (0 without velocities)
  double rms_position_difference = 0.0;  // m, sqrt(mean |p_i - p^_i|^2)
  std::vector<double> position_errors;   // |dp_i| per waypoint
  std::vector<double> rotation_errors;   // angle(dR_i) per waypoint
};

// Velocities are optional (empty vectors); when given they must have the
// same length as the poses. Invalid input: different or zero lengths.
StatusOr<TrajectoryError> ComputeTrajectoryError(
    const std::vector<Pose>& truth, const std::vector<Pose>& estimate,
    const std::vector<Eigen::Vector3d>& true_velocity = {},
    const std::vector<Eigen::Vector3d>& estimated_velocity = {});

}  // namespace vilc
