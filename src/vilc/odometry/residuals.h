#pragma once

// Residuals of the odometry problem (docs/method.md 5.2-5.3) as Ceres cost functions,
// and the SO(3) manifold of the rotation parameter.
//
// Parameter blocks: t (3) and theta (3, rotation vector, R = Exp(theta)). theta is
// updated on the left, R <- Exp(delta) R (RotationVectorManifold), so that analytic
// Jacobians are taken w.r.t. delta:
//   d(R p)/d delta = -[R p]x,   and   d/d theta = d/d delta * J_l(theta)
// because Exp(theta + d) = Exp(J_l(theta) d) Exp(theta) (so3.h).

#include <vector>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vilc::odometry_internal {

// A Sampson denominator |F x_ref|_2^2 + |F^T x_cur|_2^2 (the first two entries) below this
// is zero: the match is on the epipole or t = 0, and its distance is taken as 0.
inline constexpr double kSampsonDenominatorFloor = 1e-300;

// Rotation vectors with left updates: Plus(theta, delta) = Log(Exp(delta) Exp(theta)).
class RotationVectorManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  // d Plus / d delta at delta = 0: J_l(theta)^-1.
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  // d Minus(y, x) / dy at y = x: J_l(theta).
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// q = R p + t with R = Exp(theta), the transform every depth residual starts from.
template <typename T>
void TransformPoint(const T* t, const T* theta, const Eigen::Vector3d& point, T* q) {
  const T p[3] = {T(point.x()), T(point.y()), T(point.z())};
  ceres::AngleAxisRotatePoint(theta, p, q);
  for (int k = 0; k < 3; ++k) {
    q[k] += t[k];
  }
}

// ---- thesis form (templated, differentiated by ceres::AutoDiffCostFunction) ----

// Thesis eqs. 3.8-3.9 (M28): with q = R p + t and the observed ray (x, y, 1),
//   e1 = q1 - x q3,  e2 = q2 - y q3  (normalised units times depth).
struct DemoDepthResidual {
  Eigen::Vector3d point;       // reference-camera coordinates
  Eigen::Vector2d normalized;  // current ray (x, y)
  double scale = 1.0;          // residuals are divided by it (1 in the thesis)
  template <typename T>
  bool operator()(const T* t, const T* theta, T* residual) const {
    T q[3];
    TransformPoint(t, theta, point, q);
    residual[0] = (q[0] - T(normalized.x()) * q[2]) / T(scale);
    residual[1] = (q[1] - T(normalized.y()) * q[2]) / T(scale);
    return true;
  }
};

// Thesis eq. 3.11 (M30): e3 = (t x p_cur)^T R p_ref, homogeneous in t.
struct DemoEpipolarResidual {
  Eigen::Vector3d reference_ray;  // (x, y, 1)
  Eigen::Vector3d current_ray;    // (x, y, 1)
  template <typename T>
  bool operator()(const T* t, const T* theta, T* residual) const {
    const T a[3] = {T(reference_ray.x()), T(reference_ray.y()), T(1.0)};
    T ra[3];
    ceres::AngleAxisRotatePoint(theta, a, ra);
    const T b[3] = {T(current_ray.x()), T(current_ray.y()), T(1.0)};
    T txb[3];
    ceres::CrossProduct(t, b, txb);
    residual[0] = ceres::DotProduct(txb, ra);
    return true;
  }
};

// ---- maximum-likelihood form: templated references (autodiff, used in tests) ----

// M34 divided by sigma: (K pi(R p + t) - u) / sigma.
struct ReprojectionFunctor {
  Eigen::Matrix3d camera_matrix;
  Eigen::Vector3d point;
  Eigen::Vector2d pixel;
  double sigma = 1.0;
  template <typename T>
  bool operator()(const T* t, const T* theta, T* residual) const {
    T q[3];
    TransformPoint(t, theta, point, q);
    const T x = q[0] / q[2];
    const T y = q[1] / q[2];
    const Eigen::Matrix3d& k = camera_matrix;
    residual[0] = (T(k(0, 0)) * x + T(k(0, 1)) * y + T(k(0, 2)) - T(pixel.x())) / T(sigma);
    residual[1] = (T(k(1, 1)) * y + T(k(1, 2)) - T(pixel.y())) / T(sigma);
    return true;
  }
};

// M35 divided by sigma, with F = K^-T [t]x R K^-1.
struct SampsonFunctor {
  Eigen::Matrix3d camera_matrix_inverse;
  Eigen::Vector2d reference_pixel;
  Eigen::Vector2d current_pixel;
  double sigma = 1.0;
  template <typename T>
  bool operator()(const T* t, const T* theta, T* residual) const {
    using M3 = Eigen::Matrix<T, 3, 3>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    T r[9];
    ceres::AngleAxisToRotationMatrix(theta, r);  // column major
    const M3 rotation = Eigen::Map<const M3>(r);
    M3 skew;
    skew << T(0), -t[2], t[1], t[2], T(0), -t[0], -t[1], t[0], T(0);
    const M3 kinv = camera_matrix_inverse.cast<T>();
    const M3 f = kinv.transpose() * skew * rotation * kinv;
    const V3 xr(T(reference_pixel.x()), T(reference_pixel.y()), T(1));
    const V3 xc(T(current_pixel.x()), T(current_pixel.y()), T(1));
    const V3 fx = f * xr;
    const V3 ftx = f.transpose() * xc;
    const T e = xc.dot(fx);
    const T d = fx[0] * fx[0] + fx[1] * fx[1] + ftx[0] * ftx[0] + ftx[1] * ftx[1];
    residual[0] = e / (ceres::sqrt(d + T(kSampsonDenominatorFloor)) * T(sigma));
    return true;
  }
};

// ---- maximum-likelihood form: analytic Jacobians (used by the solver) ----

// d pi_K(q) / dq for the pinhole K = [fx s cx; 0 fy cy; 0 0 1].
Eigen::Matrix<double, 2, 3> PinholeProjectionJacobian(const Eigen::Matrix3d& camera_matrix,
                                                      const Eigen::Vector3d& q);

// L with L^T L = Sigma^-1 for the reprojection residual of a reference point that lies
// on a noisy reference ray at known depth: Sigma = sigma_cur^2 I + sigma_ref^2 G G^T,
// G = d pi_K(R z K^-1 [a; 1] + t) / da at the reference pixel a of the point.
Eigen::Matrix2d ReprojectionSqrtInformation(const Eigen::Matrix3d& camera_matrix,
                                            const Eigen::Isometry3d& current_from_reference,
                                            const Eigen::Vector3d& reference_point,
                                            double sigma_current, double sigma_reference);

// One M34 term: the reprojection residual L (K pi(R p + t) - u) of a point with depth.
struct ReprojectionTerm {
  Eigen::Vector3d point;  // reference-camera coordinates
  Eigen::Vector2d pixel;  // current image
  Eigen::Matrix2d sqrt_information;
};

// One M35 term: the Sampson distance of a match without depth, divided by sigma.
struct SampsonTerm {
  Eigen::Vector2d reference_pixel;
  Eigen::Vector2d current_pixel;
  double sigma = 1.0;
};

// All kMl residuals of a problem in one cost function with the blocks (t, theta): the
// reprojection terms (2 rows each) first, then the Sampson terms (1 row each). Exp(theta),
// J_l(theta) and, for M35, E = [t]x R and its six derivatives are computed once per
// evaluation rather than once per correspondence.
//
// The robust loss rho is applied per term, as a Ceres LossFunction on a block of its own
// would be: with s = |r|^2 of the term, the function returns
//   r' = g(s) r,   g = sqrt(rho(s) / s),   dr'/dx = g J + 2 g'(s) r r^T J,
// g' = (rho'(s) s - rho(s)) / (2 s^2 g). Then |r'|^2 = rho(s), so the cost is exactly
// sum rho(s_i) / 2, and J'^T r' = (g^2 + 2 g g' s) J^T r = rho'(s) J^T r is its exact
// gradient: the objective, its minimiser and the stopping tests are those of the
// per-term blocks. Only the Gauss-Newton approximation of the Hessian of terms in the
// robust part (rho'' != 0) differs from Ceres' corrector; for Huber inside the threshold
// (rho = s) r' = r and J' = J exactly. Without a loss (or with set_apply_loss(false),
// for the covariance) the plain residuals are returned.
//
// Output kTerms returns these rows. kSquareRoot (the solver's) returns 7 rows that carry
// the same least-squares problem for a 6-parameter solver: with H = J'^T J', g = J'^T r'
// and c = |r'|^2 summed over the terms, R = [R6; rest] and the Jacobian [U; 0] with
// U^T U = H, U^T R6 = g, |R|^2 = c. Then the cost, the gradient J^T r = g and the
// Gauss-Newton matrix J^T J = H, hence every LM step and stopping test, are those of the
// full rows, while Ceres' linear algebra works on 7 rows instead of thousands.
class MlBatchCost : public ceres::CostFunction {
 public:
  enum class Output { kTerms, kSquareRoot };
  // `loss` is not owned and may be null; it must outlive the cost.
  MlBatchCost(const Eigen::Matrix3d& camera_matrix, std::vector<ReprojectionTerm> reprojection,
              const std::vector<SampsonTerm>& sampson, const ceres::LossFunction* loss,
              Output output = Output::kTerms);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;
  void set_apply_loss(bool apply) { apply_loss_ = apply; }

 private:
  Eigen::Matrix3d k_;
  Eigen::Matrix3d kinv_;
  std::vector<ReprojectionTerm> reprojection_;
  // Sampson terms as the normalised rays a = K^-1 x_ref, b = K^-1 x_cur.
  std::vector<Eigen::Vector3d> sampson_reference_;
  std::vector<Eigen::Vector3d> sampson_current_;
  std::vector<double> sampson_sigma_;
  const ceres::LossFunction* loss_;
  Output output_;
  bool apply_loss_ = true;
};

}  // namespace vilc::odometry_internal
