#include "vilc/odometry/crlb.h"

#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include "vilc/geometry/so3.h"
#include "vilc/odometry/odometry_testing.h"
#include "vilc/odometry/residuals.h"
#include "vilc/sim/random.h"
#include "vilc/sim/synthetic.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using testing::PhotonfocusPinhole;
using testing::SimultaneousMotion;

// Whitened pinhole projection residual of a point given by `point_of`.
template <typename T>
void PixelResidual(const Eigen::Matrix3d& k, const T* q, const Eigen::Vector2d& u, double sigma,
                   T* residual) {
  residual[0] =
      (T(k(0, 0)) * q[0] / q[2] + T(k(0, 1)) * q[1] / q[2] + T(k(0, 2)) - T(u.x())) / T(sigma);
  residual[1] = (T(k(1, 1)) * q[1] / q[2] + T(k(1, 2)) - T(u.y())) / T(sigma);
}

// Both pixels of a feature without depth; parameters t, theta, X.
struct FreePointResidual {
  Eigen::Matrix3d k;
  Eigen::Vector2d u_ref;
  Eigen::Vector2d u_cur;
  double sigma;
  template <typename T>
  bool operator()(const T* t, const T* theta, const T* x, T* residual) const {
    PixelResidual(k, x, u_ref, sigma, residual);
    T q[3];
    ceres::AngleAxisRotatePoint(theta, x, q);
    for (int i = 0; i < 3; ++i) {
      q[i] += t[i];
    }
    PixelResidual(k, q, u_cur, sigma, residual + 2);
    return true;
  }
};

// Both pixels of a feature with known depth z; parameters t, theta, the reference pixel a.
struct KnownDepthResidual {
  Eigen::Matrix3d k;
  double depth;
  Eigen::Vector2d u_ref;
  Eigen::Vector2d u_cur;
  double sigma;
  template <typename T>
  bool operator()(const T* t, const T* theta, const T* a, T* residual) const {
    residual[0] = (a[0] - T(u_ref.x())) / T(sigma);
    residual[1] = (a[1] - T(u_ref.y())) / T(sigma);
    const Eigen::Matrix3d kinv = k.inverse();
    T x[3];
    for (int i = 0; i < 3; ++i) {
      x[i] = T(depth) * (T(kinv(i, 0)) * a[0] + T(kinv(i, 1)) * a[1] + T(kinv(i, 2)));
    }
    T q[3];
    ceres::AngleAxisRotatePoint(theta, x, q);
    for (int i = 0; i < 3; ++i) {
      q[i] += t[i];
    }
    PixelResidual(k, q, u_cur, sigma, residual + 2);
    return true;
  }
};

// The bound equals the pose block of the inverse of the full Fisher information (pose
// and every nuisance parameter), computed here by Ceres: autodiff Jacobians of the
// bundle problem at the truth and ceres::Covariance.
TEST(CramerRaoBound, EqualsThePoseBlockOfTheFullBundleCovariance) {
  const CameraModel camera = PhotonfocusPinhole();
  const Eigen::Matrix3d k = camera.CameraMatrix();
  const Pose truth = SimultaneousMotion(0.05, 0.02);
  DeterministicRandom random(21);
  SyntheticOptions options;
  options.num_points = 120;
  options.depth_ratio = 0.3;
  const SyntheticFeatures features = MakeSyntheticFeatures(camera, truth, options, &random);
  ASSERT_GT(features.truth.size(), 20u);
  const double sigma = 1.5;

  Eigen::Vector3d t = truth.translation();
  Eigen::Vector3d theta = LogSO3(truth.linear());
  std::vector<Eigen::Vector3d> nuisance(features.truth.size());
  ceres::Problem problem;
  for (size_t i = 0; i < features.truth.size(); ++i) {
    const CrlbFeature& f = features.truth[i];
    const Eigen::Vector2d u_ref = *camera.Project(f.point);
    const Eigen::Vector2d u_cur = *camera.Project(truth * f.point);
    if (f.has_depth) {
      nuisance[i] << u_ref, 0.0;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<KnownDepthResidual, 4, 3, 3, 2>(
                                   new KnownDepthResidual{k, f.point.z(), u_ref, u_cur, sigma}),
                               nullptr, t.data(), theta.data(), nuisance[i].data());
    } else {
      nuisance[i] = f.point;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FreePointResidual, 4, 3, 3, 3>(
                                   new FreePointResidual{k, u_ref, u_cur, sigma}),
                               nullptr, t.data(), theta.data(), nuisance[i].data());
    }
  }
  problem.SetManifold(theta.data(), new odometry_internal::RotationVectorManifold);
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(covariance_options);
  const std::vector<const double*> blocks = {t.data(), theta.data()};
  ASSERT_TRUE(covariance.Compute(blocks, &problem));
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> reference;
  ASSERT_TRUE(covariance.GetCovarianceMatrixInTangentSpace(blocks, reference.data()));

  const StatusOr<Matrix6d> bound = CramerRaoBound(k, truth, features.truth, sigma, sigma);
  ASSERT_TRUE(bound.ok()) << bound.status().ToString();
  EXPECT_MATRIX_NEAR(*bound, Matrix6d(reference), 1e-6 * reference.cwiseAbs().maxCoeff());
}

TEST(CramerRaoBound, WithoutDepthTheScaleIsNotObservable) {
  const CameraModel camera = PhotonfocusPinhole();
  DeterministicRandom random(22);
  SyntheticOptions options;
  options.num_points = 300;
  options.depth_ratio = 0.0;
  const Pose truth = SimultaneousMotion(0.01, 0.01);
  const SyntheticFeatures features = MakeSyntheticFeatures(camera, truth, options, &random);
  const StatusOr<Matrix6d> bound =
      CramerRaoBound(camera.CameraMatrix(), truth, features.truth, 1.0, 1.0);
  EXPECT_FALSE(bound.ok());
}

// Acceptance 2 in small: at 1 px and 100 % depth the ML estimate reaches the bound.
TEST(CramerRaoBound, MaximumLikelihoodEstimateIsEfficientWithFullDepth) {
  const CameraModel camera = PhotonfocusPinhole();
  const Eigen::Matrix3d k = camera.CameraMatrix();
  const Pose truth = SimultaneousMotion(0.005, 0.005);
  EstimatorOptions options;
  options.solver.residuals = ResidualForm::kMl;
  double squared_error = 0.0;
  double bound_trace = 0.0;
  const int trials = 60;
  for (int trial = 0; trial < trials; ++trial) {
    DeterministicRandom random(1000 + trial);
    SyntheticOptions scene;
    scene.num_points = 600;
    scene.pixel_sigma = 1.0;
    const SyntheticFeatures features = MakeSyntheticFeatures(camera, truth, scene, &random);
    const PoseEstimate estimate = EstimatePose(k, features.matches, options);
    ASSERT_TRUE(estimate.ok()) << estimate.message;
    squared_error +=
        (estimate.current_from_reference.translation() - truth.translation()).squaredNorm();
    const StatusOr<Matrix6d> bound = CramerRaoBound(k, truth, features.truth, 1.0, 1.0);
    ASSERT_TRUE(bound.ok());
    bound_trace += bound->topLeftCorner<3, 3>().trace();
  }
  const double ratio = std::sqrt(squared_error / bound_trace);
  EXPECT_GT(ratio, 0.75);  // 60 trials: the RMS itself scatters by about 10 %
  EXPECT_LT(ratio, 1.25);
}

}  // namespace
}  // namespace vilc
