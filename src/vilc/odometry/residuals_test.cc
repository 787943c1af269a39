#include "vilc/odometry/residuals.h"

#include <cmath>
#include <memory>
#include <vector>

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

// A batch of one term, without a loss.
MlBatchCost OneReprojection(const Eigen::Matrix3d& k, const ReprojectionTerm& term) {
  return MlBatchCost(k, {term}, {}, nullptr);
}
MlBatchCost OneSampson(const Eigen::Matrix3d& k, const SampsonTerm& term) {
  return MlBatchCost(k, {}, {term}, nullptr);
}

TEST(MlBatchCost, ReprojectionJacobianMatchesAutodiff) {
  DeterministicRandom random(7);
  const Eigen::Matrix3d k = TestCameraMatrix();
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d t = RandomVector(&random, 0.3);
    const Eigen::Vector3d theta = RandomVector(&random, 0.3);
    const Eigen::Vector3d point(random.Uniform(-2, 2), random.Uniform(-2, 2),
                                random.Uniform(3, 10));
    const Eigen::Vector2d pixel(random.Uniform(0, 2000), random.Uniform(0, 1000));
    const MlBatchCost analytic =
        OneReprojection(k, {point, pixel, Eigen::Matrix2d::Identity() / 1.7});
    const ceres::AutoDiffCostFunction<ReprojectionFunctor, 2, 3, 3> reference(
        new ReprojectionFunctor{k, point, pixel, 1.7});
    ExpectSameEvaluation(Evaluate(analytic, t, theta), Evaluate(reference, t, theta));
  }
}

TEST(MlBatchCost, SampsonJacobianMatchesAutodiff) {
  DeterministicRandom random(8);
  const Eigen::Matrix3d k = TestCameraMatrix();
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d t = RandomVector(&random, 0.3);
    const Eigen::Vector3d theta = RandomVector(&random, 1.0);
    const Eigen::Vector2d ref(random.Uniform(0, 2000), random.Uniform(0, 1000));
    const Eigen::Vector2d cur(random.Uniform(0, 2000), random.Uniform(0, 1000));
    const MlBatchCost analytic = OneSampson(k, {ref, cur, 0.8});
    const ceres::AutoDiffCostFunction<SampsonFunctor, 1, 3, 3> reference(
        new SampsonFunctor{k.inverse(), ref, cur, 0.8});
    ExpectSameEvaluation(Evaluate(analytic, t, theta), Evaluate(reference, t, theta));
  }
}

// OpenCV's cv::sampsonDistance is the square of M35.
TEST(MlBatchCost, SampsonValueMatchesOpenCv) {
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
    const MlBatchCost cost = OneSampson(k, {ref, cur, 2.0});
    const Eigen::Vector3d t = pose.translation();
    const Eigen::Vector3d theta = LogSO3(pose.linear());
    EXPECT_NEAR(std::abs(Evaluate(cost, t, theta).residual[0]) * 2.0, expected,
                1e-9 * (1.0 + expected));
  }
}

// Noisy terms (1 px) of a known motion, 10 % of them outliers (20-60 px off).
struct NoisyTerms {
  std::vector<ReprojectionTerm> reprojection;
  std::vector<SampsonTerm> sampson;
};

NoisyTerms MakeNoisyTerms(const Eigen::Matrix3d& k, const Pose& truth,
                          DeterministicRandom* random) {
  NoisyTerms terms;
  const auto observe = [&](const Eigen::Vector3d& point) {
    const Eigen::Vector3d h = k * (truth * point);
    Eigen::Vector2d pixel =
        h.head<2>() / h.z() + Eigen::Vector2d(random->Normal(), random->Normal());
    if (random->Uniform(0.0, 1.0) < 0.05) {
      const double angle = random->Uniform(0.0, 2.0 * M_PI);
      pixel += random->Uniform(10.0, 30.0) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }
    return pixel;
  };
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d point(random->Uniform(-2, 2), random->Uniform(-1, 1),
                                random->Uniform(1.5, 4));
    const Eigen::Vector2d current = observe(point);
    if (i < 300) {
      terms.reprojection.push_back(
          {point, current, ReprojectionSqrtInformation(k, Pose::Identity(), point, 1.0, 1.0)});
    } else {
      const Eigen::Vector3d h = k * point;
      const Eigen::Vector2d reference =
          h.head<2>() / h.z() + Eigen::Vector2d(random->Normal(), random->Normal());
      terms.sampson.push_back({reference, current, 1.0});
    }
  }
  return terms;
}

ceres::Problem::Options ProblemOptions() {
  ceres::Problem::Options options;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return options;
}

// The batched problem (one block, the loss per term inside) and the per-term problem (one
// block and one Ceres loss per correspondence) of the same terms, both started at `start`.
// `loss` (may be null) is not owned.
struct TwoProblems {
  TwoProblems(const Eigen::Matrix3d& k, const NoisyTerms& terms, const ceres::LossFunction* loss,
              const Pose& start, MlBatchCost::Output output)
      : batched(ProblemOptions()), per_term(ProblemOptions()) {
    t_batched = t_per_term = start.translation();
    theta_batched = theta_per_term = LogSO3(start.linear());
    batched.AddResidualBlock(new MlBatchCost(k, terms.reprojection, terms.sampson, loss, output),
                             nullptr, t_batched.data(), theta_batched.data());
    // Ceres takes a non-const loss but only evaluates it.
    auto* block_loss = const_cast<ceres::LossFunction*>(loss);  // NOLINT
    for (const ReprojectionTerm& term : terms.reprojection) {
      per_term.AddResidualBlock(new MlBatchCost(k, {term}, {}, nullptr), block_loss,
                                t_per_term.data(), theta_per_term.data());
    }
    for (const SampsonTerm& term : terms.sampson) {
      per_term.AddResidualBlock(new MlBatchCost(k, {}, {term}, nullptr), block_loss,
                                t_per_term.data(), theta_per_term.data());
    }
    batched.SetManifold(theta_batched.data(), new RotationVectorManifold);
    per_term.SetManifold(theta_per_term.data(), new RotationVectorManifold);
  }
  ceres::Problem batched;
  ceres::Problem per_term;
  Eigen::Vector3d t_batched;
  Eigen::Vector3d theta_batched;
  Eigen::Vector3d t_per_term;
  Eigen::Vector3d theta_per_term;
};

std::vector<std::unique_ptr<ceres::LossFunction>> Losses() {
  std::vector<std::unique_ptr<ceres::LossFunction>> losses;
  losses.emplace_back(new ceres::HuberLoss(3.0));
  losses.emplace_back(new ceres::CauchyLoss(3.0));
  losses.emplace_back(nullptr);
  return losses;
}

constexpr MlBatchCost::Output kOutputs[] = {MlBatchCost::Output::kTerms,
                                            MlBatchCost::Output::kSquareRoot};

const Pose kNoisyTruth =
    MakePose(ExpSO3(Eigen::Vector3d(0.01, -0.02, 0.005)), Eigen::Vector3d(0.05, -0.02, 0.03));

// The loss applied inside the batch gives exactly the cost and the gradient of one Ceres
// loss per term, at points with many terms in the robust part of the loss.
TEST(MlBatchCost, PerTermLossGivesTheCostAndGradientOfPerTermBlocks) {
  DeterministicRandom random(11);
  const Eigen::Matrix3d k = TestCameraMatrix();
  const NoisyTerms terms = MakeNoisyTerms(k, kNoisyTruth, &random);
  for (const std::unique_ptr<ceres::LossFunction>& loss : Losses()) {
    for (int trial = 0; trial < 6; ++trial) {
      const Pose at = MakePose(ExpSO3(RandomVector(&random, 0.003)) * kNoisyTruth.linear(),
                               kNoisyTruth.translation() + RandomVector(&random, 0.01));
      TwoProblems p(k, terms, loss.get(), at, kOutputs[trial % 2]);
      double cost_batched = 0.0;
      double cost_per_term = 0.0;
      std::vector<double> gradient_batched;
      std::vector<double> gradient_per_term;
      p.batched.Evaluate({}, &cost_batched, nullptr, &gradient_batched, nullptr);
      p.per_term.Evaluate({}, &cost_per_term, nullptr, &gradient_per_term, nullptr);
      EXPECT_NEAR(cost_batched, cost_per_term, 1e-12 * cost_per_term);
      ASSERT_EQ(gradient_batched.size(), 6U);
      for (size_t i = 0; i < 6; ++i) {
        EXPECT_NEAR(gradient_batched[i], gradient_per_term[i],
                    1e-9 * (1.0 + std::abs(gradient_per_term[i])));
      }
    }
  }
}

// The batched problem and the per-term problem have the same minimiser on noisy data with
// outliers. Their LM paths differ where the Gauss-Newton Hessians of terms in the robust
// part differ, so with the stopping criteria of thesis Table 3.3 (function tolerance 1e-7)
// each stops within its own stopping accuracy of the minimiser (here the two differ by
// up to 6e-7 m and 2e-7 rad, about 1e-3 of the estimate's standard deviation); solved to
// the end, they agree to 1e-9.
TEST(MlBatchCost, SolveEqualsPerTermBlocksOnNoisyDataWithOutliers) {
  DeterministicRandom random(12);
  const Eigen::Matrix3d k = TestCameraMatrix();
  const NoisyTerms terms = MakeNoisyTerms(k, kNoisyTruth, &random);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-20;
  options.gradient_tolerance = 1e-20;
  options.parameter_tolerance = 1e-20;
  options.max_num_iterations = 200;
  for (const std::unique_ptr<ceres::LossFunction>& loss : Losses()) {
    for (const MlBatchCost::Output output : kOutputs) {
      // Sampson terms are undefined at t = 0: start from a small translation.
      TwoProblems p(k, terms, loss.get(), MakePose(Eigen::Matrix3d::Identity(), {0.01, 0.0, 0.0}),
                    output);
      ceres::Solver::Summary batched;
      ceres::Solver::Summary per_term;
      ceres::Solve(options, &p.batched, &batched);
      ceres::Solve(options, &p.per_term, &per_term);
      ASSERT_EQ(batched.termination_type, ceres::CONVERGENCE) << batched.BriefReport();
      ASSERT_EQ(per_term.termination_type, ceres::CONVERGENCE) << per_term.BriefReport();
      EXPECT_NEAR(batched.final_cost, per_term.final_cost, 1e-9 * per_term.final_cost);
      EXPECT_MATRIX_NEAR(p.t_batched, p.t_per_term, 1e-9);
      EXPECT_MATRIX_NEAR(p.theta_batched, p.theta_per_term, 1e-9);
      if (loss != nullptr) {  // the robust estimate is the motion, the outliers notwithstanding
        EXPECT_MATRIX_NEAR(p.t_batched, kNoisyTruth.translation(), 2e-3);
        EXPECT_LT(RotationAngle(ExpSO3(p.theta_batched) * kNoisyTruth.linear().transpose()), 1e-3);
      }
    }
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
