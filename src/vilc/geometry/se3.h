#pragma once

// Rigid motions SE(3) on Eigen::Isometry3d: exponential and logarithm of
// twists, composition helpers, interpolation, adjoint, pose distances.
// Twists are ordered [rho; phi] (translation part first), the order used for
// Jacobians throughout vilc (docs/method.md, "Notation").
//
// A pose named `a_from_b` maps coordinates in frame b to frame a.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vilc {

using Pose = Eigen::Isometry3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

Pose MakePose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);
// From a position and a rotation vector (the "tx,ty,tz,rx,ry,rz" of the CLI).
Pose PoseFromPositionRotationVector(const Eigen::Vector3d& position,
                                    const Eigen::Vector3d& rotation_vector);
Pose PoseFromVector(const Vector6d& position_rotation_vector);
// [position; rotation vector] of a pose.
Vector6d PoseToVector(const Pose& pose);

// exp([rho; phi]) = [Exp(phi), J_l(phi) rho; 0, 1] (M6).
Pose ExpSE3(const Vector6d& twist);
// Inverse of ExpSE3 for rotation angles below pi (M7).
Vector6d LogSE3(const Pose& pose);

// Adjoint for [v; w] twists: Ad(T) [v; w] = [R v + t x (R w); R w].
Matrix6d Adjoint(const Pose& pose);

// Interpolation at s in [0, 1] (s outside extrapolates):
// position linearly and rotation by slerp (M8) - what a robot controller does
// for a linear move.
Pose InterpolatePose(const Pose& a, const Pose& b, double s);
// Along the SE(3) geodesic a * exp(s * log(a^-1 b)) (M9): constant-twist screw motion.
Pose InterpolateGeodesic(const Pose& a, const Pose& b, double s);

// Distance between two poses: |t_a - t_b| and the angle of R_a R_b^T.
struct PoseDistance {
  double position = 0.0;  // m
  double rotation = 0.0;  // rad
};
PoseDistance Distance(const Pose& a, const Pose& b);

// True when the linear part is a rotation and every entry is finite.
bool IsValidPose(const Pose& pose, double tolerance = 1e-9);

}  // namespace vilc
