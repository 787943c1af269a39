#include "vilc/odometry/residuals.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "vilc/geometry/so3.h"

namespace vilc::odometry_internal {
namespace {

using RowMatrix33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// kSquareRoot: eigenvalues of H below this share of the largest span no direction of
// the square root U (their rows stay zero).
constexpr double kSquareRootEigenvalueFloor = 1e-15;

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
  const double var_current = sigma_current * sigma_current;
  const double var_reference = sigma_reference * sigma_reference;
  Eigen::Matrix2d covariance = (var_current + var_reference) * Eigen::Matrix2d::Identity();
  if (q.z() > 0.0) {
    // d (z K^-1 [a; 1]) / da: the first two columns of K^-1 (upper triangular) times z.
    const Eigen::Matrix3d& k = camera_matrix;
    Eigen::Matrix<double, 3, 2> d_point;
    d_point << 1.0 / k(0, 0), -k(0, 1) / (k(0, 0) * k(1, 1)), 0.0, 1.0 / k(1, 1), 0.0, 0.0;
    d_point *= reference_point.z();
    const Eigen::Matrix2d g =
        PinholeProjectionJacobian(camera_matrix, q) * current_from_reference.linear() * d_point;
    covariance = var_current * Eigen::Matrix2d::Identity() + var_reference * g * g.transpose();
  }
  // Cholesky Sigma = L L^T of the 2x2 matrix and L^-1, in closed form.
  const double l00 = std::sqrt(covariance(0, 0));
  const double l10 = covariance(1, 0) / l00;
  const double l11 = std::sqrt(covariance(1, 1) - l10 * l10);
  Eigen::Matrix2d inverse;
  inverse << 1.0 / l00, 0.0, -l10 / (l00 * l11), 1.0 / l11;
  return inverse;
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
                         const std::vector<SampsonTerm>& sampson, const ceres::LossFunction* loss,
                         Output output)
    : k_(camera_matrix),
      kinv_(camera_matrix.inverse()),
      reprojection_(std::move(reprojection)),
      loss_(loss),
      output_(output) {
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
  set_num_residuals(output == Output::kSquareRoot
                        ? 7
                        : static_cast<int>(2 * reprojection_.size() + sampson_sigma_.size()));
  mutable_parameter_block_sizes()->assign({3, 3});
}

namespace {

using RowMatrix76 = Eigen::Matrix<double, 7, 6, Eigen::RowMajor>;

// Takes the terms one by one: applies the per-term loss (see MlBatchCost) and either
// writes the term's rows (kTerms) or accumulates H = J^T J, g = J^T r and |r|^2
// (kSquareRoot). Jacobians are w.r.t. [t; delta]; d/d theta = d/d delta * J_l(theta).
class TermSink {
 public:
  TermSink(MlBatchCost::Output output, const ceres::LossFunction* loss,
           const Eigen::Matrix3d& left_jacobian, double* residuals, double** jacobians,
           bool want_jacobians)
      : output_(output),
        loss_(loss),
        left_jacobian_(left_jacobian),
        residuals_(residuals),
        jacobians_(jacobians),
        want_jacobians_(want_jacobians) {}

  template <int N>
  void Add(const Eigen::Matrix<double, N, 1>& r, const Eigen::Matrix<double, N, 6>& d_tangent) {
    double g = 1.0;
    double dg = 0.0;
    bool scaled = false;
    if (loss_ != nullptr) {
      const double s = r.squaredNorm();
      double rho[3];
      loss_->Evaluate(s, rho);
      // rho(s) = s (e.g. Huber inside its threshold) leaves the term as it is.
      scaled = !(rho[0] == s && rho[1] == 1.0);
      if (scaled && s > 0.0) {
        g = std::sqrt(rho[0] / s);
        dg = (rho[1] * s - rho[0]) / (2.0 * s * s * g);
      } else if (scaled) {
        g = std::sqrt(rho[1]);  // rho(s) / s -> rho'(0)
      }
    }
    const Eigen::Matrix<double, N, 1> rs = scaled ? Eigen::Matrix<double, N, 1>(g * r) : r;
    Eigen::Matrix<double, N, 6> d;
    if (want_jacobians_) {
      d = scaled ? Eigen::Matrix<double, N, 6>(g * d_tangent +
                                               (2.0 * dg) * r * (r.transpose() * d_tangent))
                 : d_tangent;
    }
    if (output_ == MlBatchCost::Output::kSquareRoot) {
      squared_norm_ += rs.squaredNorm();
      if (want_jacobians_) {
        hessian_.noalias() += d.transpose() * d;
        gradient_.noalias() += d.transpose() * rs;
      }
      return;
    }
    using RowMatrixN3 = Eigen::Matrix<double, N, 3, Eigen::RowMajor>;
    Eigen::Map<Eigen::Matrix<double, N, 1>>{residuals_ + row_} = rs;
    if (want_jacobians_ && jacobians_[0] != nullptr) {
      Eigen::Map<RowMatrixN3>{jacobians_[0] + 3 * row_} = d.template leftCols<3>();
    }
    if (want_jacobians_ && jacobians_[1] != nullptr) {
      Eigen::Map<RowMatrixN3>{jacobians_[1] + 3 * row_} =
          d.template rightCols<3>() * left_jacobian_;
    }
    row_ += N;
  }

  // kSquareRoot: 7 residuals R = [R6; c] and the Jacobian [U; 0] with U^T U = H,
  // U^T R6 = g and |R6|^2 + c^2 = |r|^2, from the eigen-decomposition H = V L V^T
  // (U = L^1/2 V^T, R6 = L^-1/2 V^T g, zero on the null space, where g has no component:
  // H is singular e.g. along t for the homogeneous M35 on the sphere).
  void Finish() {
    if (output_ != MlBatchCost::Output::kSquareRoot) {
      return;
    }
    Eigen::Map<Eigen::Matrix<double, 7, 1>> out(residuals_);
    out.setZero();
    if (!want_jacobians_) {
      out[6] = std::sqrt(squared_norm_);  // only the norm counts without Jacobians
      return;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(hessian_);
    const Eigen::Matrix<double, 6, 1> lambda = eigen.eigenvalues().cwiseMax(0.0);
    const double floor = kSquareRootEigenvalueFloor * lambda.maxCoeff();
    Eigen::Matrix<double, 6, 6> root = Eigen::Matrix<double, 6, 6>::Zero();
    const Eigen::Matrix<double, 6, 1> projected = eigen.eigenvectors().transpose() * gradient_;
    double explained = 0.0;
    for (int i = 0; i < 6; ++i) {
      if (lambda[i] > floor) {
        const double sqrt_lambda = std::sqrt(lambda[i]);
        root.row(i) = sqrt_lambda * eigen.eigenvectors().col(i).transpose();
        out[i] = projected[i] / sqrt_lambda;
        explained += out[i] * out[i];
      }
    }
    out[6] = std::sqrt(std::max(0.0, squared_norm_ - explained));
    RowMatrix76 jacobian = RowMatrix76::Zero();
    jacobian.topRows<6>() = root;
    if (jacobians_[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 7, 3, Eigen::RowMajor>>{jacobians_[0]} =
          jacobian.leftCols<3>();
    }
    if (jacobians_[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 7, 3, Eigen::RowMajor>>{jacobians_[1]} =
          jacobian.rightCols<3>() * left_jacobian_;
    }
  }

 private:
  MlBatchCost::Output output_;
  const ceres::LossFunction* loss_;
  const Eigen::Matrix3d& left_jacobian_;
  double* residuals_;
  double** jacobians_;
  bool want_jacobians_;
  std::ptrdiff_t row_ = 0;
  double squared_norm_ = 0.0;
  Eigen::Matrix<double, 6, 6> hessian_ = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> gradient_ = Eigen::Matrix<double, 6, 1>::Zero();
};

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
  TermSink sink(output_, apply_loss_ ? loss_ : nullptr, left_jacobian, residuals, jacobians,
                want_jacobians);
  Eigen::Matrix<double, 2, 6> d_reprojection = Eigen::Matrix<double, 2, 6>::Zero();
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
    sink.Add<2>(r, d_reprojection);
  }
  if (sampson_sigma_.empty()) {
    sink.Finish();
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
  Eigen::Matrix<double, 1, 6> grad = Eigen::Matrix<double, 1, 6>::Zero();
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
    const bool degenerate = !(d > kSampsonDenominatorFloor);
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
    sink.Add<1>(r, grad);
  }
  sink.Finish();
  return true;
}

}  // namespace vilc::odometry_internal
