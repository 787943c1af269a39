#include "vilc/odometry/crlb.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "vilc/geometry/so3.h"
#include "vilc/odometry/residuals.h"

namespace vilc {
namespace {

using odometry_internal::PinholeProjectionJacobian;

// Eigenvalues below this share of the largest are zero: in the pseudo-inverse of a
// nuisance block, and for the Fisher information (then singular).
constexpr double kRelativeEigenvalueFloor = 1e-12;

}  // namespace

Matrix6d PoseFisherInformation(const Eigen::Matrix3d& camera_matrix,
                               const Pose& current_from_reference,
                               const std::vector<CrlbFeature>& features, double sigma_current,
                               double sigma_reference) {
  const Eigen::Matrix3d& rotation = current_from_reference.linear();
  const Eigen::Matrix3d kinv = camera_matrix.inverse();
  const Eigen::Vector4d weights(
      1.0 / (sigma_reference * sigma_reference), 1.0 / (sigma_reference * sigma_reference),
      1.0 / (sigma_current * sigma_current), 1.0 / (sigma_current * sigma_current));
  Matrix6d information = Matrix6d::Zero();
  for (const CrlbFeature& f : features) {
    const Eigen::Vector3d rx = rotation * f.point;
    const Eigen::Vector3d q = rx + current_from_reference.translation();
    const Eigen::Matrix<double, 2, 3> d_cur = PinholeProjectionJacobian(camera_matrix, q);
    // Rows: u_ref (2), u_cur (2); columns: t (3), delta (3), nuisance (2 or 3).
    const int nuisance = f.has_depth ? 2 : 3;
    Eigen::Matrix<double, 4, Eigen::Dynamic> j =
        Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, 6 + nuisance);
    j.block<2, 3>(2, 0) = d_cur;
    j.block<2, 3>(2, 3) = -d_cur * Hat(rx);
    if (f.has_depth) {
      // X = z K^-1 [a; 1]: u_ref = a, and dX/da = z K^-1[:, 0:2].
      const Eigen::Matrix<double, 3, 2> d_point = f.point.z() * kinv.leftCols<2>();
      j.block<2, 2>(0, 6) = Eigen::Matrix2d::Identity();
      j.block<2, 2>(2, 6) = d_cur * rotation * d_point;
    } else {
      j.block<2, 3>(0, 6) = PinholeProjectionJacobian(camera_matrix, f.point);
      j.block<2, 3>(2, 6) = d_cur * rotation;
    }
    const Eigen::MatrixXd full = j.transpose() * weights.asDiagonal() * j;
    const Matrix6d a = full.topLeftCorner<6, 6>();
    const Eigen::MatrixXd b = full.topRightCorner(6, nuisance);
    const Eigen::MatrixXd c = full.bottomRightCorner(nuisance, nuisance);
    // C is singular along the ray of a depth-less point when t = 0 (no baseline: its
    // depth does not affect any pixel, and B vanishes along that direction too), so the
    // Schur complement uses the pseudo-inverse of C.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> c_eigen(c);
    const Eigen::VectorXd& values = c_eigen.eigenvalues();
    Eigen::VectorXd inverse_values = Eigen::VectorXd::Zero(values.size());
    for (int k = 0; k < values.size(); ++k) {
      if (values[k] > kRelativeEigenvalueFloor * values.maxCoeff()) {
        inverse_values[k] = 1.0 / values[k];
      }
    }
    const Eigen::MatrixXd c_pinv =
        c_eigen.eigenvectors() * inverse_values.asDiagonal() * c_eigen.eigenvectors().transpose();
    information += a - b * c_pinv * b.transpose();
  }
  return information;
}

StatusOr<Matrix6d> CramerRaoBound(const Eigen::Matrix3d& camera_matrix,
                                  const Pose& current_from_reference,
                                  const std::vector<CrlbFeature>& features, double sigma_current,
                                  double sigma_reference) {
  if (!(sigma_current > 0.0) || !(sigma_reference > 0.0)) {
    return InvalidArgument("pixel noise must be positive (got {}, {})", sigma_current,
                           sigma_reference);
  }
  const Matrix6d information = PoseFisherInformation(camera_matrix, current_from_reference,
                                                     features, sigma_current, sigma_reference);
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(0.5 *
                                                      (information + information.transpose()));
  const double largest = eigen.eigenvalues().maxCoeff();
  if (!(eigen.eigenvalues().minCoeff() > kRelativeEigenvalueFloor * largest)) {
    return Status(StatusCode::kFailedPrecondition,
                  "the Fisher information is singular: the pose is not observable from these "
                  "features (no depth fixes the scale of t, or too few features)");
  }
  return Matrix6d(information.inverse());
}

}  // namespace vilc
