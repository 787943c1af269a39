#include "vilc/odometry/pose_covariance.h"

#include "vilc/geometry/so3.h"

namespace vilc {

Matrix6d RotationVectorCovariance(const Matrix6d& left_perturbation_covariance,
                                  const Eigen::Vector3d& rotation_vector) {
  Matrix6d a = Matrix6d::Identity();
  a.bottomRightCorner<3, 3>() = LeftJacobianInverseSO3(rotation_vector);
  const Matrix6d sigma = a * left_perturbation_covariance * a.transpose();
  // Symmetric to the last bit, as a covariance is read back from files.
  return 0.5 * (sigma + sigma.transpose());
}

}  // namespace vilc
