#include "vilc/odometry/residuals.h"

#include <array>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "vilc/geometry/so3.h"

namespace vilc::odometry_internal {
namespace {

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

MlBatchCost::MlBatchCost(const Eigen::Matrix3d& camera_matrix,
                         std::vector<ReprojectionTerm> reprojection,
                         std::vector<SampsonTerm> sampson, const ceres::LossFunction* loss)
    : k_(camera_matrix),
      kinv_(camera_matrix.inverse()),
      reprojection_(std::move(reprojection)),
      loss_(loss) {
  sampson_reference_.reserve(sampson.size());
  sampson_current_.reserve(sampson.size());
  sampson_sigma_.reserve(sampson.size());
  for (const SampsonTerm& term : sampson) {
    const Eigen::Vector3d reference(term.reference_pixel.x(), term.reference_pixel.y(), 1.0);
    const Eigen::Vector3d current(term.current_pixel.x(), term.current_pixel.y(), 1.0);
    sampson_reference_.push_back(kinv_ * reference);
    sampson_current_.push_back(kinv_ * current);
    sampson_sigma_.push_back(term.sigma);
  }
  set_num_residuals(static_cast<int>(2 * reprojection_.size() + sampson_sigma_.size()));
  mutable_parameter_block_sizes()->assign({3, 3});
}

namespace {

// Writes one term's rows: the residual and its Jacobian w.r.t. [t; delta] (d_tangent),
// after the per-term loss (see MlBatchCost), with d/d theta = d/d delta * J_l(theta).
template <int N>
void WriteTerm(const ceres::LossFunction* loss, const Eigen::Matrix<double, N, 1>& r,
               const Eigen::Matrix<double, N, 6>* d_tangent, const Eigen::Matrix3d& left_jacobian,
               int row, double* residuals, double** jacobians) {
  using RowMatrixN3 = Eigen::Matrix<double, N, 3, Eigen::RowMajor>;
  double g = 1.0;
  double dg = 0.0;
  if (loss != nullptr) {
    const double s = r.squaredNorm();
    double rho[3];
    loss->Evaluate(s, rho);
    if (s > 0.0) {
      g = std::sqrt(rho[0] / s);
      dg = (rho[1] * s - rho[0]) / (2.0 * s * s * g);
    } else {
      g = std::sqrt(rho[1]);  // rho(s) / s -> rho'(0)
    }
  }
  Eigen::Map<Eigen::Matrix<double, N, 1>>{residuals + row} = g * r;
  if (d_tangent == nullptr) {
    return;
  }
  Eigen::Matrix<double, N, 6> d = *d_tangent;
  if (loss != nullptr) {
    d = g * d + (2.0 * dg) * r * (r.transpose() * d);
  }
  if (jacobians[0] != nullptr) {
    Eigen::Map<RowMatrixN3>{jacobians[0] + 3 * row} = d.template leftCols<3>();
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<RowMatrixN3>{jacobians[1] + 3 * row} =
        d.template rightCols<3>() * left_jacobian;
  }
}

}  // namespace

// Reprojection: r = L (K pi(q) - u) with q = R p + t; dr/dq from the pinhole, dq/dt = I
// and dq/d delta = -[R p]x.
// Sampson: r = e / (sigma sqrt(d)), e = b^T E a, d = |P E a|^2 + |P E^T b|^2 with E = [t]x R,
// a = K^-1 x_ref, b = K^-1 x_cur and P the first two rows of K^-T. Every parameter
// moves E linearly: dE/dt_k = [e_k]x R, dE/d delta_k = [t]x [e_k]x R.
bool MlBatchCost::Evaluate(double const* const* parameters, double* residuals,
                           double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> t(parameters[0]);
  const Eigen::Map<const Eigen::Vector3d> theta(parameters[1]);
  const Eigen::Matrix3d rotation = ExpSO3(theta);
  const bool want_jacobians =
      jacobians != nullptr && (jacobians[0] != nullptr || jacobians[1] != nullptr);
  const Eigen::Matrix3d left_jacobian =
      want_jacobians ? LeftJacobianSO3(theta) : Eigen::Matrix3d::Identity();
  const ceres::LossFunction* loss = apply_loss_ ? loss_ : nullptr;
  int row = 0;
  Eigen::Matrix<double, 2, 6> d_reprojection;
  for (const ReprojectionTerm& term : reprojection_) {
    const Eigen::Vector3d rp = rotation * term.point;
    const Eigen::Vector3d q = rp + t;
    if (!(q.z() > 0.0)) {
      return false;  // behind the camera: Ceres rejects the step
    }
    const double inv_z = 1.0 / q.z();
    const double x = q.x() * inv_z;
    const double y = q.y() * inv_z;
    const Eigen::Vector2d error(k_(0, 0) * x + k_(0, 1) * y + k_(0, 2) - term.pixel.x(),
                                k_(1, 1) * y + k_(1, 2) - term.pixel.y());
    const Eigen::Vector2d r = term.sqrt_information * error;
    if (want_jacobians) {
      Eigen::Matrix<double, 2, 3> d_xy;
      d_xy << inv_z, 0.0, -x * inv_z, 0.0, inv_z, -y * inv_z;
      Eigen::Matrix<double, 2, 3> d_pixel;
      d_pixel.row(0) = k_(0, 0) * d_xy.row(0) + k_(0, 1) * d_xy.row(1);
      d_pixel.row(1) = k_(1, 1) * d_xy.row(1);
      const Eigen::Matrix<double, 2, 3> d_q = term.sqrt_information * d_pixel;
      d_reprojection.leftCols<3>() = d_q;
      d_reprojection.rightCols<3>() = -d_q * Hat(rp);
    }
    WriteTerm<2>(loss, r, want_jacobians ? &d_reprojection : nullptr, left_jacobian, row,
                 residuals, jacobians);
    row += 2;
  }
  if (sampson_sigma_.empty()) {
    return true;
  }
  const Eigen::Matrix3d e_matrix = Hat(t) * rotation;
  const Eigen::Matrix<double, 2, 3> p = kinv_.transpose().topRows<2>();
  std::array<Eigen::Matrix3d, 6> de_matrix;
  if (want_jacobians) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Matrix3d unit_hat = Hat(Eigen::Vector3d::Unit(k));
      de_matrix[k] = unit_hat * rotation;
      de_matrix[k + 3] = Hat(t) * unit_hat * rotation;
    }
  }
  Eigen::Matrix<double, 1, 6> grad;
  for (size_t i = 0; i < sampson_sigma_.size(); ++i) {
    const Eigen::Vector3d& a = sampson_reference_[i];
    const Eigen::Vector3d& b = sampson_current_[i];
    const double sigma = sampson_sigma_[i];
    const Eigen::Vector3d l = e_matrix * a;
    const Eigen::Vector3d m = e_matrix.transpose() * b;
    const Eigen::Vector2d pl = p * l;
    const Eigen::Vector2d pm = p * m;
    const double e = b.dot(l);
    const double d = pl.squaredNorm() + pm.squaredNorm();
    const bool degenerate = !(d > 1e-300);
    const double sqrt_d = degenerate ? 1.0 : std::sqrt(d);
    const Eigen::Matrix<double, 1, 1> r(degenerate ? 0.0 : e / (sqrt_d * sigma));
    if (want_jacobians) {
      grad.setZero();
      if (!degenerate) {
        for (int k = 0; k < 6; ++k) {
          const Eigen::Vector3d da = de_matrix[k] * a;
          const double de = b.dot(da);
          const double dd = 2.0 * pl.dot(p * da) + 2.0 * pm.dot(p * (de_matrix[k].transpose() * b));
          grad[k] = (de / sqrt_d - 0.5 * e * dd / (d * sqrt_d)) / sigma;
        }
      }
    }
    WriteTerm<1>(loss, r, want_jacobians ? &grad : nullptr, left_jacobian, row, residuals,
                 jacobians);
    row += 1;
  }
  return true;
}

}  // namespace vilc::odometry_internal
