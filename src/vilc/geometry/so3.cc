#include "vilc/geometry/so3.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace vilc {
namespace {

// sin(t) and 1 - cos(t) split off from the skew and symmetric parts of R:
// R - R^T = 2 sin(t) [a], trace(R) = 1 + 2 cos(t).
double SinFromSkew(const Eigen::Vector3d& skew_vee) { return 0.5 * skew_vee.norm(); }
double CosFromTrace(const Eigen::Matrix3d& r) {
  return std::clamp(0.5 * (r.trace() - 1.0), -1.0, 1.0);
}

// Near pi: (R + R^T)/2 = cos(t) I + (1 - cos(t)) a a^T, so a a^T is read from
// the symmetric part; the column with the largest diagonal is best conditioned.
Eigen::Vector3d AxisFromSymmetricPart(const Eigen::Matrix3d& r, double cos_angle) {
  const Eigen::Matrix3d aat =
      (0.5 * (r + r.transpose()) - cos_angle * Eigen::Matrix3d::Identity()) / (1.0 - cos_angle);
  Eigen::Index k = 0;
  aat.diagonal().maxCoeff(&k);
  return aat.col(k).normalized();
}

}  // namespace

Eigen::Matrix3d Hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return m;
}

Eigen::Vector3d Vee(const Eigen::Matrix3d& skew) { return {skew(2, 1), skew(0, 2), skew(1, 0)}; }

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& rotation_vector) {
  const double theta2 = rotation_vector.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Eigen::Matrix3d w = Hat(rotation_vector);
  double a = 0.0;  // sin(t)/t
  double b = 0.0;  // (1 - cos(t))/t^2
  if (theta < kSmallAngle) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  return Eigen::Matrix3d::Identity() + a * w + b * w * w;
}

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& rotation) {
  const Eigen::Vector3d skew_vee = Vee(rotation - rotation.transpose());
  const double s = SinFromSkew(skew_vee);
  const double c = CosFromTrace(rotation);
  const double theta = std::atan2(s, c);
  if (theta < kSmallAngle) {
    // t / sin(t) = 1 + t^2/6 + 7 t^4/360 + O(t^6).
    const double theta2 = theta * theta;
    return 0.5 * (1.0 + theta2 / 6.0 + 7.0 * theta2 * theta2 / 360.0) * skew_vee;
  }
  if (theta > kNearPiAngle) {
    Eigen::Vector3d axis = AxisFromSymmetricPart(rotation, c);
    // The symmetric part fixes the axis up to sign; the skew part (sin(t) a)
    // still has the right sign as long as t < pi.
    if (axis.dot(skew_vee) < 0.0) {
      axis = -axis;
    }
    return theta * axis;
  }
  return (0.5 * theta / s) * skew_vee;
}

double RotationAngle(const Eigen::Matrix3d& rotation) {
  return std::atan2(SinFromSkew(Vee(rotation - rotation.transpose())), CosFromTrace(rotation));
}

Eigen::Quaterniond QuaternionFromRotationVector(const Eigen::Vector3d& rotation_vector) {
  const double theta = rotation_vector.norm();
  // q = [cos(t/2), sin(t/2) a]; sin(t/2)/t -> 1/2 - t^2/48 near zero.
  const double half_sinc =
      theta < kSmallAngle ? 0.5 - theta * theta / 48.0 : std::sin(0.5 * theta) / theta;
  const Eigen::Vector3d xyz = half_sinc * rotation_vector;
  return {std::cos(0.5 * theta), xyz.x(), xyz.y(), xyz.z()};
}

Eigen::Vector3d RotationVectorFromQuaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) {
    q.coeffs() = -q.coeffs();  // same rotation, angle in [0, pi]
  }
  const double xyz_norm = q.vec().norm();
  const double theta = 2.0 * std::atan2(xyz_norm, q.w());
  if (xyz_norm < 0.5 * kSmallAngle) {
    // t / sin(t/2) ~= 2 (1 + t^2/24) with t ~= 2 |xyz| / w.
    return 2.0 * (1.0 + theta * theta / 24.0) / q.w() * q.vec();
  }
  return (theta / xyz_norm) * q.vec();
}

Eigen::Quaterniond QuaternionFromMatrix(const Eigen::Matrix3d& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0.0) {
    q.coeffs() = -q.coeffs();
  }
  return q;
}

Eigen::Matrix3d MatrixFromQuaternion(const Eigen::Quaterniond& q) {
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d LeftJacobianSO3(const Eigen::Vector3d& rotation_vector) {
  const double theta2 = rotation_vector.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Eigen::Matrix3d w = Hat(rotation_vector);
  double b = 0.0;  // (1 - cos t)/t^2
  double c = 0.0;  // (t - sin t)/t^3
  if (theta < kSmallAngle) {
    b = 0.5 - theta2 / 24.0;
    c = 1.0 / 6.0 - theta2 / 120.0;
  } else {
    b = (1.0 - std::cos(theta)) / theta2;
    c = (theta - std::sin(theta)) / (theta2 * theta);
  }
  return Eigen::Matrix3d::Identity() + b * w + c * w * w;
}

Eigen::Matrix3d LeftJacobianInverseSO3(const Eigen::Vector3d& rotation_vector) {
  const double theta2 = rotation_vector.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Eigen::Matrix3d w = Hat(rotation_vector);
  // J^-1 = I - [w]/2 + (1/t^2 - (1 + cos t)/(2 t sin t)) [w]^2, with
  // (1 + cos t)/sin t = cot(t/2), which stays finite at t = pi.
  double d = 0.0;
  if (theta < kSmallAngle) {
    d = 1.0 / 12.0 + theta2 / 720.0;
  } else {
    d = 1.0 / theta2 - 1.0 / (2.0 * theta * std::tan(0.5 * theta));
  }
  return Eigen::Matrix3d::Identity() - 0.5 * w + d * w * w;
}

bool IsRotationMatrix(const Eigen::Matrix3d& rotation, double tolerance) {
  if (!rotation.allFinite()) {
    return false;
  }
  const double orthogonality =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm();
  return orthogonality <= tolerance && std::abs(rotation.determinant() - 1.0) <= tolerance;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& matrix) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(matrix, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace vilc
