#include "vilc/odometry/pose_covariance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

// Central-difference step of the rotation perturbation (rad).
constexpr double kStep = 1e-6;

// d theta / d delta of theta(delta) = Log(Exp(delta) Exp(theta)) at delta = 0:
// how a left perturbation of the rotation moves its rotation vector.
Eigen::Matrix3d NumericRotationVectorJacobian(const Eigen::Vector3d& theta) {
  Eigen::Matrix3d jacobian;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    step[k] = kStep;
    const Eigen::Vector3d plus = LogSO3(ExpSO3(step) * ExpSO3(theta));
    const Eigen::Vector3d minus = LogSO3(ExpSO3(-step) * ExpSO3(theta));
    jacobian.col(k) = (plus - minus) / (2.0 * kStep);
  }
  return jacobian;
}

Matrix6d RandomCovariance(std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix6d l;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) {
      l(r, c) = normal(*rng);
    }
  }
  // Translation in mm^2, rotation in mrad^2 scale, correlated.
  Matrix6d scale = Matrix6d::Identity() * 1e-3;
  return scale * (l * l.transpose() + Matrix6d::Identity()) * scale;
}

// The conversion equals the first-order propagation through the numeric
// Jacobian of the rotation vector, for rotations up to 1 rad.
TEST(PoseCovariance, MatchesTheFiniteDifferencePropagation) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Vector3d theta(uniform(rng), uniform(rng), uniform(rng));
    theta *= (0.05 + 0.95 * std::abs(uniform(rng))) / theta.norm();
    const Matrix6d sigma = RandomCovariance(&rng);
    Matrix6d a = Matrix6d::Identity();
    a.bottomRightCorner<3, 3>() = NumericRotationVectorJacobian(theta);
    const Matrix6d expected = a * sigma * a.transpose();
    const Matrix6d converted = RotationVectorCovariance(sigma, theta);
    EXPECT_LT((converted - expected).norm(), 1e-8 * expected.norm())
        << "theta " << theta.transpose();
  }
}

// The size of the error the conversion removes. J_l(theta)^-1 differs from
// I by |theta| / 2 (15 % at the 0.3 rad sag of the thesis mount). On a
// covariance elongated across the rotation axis, rotation variances
// diag(1, 1, 100) mrad^2 about theta = (a, 0, 0), reading [t; delta] as
// [t; theta] misstates the rotation block: to first order A S A^T - S =
// -([w] S - S [w]) / 2 has the entries -+49.5 a at (y, z), a relative
// Frobenius error of 49.5 sqrt(2) a / |S| = 0.69996 a (21 % at 0.3 rad).
TEST(PoseCovariance, TheConventionErrorGrowsWithTheRotation) {
  Matrix6d elongated = Matrix6d::Identity() * 1e-6;
  elongated(5, 5) = 1e-4;
  const double first_order = 49.5 * std::sqrt(2.0) / std::sqrt(1.0 + 1.0 + 1e4);
  for (const double angle : {0.3, 0.01}) {
    const Eigen::Vector3d theta(angle, 0.0, 0.0);
    const double jacobian_error =
        (LeftJacobianInverseSO3(theta) - Eigen::Matrix3d::Identity()).operatorNorm();
    EXPECT_NEAR(jacobian_error, 0.5 * angle, 0.01 * angle);
    const Matrix6d converted = RotationVectorCovariance(elongated, theta);
    const double relative = (converted - elongated).bottomRightCorner<3, 3>().norm() /
                            elongated.bottomRightCorner<3, 3>().norm();
    EXPECT_NEAR(relative, first_order * angle, 0.03 * first_order * angle) << angle;
    // The translation block is untouched.
    EXPECT_TRUE(
        (converted.topLeftCorner<3, 3>().array() == elongated.topLeftCorner<3, 3>().array()).all());
  }
}

// Where an estimate leaves the odometry: ok keeps T_Cj_Cgt and converts the
// covariance to [t; theta]; a fallback keeps its reason; a failure carries
// neither pose nor covariance.
TEST(DeviationFromEstimate, StatusPoseAndCovarianceOfTheEstimate) {
  const Eigen::Vector3d theta(0.2, -0.1, 0.25);
  PoseEstimate estimate;
  estimate.status = OdometryStatus::kOk;
  estimate.current_from_reference = MakePose(ExpSO3(theta), Eigen::Vector3d(0.01, -0.02, 0.03));
  estimate.covariance = Matrix6d::Identity() * 1e-6;
  estimate.covariance(4, 1) = estimate.covariance(1, 4) = 2e-7;
  estimate.depth_inliers = 40;
  estimate.bearing_inliers = 7;
  const CameraDeviation ok = DeviationFromEstimate(estimate, 60);
  EXPECT_EQ(ok.status, DeviationStatus::kOk);
  EXPECT_EQ(ok.odometry_status, OdometryStatus::kOk);
  EXPECT_EQ(ok.matches, 60);
  EXPECT_EQ(ok.inliers, 47);
  EXPECT_EQ(ok.current_from_reference.matrix(), estimate.current_from_reference.matrix());
  EXPECT_EQ(ok.covariance,
            RotationVectorCovariance(estimate.covariance,
                                     LogSO3(estimate.current_from_reference.linear())));
  EXPECT_GT((ok.covariance - estimate.covariance).norm(), 1e-8);  // J_l^-1 is not I at 0.3 rad

  estimate.status = OdometryStatus::kTooFewMatches;
  estimate.fallback = true;
  const CameraDeviation fallback = DeviationFromEstimate(estimate, 5);
  EXPECT_EQ(fallback.status, DeviationStatus::kFallback);
  EXPECT_EQ(fallback.odometry_status, OdometryStatus::kTooFewMatches);
  EXPECT_EQ(fallback.covariance, ok.covariance);

  estimate.fallback = false;
  const CameraDeviation failed = DeviationFromEstimate(estimate, 5);
  EXPECT_EQ(failed.status, DeviationStatus::kFailed);
  EXPECT_EQ(failed.odometry_status, OdometryStatus::kTooFewMatches);
  EXPECT_EQ(failed.current_from_reference.matrix(), Pose::Identity().matrix());
  EXPECT_FALSE(failed.has_covariance());
}

}  // namespace
}  // namespace vilc
