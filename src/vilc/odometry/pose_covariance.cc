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

CameraDeviation DeviationFromEstimate(const PoseEstimate& estimate, int matches) {
  CameraDeviation d;
  d.status = estimate.fallback ? DeviationStatus::kFallback
             : estimate.ok()   ? DeviationStatus::kOk
                               : DeviationStatus::kFailed;
  d.odometry_status = estimate.status;
  d.matches = matches;
  d.inliers = estimate.depth_inliers + estimate.bearing_inliers;
  if (d.usable()) {
    d.current_from_reference = estimate.current_from_reference;
    // The solver's [t; delta] becomes the [t; theta] of everything after
    // the odometry.
    d.covariance = RotationVectorCovariance(estimate.covariance,
                                            LogSO3(estimate.current_from_reference.rotation()));
  }
  return d;
}

}  // namespace vilc
