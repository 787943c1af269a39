#include "vilc/odometry/residuals.h"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "vilc/geometry/so3.h"

namespace vilc::odometry_internal {
namespace {

using RowMatrix23 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;
using RowMatrix13 = Eigen::Matrix<double, 1, 3, Eigen::RowMajor>;
using RowMatrix33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

}  // namespace

Eigen::Matrix<double, 2, 3> PinholeProjectionJacobian(const Eigen::Matrix3d& camera_matrix,
                                                      const Eigen::Vector3d& q) {
  const double inv_z = 1.0 / q.z();
  const double x = q.x() * inv_z;
  const double y = q.y() * inv_z;
  Eigen::Matrix<double, 2, 3> d_xy;
  d_xy << inv_z, 0.0, -x * inv_z, 0.0, inv_z, -y * inv_z;
  Eigen::Matrix<double, 2, 3> d;
  d.row(0) = camera_matrix(0, 0) * d_xy.row(0) + camera_matrix(0, 1) * d_xy.row(1);
  d.row(1) = camera_matrix(1, 1) * d_xy.row(1);
  return d;
}

Eigen::Matrix2d ReprojectionSqrtInformation(const Eigen::Matrix3d& camera_matrix,
                                            const Eigen::Isometry3d& current_from_reference,
                                            const Eigen::Vector3d& reference_point,
                                            double sigma_current, double sigma_reference) {
  const Eigen::Vector3d q = current_from_reference * reference_point;
  Eigen::Matrix2d covariance = (sigma_current * sigma_current + sigma_reference * sigma_reference) *
                               Eigen::Matrix2d::Identity();
  if (q.z() > 0.0) {
    const Eigen::Matrix<double, 3, 2> d_point =
        reference_point.z() * camera_matrix.inverse().leftCols<2>();
    const Eigen::Matrix2d g =
        PinholeProjectionJacobian(camera_matrix, q) * current_from_reference.linear() * d_point;
    covariance = sigma_current * sigma_current * Eigen::Matrix2d::Identity() +
                 sigma_reference * sigma_reference * g * g.transpose();
  }
  const Eigen::Matrix2d lower = covariance.llt().matrixL();
  return lower.inverse();
}

bool RotationVectorManifold::Plus(const double* x, const double* delta,
                                  double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Vector3d> theta(x);
  const Eigen::Map<const Eigen::Vector3d> d(delta);
  Eigen::Map<Eigen::Vector3d>{x_plus_delta} = LogSO3(ExpSO3(d) * ExpSO3(theta));
  return true;
}

bool RotationVectorManifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<RowMatrix33>{jacobian} = LeftJacobianInverseSO3(Eigen::Map<const Eigen::Vector3d>(x));
  return true;
}

bool RotationVectorManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Eigen::Map<const Eigen::Vector3d> theta_y(y);
  const Eigen::Map<const Eigen::Vector3d> theta_x(x);
  Eigen::Map<Eigen::Vector3d>{y_minus_x} = LogSO3(ExpSO3(theta_y) * ExpSO3(theta_x).transpose());
  return true;
}

bool RotationVectorManifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<RowMatrix33>{jacobian} = LeftJacobianSO3(Eigen::Map<const Eigen::Vector3d>(x));
  return true;
}

// r = L (K pi(q) - u) with q = R p + t; dr/dq from the pinhole, dq/dt = I and
// dq/d delta = -[R p]x.
bool ReprojectionCost::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> t(parameters[0]);
  const Eigen::Map<const Eigen::Vector3d> theta(parameters[1]);
  const Eigen::Matrix3d rotation = ExpSO3(theta);
  const Eigen::Vector3d rp = rotation * point_;
  const Eigen::Vector3d q = rp + t;
  if (!(q.z() > 0.0)) {
    return false;  // behind the camera: Ceres rejects the step
  }
  const double inv_z = 1.0 / q.z();
  const double x = q.x() * inv_z;
  const double y = q.y() * inv_z;
  const Eigen::Vector2d error(k_(0, 0) * x + k_(0, 1) * y + k_(0, 2) - pixel_.x(),
                              k_(1, 1) * y + k_(1, 2) - pixel_.y());
  Eigen::Map<Eigen::Vector2d>{residuals} = sqrt_information_ * error;
  if (jacobians == nullptr) {
    return true;
  }
  RowMatrix23 d_xy;
  d_xy << inv_z, 0.0, -x * inv_z, 0.0, inv_z, -y * inv_z;
  RowMatrix23 d_pixel;
  d_pixel.row(0) = k_(0, 0) * d_xy.row(0) + k_(0, 1) * d_xy.row(1);
  d_pixel.row(1) = k_(1, 1) * d_xy.row(1);
  const RowMatrix23 d_q = sqrt_information_ * d_pixel;
  if (jacobians[0] != nullptr) {
    Eigen::Map<RowMatrix23>{jacobians[0]} = d_q;
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<RowMatrix23>{jacobians[1]} = -d_q * Hat(rp) * LeftJacobianSO3(theta);
  }
  return true;
}

// r = e / (sigma sqrt(d)), e = b^T E a, d = |P E a|^2 + |P E^T b|^2 with E = [t]x R,
// a = K^-1 x_ref, b = K^-1 x_cur and P the first two rows of K^-T. Every parameter
// moves E linearly: dE/dt_k = [e_k]x R, dE/d delta_k = [t]x [e_k]x R.
bool SampsonCost::Evaluate(double const* const* parameters, double* residuals,
                           double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> t(parameters[0]);
  const Eigen::Map<const Eigen::Vector3d> theta(parameters[1]);
  const Eigen::Matrix3d rotation = ExpSO3(theta);
  const Eigen::Matrix3d e_matrix = Hat(t) * rotation;
  const Eigen::Vector3d a = kinv_ * reference_;
  const Eigen::Vector3d b = kinv_ * current_;
  const Eigen::Matrix<double, 2, 3> p = kinv_.transpose().topRows<2>();
  const Eigen::Vector3d l = e_matrix * a;
  const Eigen::Vector3d m = e_matrix.transpose() * b;
  const Eigen::Vector2d pl = p * l;
  const Eigen::Vector2d pm = p * m;
  const double e = b.dot(l);
  const double d = pl.squaredNorm() + pm.squaredNorm();
  const bool degenerate = !(d > 1e-300);
  const double sqrt_d = degenerate ? 1.0 : std::sqrt(d);
  residuals[0] = degenerate ? 0.0 : e / (sqrt_d * sigma_);
  if (jacobians == nullptr) {
    return true;
  }
  Eigen::Matrix<double, 1, 6> grad = Eigen::Matrix<double, 1, 6>::Zero();
  if (!degenerate) {
    for (int k = 0; k < 6; ++k) {
      const Eigen::Matrix3d unit_hat = Hat(Eigen::Vector3d::Unit(k % 3));
      const Eigen::Matrix3d de_matrix = k < 3 ? Eigen::Matrix3d(unit_hat * rotation)
                                              : Eigen::Matrix3d(Hat(t) * unit_hat * rotation);
      const double de = b.dot(de_matrix * a);
      const double dd =
          2.0 * pl.dot(p * (de_matrix * a)) + 2.0 * pm.dot(p * (de_matrix.transpose() * b));
      grad[k] = (de / sqrt_d - 0.5 * e * dd / (d * sqrt_d)) / sigma_;
    }
  }
  if (jacobians[0] != nullptr) {
    Eigen::Map<RowMatrix13>{jacobians[0]} = grad.head<3>();
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<RowMatrix13>{jacobians[1]} = grad.tail<3>() * LeftJacobianSO3(theta);
  }
  return true;
}

}  // namespace vilc::odometry_internal
