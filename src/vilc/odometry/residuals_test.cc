#include "vilc/odometry/residuals.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "vilc/geometry/so3.h"
#include "vilc/odometry/pose_solver.h"
#include "vilc/sim/random.h"
#include "vilc/util/eigen_testing.h"

namespace vilc::odometry_internal {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Eigen::Matrix3d TestCameraMatrix() {
  Eigen::Matrix3d k;
  k << 1090.9, 0.7, 1023.5, 0.0, 1085.2, 543.5, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Vector3d RandomVector(DeterministicRandom* random, double scale) {
  return {random->Uniform(-scale, scale), random->Uniform(-scale, scale),
          random->Uniform(-scale, scale)};
}

// Residuals and row-major Jacobians of a cost function with blocks (t, theta).
struct Evaluation {
  Eigen::VectorXd residual;
  RowMatrix d_t;
  RowMatrix d_theta;
};

Evaluation Evaluate(const ceres::CostFunction& cost, const Eigen::Vector3d& t,
                    const Eigen::Vector3d& theta) {
  const int n = cost.num_residuals();
  Evaluation e{Eigen::VectorXd(n), RowMatrix(n, 3), RowMatrix(n, 3)};
  const double* parameters[2] = {t.data(), theta.data()};
  double* jacobians[2] = {e.d_t.data(), e.d_theta.data()};
  EXPECT_TRUE(cost.Evaluate(parameters, e.residual.data(), jacobians));
  return e;
}

void ExpectSameEvaluation(const Evaluation& analytic, const Evaluation& reference) {
  const double scale =
      1.0 + reference.d_t.cwiseAbs().maxCoeff() + reference.d_theta.cwiseAbs().maxCoeff();
  EXPECT_MATRIX_NEAR(analytic.residual, reference.residual,
                     1e-10 * (1.0 + reference.residual.norm()));
  EXPECT_MATRIX_NEAR(analytic.d_t, reference.d_t, 1e-9 * scale);
  EXPECT_MATRIX_NEAR(analytic.d_theta, reference.d_theta, 1e-9 * scale);
}

TEST(ReprojectionCost, AnalyticJacobianMatchesAutodiff) {
  DeterministicRandom random(7);
  const Eigen::Matrix3d k = TestCameraMatrix();
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d t = RandomVector(&random, 0.3);
    const Eigen::Vector3d theta = RandomVector(&random, 0.3);
    const Eigen::Vector3d point(random.Uniform(-2, 2), random.Uniform(-2, 2),
                                random.Uniform(3, 10));
    const Eigen::Vector2d pixel(random.Uniform(0, 2000), random.Uniform(0, 1000));
    const ReprojectionCost analytic(k, point, pixel, Eigen::Matrix2d::Identity() / 1.7);
    const ceres::AutoDiffCostFunction<ReprojectionFunctor, 2, 3, 3> reference(
        new ReprojectionFunctor{k, point, pixel, 1.7});
    ExpectSameEvaluation(Evaluate(analytic, t, theta), Evaluate(reference, t, theta));
  }
}

TEST(SampsonCost, AnalyticJacobianMatchesAutodiff) {
  DeterministicRandom random(8);
  const Eigen::Matrix3d k = TestCameraMatrix();
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d t = RandomVector(&random, 0.3);
    const Eigen::Vector3d theta = RandomVector(&random, 1.0);
    const Eigen::Vector2d ref(random.Uniform(0, 2000), random.Uniform(0, 1000));
    const Eigen::Vector2d cur(random.Uniform(0, 2000), random.Uniform(0, 1000));
    const SampsonCost analytic(k.inverse(), ref, cur, 0.8);
    const ceres::AutoDiffCostFunction<SampsonFunctor, 1, 3, 3> reference(
        new SampsonFunctor{k.inverse(), ref, cur, 0.8});
    ExpectSameEvaluation(Evaluate(analytic, t, theta), Evaluate(reference, t, theta));
  }
}

// OpenCV's cv::sampsonDistance is the square of M35.
TEST(SampsonCost, ValueMatchesOpenCv) {
  DeterministicRandom random(9);
  const Eigen::Matrix3d k = TestCameraMatrix();
  for (int trial = 0; trial < 20; ++trial) {
    const Pose pose = MakePose(ExpSO3(RandomVector(&random, 0.2)), RandomVector(&random, 0.5));
    const Eigen::Vector2d ref(random.Uniform(0, 2000), random.Uniform(0, 1000));
    const Eigen::Vector2d cur(random.Uniform(0, 2000), random.Uniform(0, 1000));
    const Eigen::Matrix3d f =
        k.inverse().transpose() * Hat(pose.translation()) * pose.linear() * k.inverse();
    cv::Mat f_cv;
    cv::eigen2cv(f, f_cv);
    const double expected =
        std::sqrt(cv::sampsonDistance(cv::Mat(cv::Vec3d(ref.x(), ref.y(), 1.0)),
                                      cv::Mat(cv::Vec3d(cur.x(), cur.y(), 1.0)), f_cv));
    EXPECT_NEAR(SampsonErrorPx(k, pose, {ref, cur}), expected, 1e-9 * (1.0 + expected));
    const SampsonCost cost(k.inverse(), ref, cur, 2.0);
    const Eigen::Vector3d t = pose.translation();
    const Eigen::Vector3d theta = LogSO3(pose.linear());
    EXPECT_NEAR(std::abs(Evaluate(cost, t, theta).residual[0]) * 2.0, expected,
                1e-9 * (1.0 + expected));
  }
}

// M28: e = z_pred (pi(R p + t) - x_obs), the normalised reprojection error times depth.
TEST(DemoDepthResidual, IsDepthTimesNormalisedReprojectionError) {
  const Eigen::Vector3d t(0.1, -0.05, 0.2);
  const Eigen::Vector3d theta(0.05, 0.1, -0.02);
  const Eigen::Vector3d p(0.4, -0.3, 5.0);
  const Eigen::Vector2d observed(0.11, -0.07);
  const Eigen::Vector3d q = ExpSO3(theta) * p + t;
  double residual[2];
  const DemoDepthResidual functor{p, observed, 1.0};
  ASSERT_TRUE(functor(t.data(), theta.data(), residual));
  EXPECT_NEAR(residual[0], q.z() * (q.x() / q.z() - observed.x()), 1e-14);
  EXPECT_NEAR(residual[1], q.z() * (q.y() / q.z() - observed.y()), 1e-14);
}

// M30: e3 = -x_cur^T [t]x R x_ref.
TEST(DemoEpipolarResidual, IsTheEpipolarConstraint) {
  const Eigen::Vector3d t(0.1, -0.05, 0.2);
  const Eigen::Vector3d theta(0.05, 0.1, -0.02);
  const Eigen::Vector3d a(0.1, 0.2, 1.0);
  const Eigen::Vector3d b(-0.3, 0.05, 1.0);
  double residual = 0.0;
  const DemoEpipolarResidual functor{a, b};
  ASSERT_TRUE(functor(t.data(), theta.data(), &residual));
  EXPECT_NEAR(residual, -b.dot(Hat(t) * ExpSO3(theta) * a), 1e-14);
}

TEST(RotationVectorManifold, PlusIsALeftUpdateAndJacobiansAreConsistent) {
  const RotationVectorManifold manifold;
  const Eigen::Vector3d theta(0.3, -0.8, 0.5);
  const Eigen::Vector3d delta(1e-3, 2e-3, -1e-3);
  Eigen::Vector3d plus;
  ASSERT_TRUE(manifold.Plus(theta.data(), delta.data(), plus.data()));
  EXPECT_MATRIX_NEAR(ExpSO3(plus), ExpSO3(delta) * ExpSO3(theta), 1e-14);
  Eigen::Vector3d back;
  ASSERT_TRUE(manifold.Minus(plus.data(), theta.data(), back.data()));
  EXPECT_MATRIX_NEAR(back, delta, 1e-14);
  // PlusJacobian by central differences.
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> jacobian;
  ASSERT_TRUE(manifold.PlusJacobian(theta.data(), jacobian.data()));
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(k);
    const Eigen::Vector3d md = -d;
    Eigen::Vector3d xp;
    Eigen::Vector3d xm;
    ASSERT_TRUE(manifold.Plus(theta.data(), d.data(), xp.data()));
    ASSERT_TRUE(manifold.Plus(theta.data(), md.data(), xm.data()));
    EXPECT_MATRIX_NEAR(jacobian.col(k), (xp - xm) / (2 * h), 1e-8);
  }
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> minus_jacobian;
  ASSERT_TRUE(manifold.MinusJacobian(theta.data(), minus_jacobian.data()));
  EXPECT_MATRIX_NEAR(minus_jacobian * jacobian, Eigen::Matrix3d::Identity(), 1e-12);
}

}  // namespace
}  // namespace vilc::odometry_internal
