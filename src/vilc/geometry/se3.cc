#include "vilc/geometry/se3.h"

#include "vilc/geometry/so3.h"

namespace vilc {

Pose MakePose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  Pose pose = Pose::Identity();
  pose.linear() = rotation;
  pose.translation() = translation;
  return pose;
}

Pose PoseFromPositionRotationVector(const Eigen::Vector3d& position,
                                    const Eigen::Vector3d& rotation_vector) {
  return MakePose(ExpSO3(rotation_vector), position);
}

Pose PoseFromVector(const Vector6d& position_rotation_vector) {
  return PoseFromPositionRotationVector(position_rotation_vector.head<3>(),
                                        position_rotation_vector.tail<3>());
}

Vector6d PoseToVector(const Pose& pose) {
  Vector6d v;
  v << pose.translation(), LogSO3(pose.linear());
  return v;
}

Pose ExpSE3(const Vector6d& twist) {
  const Eigen::Vector3d phi = twist.tail<3>();
  return MakePose(ExpSO3(phi), LeftJacobianSO3(phi) * twist.head<3>());
}

Vector6d LogSE3(const Pose& pose) {
  const Eigen::Vector3d phi = LogSO3(pose.linear());
  Vector6d twist;
  twist << LeftJacobianInverseSO3(phi) * pose.translation(), phi;
  return twist;
}

Matrix6d Adjoint(const Pose& pose) {
  const Eigen::Matrix3d& r = pose.linear();
  Matrix6d ad = Matrix6d::Zero();
  ad.topLeftCorner<3, 3>() = r;
  ad.topRightCorner<3, 3>() = Hat(pose.translation()) * r;
  ad.bottomRightCorner<3, 3>() = r;
  return ad;
}

Pose InterpolatePose(const Pose& a, const Pose& b, double s) {
  const Eigen::Matrix3d& ra = a.linear();
  const Eigen::Matrix3d delta = ra.transpose() * b.linear();
  return MakePose(ra * ExpSO3(s * LogSO3(delta)),
                  (1.0 - s) * a.translation() + s * b.translation());
}

Pose InterpolateGeodesic(const Pose& a, const Pose& b, double s) {
  return a * ExpSE3(s * LogSE3(a.inverse() * b));
}

PoseDistance Distance(const Pose& a, const Pose& b) {
  return {(a.translation() - b.translation()).norm(),
          RotationAngle(a.linear() * b.linear().transpose())};
}

bool IsValidPose(const Pose& pose, double tolerance) {
  return pose.matrix().allFinite() && IsRotationMatrix(pose.linear(), tolerance) &&
         pose.matrix().row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1));
}

}  // namespace vilc
