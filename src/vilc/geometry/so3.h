#pragma once

// Rotations SO(3) on Eigen: the exponential and logarithm maps between
// rotation vectors (axis * angle, radians) and rotation matrices, quaternion
// conversions and the left Jacobian. Equations (M1)-(M5) in docs/method.md.
//
// Every function that takes a rotation matrix assumes R^T R = I, det R = 1
// (use IsRotationMatrix / NearestRotation at boundaries where that is not known).

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vilc {

// Below this angle (rad) the closed forms of exp/log/Jacobians are replaced
// by their Taylor series; the truncation error there is below 1e-24.
inline constexpr double kSmallAngle = 1e-4;
// Above this angle the logarithm reads the axis from the symmetric part of R,
// because sin(theta) -> 0 makes the skew part useless near pi.
inline constexpr double kNearPiAngle = 3.0;  // rad (about 172 degrees)

// [w]x: the skew-symmetric matrix with Hat(w) * v = w.cross(v).
Eigen::Matrix3d Hat(const Eigen::Vector3d& w);
// Inverse of Hat on the skew part: Vee(Hat(w)) = w.
Eigen::Vector3d Vee(const Eigen::Matrix3d& skew);

// Rodrigues' formula (M2): R = I + sin(t)/t [w] + (1 - cos(t))/t^2 [w]^2.
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& rotation_vector);
// The rotation vector of R with angle in [0, pi] (M3). At exactly pi both
// signs are valid; one of them is returned.
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& rotation);

// The angle of R in [0, pi], computed with atan2 (accurate at 0 and at pi).
double RotationAngle(const Eigen::Matrix3d& rotation);

// Quaternions (unit, Hamilton convention, as Eigen). Conversions normalise.
Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& rotation_vector);
Eigen::Vector3d RotationVectorFromQuaternion(const Eigen::Quaterniond& q);
Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& rotation);
Eigen::Matrix3d MatrixFromQuaternion(const Eigen::Quaterniond& q);

// Left Jacobian of SO(3) (M4): J(w) = sum_k [w]^k / (k+1)!, and its inverse.
// ExpSO3(w + d) ~= ExpSO3(J(w) d) * ExpSO3(w) for small d.
Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& rotation_vector);
Eigen::Matrix3d LeftJacobianInverseSO3(const Eigen::Vector3d& rotation_vector);

// True when R is orthonormal with det +1 within `tolerance` (Frobenius norm
// of R^T R - I, and |det R - 1|).
bool IsRotationMatrix(const Eigen::Matrix3d& rotation, double tolerance = 1e-9);
// The rotation closest to M in the Frobenius norm (SVD, det fixed to +1).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& matrix);

}  // namespace vilc
