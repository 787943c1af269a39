#include "vilc/geometry/so3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

// Angles spread over the three regimes of the logarithm: Taylor (< 1e-4),
// closed form, and the symmetric-part branch near pi.
std::vector<double> TestAngles() {
  return {0.0, 1e-12, 1e-9, 1e-6, 9.9e-5,     1.01e-4,    1e-3,       0.1,
          1.0, 2.0,   2.99, 3.01, kPi - 1e-3, kPi - 1e-6, kPi - 1e-9, kPi - 1e-12};
}

TEST(SO3, HatVee) {
  const Eigen::Vector3d w(0.3, -1.2, 2.5);
  const Eigen::Vector3d v(-0.7, 0.4, 1.1);
  EXPECT_MATRIX_NEAR(Hat(w) * v, w.cross(v), 1e-15);
  EXPECT_MATRIX_NEAR(Vee(Hat(w)), w, 0.0);
}

TEST(SO3, ExpMatchesEigenAngleAxis) {
  std::mt19937 rng(1);
  for (double angle : TestAngles()) {
    const Eigen::Vector3d axis = RandomUnitVector(rng);
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    EXPECT_MATRIX_NEAR(ExpSO3(angle * axis), expected, 1e-15) << "angle " << angle;
  }
}

TEST(SO3, LogOfExpIsIdentityOnRandomVectorsInAllRegimes) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    for (double angle : TestAngles()) {
      const Eigen::Vector3d v = angle * RandomUnitVector(rng);
      const Eigen::Vector3d back = LogSO3(ExpSO3(v));
      // Near pi the axis is recovered to ~1e-16 / sin(angle) relative, so the
      // bound is absolute in the vector, not relative to the tiny sine.
      EXPECT_MATRIX_NEAR(back, v, 1e-12) << "angle " << angle;
    }
  }
}

TEST(SO3, ExpOfLogIsIdentityOnRandomRotations) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(0.0, kPi);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(angle(rng), RandomUnitVector(rng)).toRotationMatrix();
    EXPECT_MATRIX_NEAR(ExpSO3(LogSO3(r)), r, 1e-13);
  }
}

TEST(SO3, LogAtExactlyPiReturnsAValidVector) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  const Eigen::Matrix3d r = Eigen::AngleAxisd(kPi, axis).toRotationMatrix();
  const Eigen::Vector3d v = LogSO3(r);
  EXPECT_NEAR(v.norm(), kPi, 1e-12);
  EXPECT_NEAR(std::abs(v.normalized().dot(axis)), 1.0, 1e-12);
  EXPECT_MATRIX_NEAR(ExpSO3(v), r, 1e-13);
}

TEST(SO3, LogWrapsAnglesAbovePi) {
  const Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d v = LogSO3(ExpSO3(1.5 * kPi * axis));
  EXPECT_MATRIX_NEAR(v, -0.5 * kPi * axis, 1e-12);
}

TEST(SO3, RotationAngleIsAccurateNearZeroAndPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, -0.3, 0.9).normalized();
  for (double angle : {1e-10, 1e-7, 0.5, kPi - 1e-10}) {
    EXPECT_NEAR(RotationAngle(ExpSO3(angle * axis)), angle, 1e-15 + 1e-12 * angle);
  }
}

TEST(SO3, QuaternionRoundTrips) {
  std::mt19937 rng(4);
  for (double angle : TestAngles()) {
    const Eigen::Vector3d v = angle * RandomUnitVector(rng);
    const Eigen::Quaterniond q = QuaternionFromRotationVector(v);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_MATRIX_NEAR(MatrixFromQuaternion(q), ExpSO3(v), 1e-15);
    EXPECT_MATRIX_NEAR(RotationVectorFromQuaternion(q), v, 1e-12);
    const Eigen::Quaterniond from_matrix = QuaternionFromMatrix(ExpSO3(v));
    EXPECT_GE(from_matrix.w(), 0.0);
    EXPECT_NEAR(std::abs(from_matrix.dot(q)), 1.0, 1e-14);
  }
}

TEST(SO3, QuaternionWithNegativeWGivesShortRotation) {
  const Eigen::Quaterniond q = QuaternionFromRotationVector(Eigen::Vector3d(0.0, 0.0, 0.3));
  const Eigen::Quaterniond negated(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_MATRIX_NEAR(RotationVectorFromQuaternion(negated), Eigen::Vector3d(0, 0, 0.3), 1e-15);
}

TEST(SO3, LeftJacobianMatchesFiniteDifferences) {
  // Exp(w + d) = Exp(J_l(w) d) Exp(w) + O(d^2): compare columns numerically.
  std::mt19937 rng(5);
  for (double angle : {0.0, 1e-6, 0.3, 1.7, 3.0}) {
    const Eigen::Vector3d w = angle * RandomUnitVector(rng);
    const Eigen::Matrix3d r = ExpSO3(w);
    Eigen::Matrix3d numeric;
    constexpr double kStep = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = kStep * Eigen::Vector3d::Unit(k);
      numeric.col(k) =
          (LogSO3(ExpSO3(w + d) * r.transpose()) - LogSO3(ExpSO3(w - d) * r.transpose())) /
          (2.0 * kStep);
    }
    EXPECT_MATRIX_NEAR(LeftJacobianSO3(w), numeric, 1e-8) << "angle " << angle;
    EXPECT_MATRIX_NEAR(LeftJacobianInverseSO3(w) * LeftJacobianSO3(w), Eigen::Matrix3d::Identity(),
                       1e-12);
  }
}

TEST(SO3, NearestRotationProjectsAndDetectsReflections) {
  const Eigen::Matrix3d r = ExpSO3(Eigen::Vector3d(0.1, 0.2, 0.3));
  Eigen::Matrix3d noisy = r;
  noisy(0, 1) += 1e-4;
  EXPECT_FALSE(IsRotationMatrix(noisy));
  const Eigen::Matrix3d fixed = NearestRotation(noisy);
  EXPECT_TRUE(IsRotationMatrix(fixed, 1e-12));
  EXPECT_LT(RotationAngle(fixed * r.transpose()), 1e-4);
  EXPECT_FALSE(IsRotationMatrix(-Eigen::Matrix3d::Identity()));
  Eigen::Matrix3d with_nan = r;
  with_nan(1, 1) = std::nan("");
  EXPECT_FALSE(IsRotationMatrix(with_nan));
}

}  // namespace
}  // namespace vilc
