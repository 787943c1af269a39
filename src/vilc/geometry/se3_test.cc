#include "vilc/geometry/se3.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "vilc/geometry/so3.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

Vector6d RandomTwist(std::mt19937& rng, double angle) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector6d twist;
  const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
  twist << normal(rng), normal(rng), normal(rng), angle * axis;
  return twist;
}

Pose RandomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(0.0, std::numbers::pi);
  return ExpSE3(RandomTwist(rng, angle(rng)));
}

TEST(SE3, ExpMatchesMatrixExponentialSeries) {
  // exp of the 4x4 twist matrix [[phi]x rho; 0 0] by a long power series.
  std::mt19937 rng(11);
  for (double angle : {0.0, 1e-7, 0.4, 2.0, 3.1}) {
    const Vector6d twist = RandomTwist(rng, angle);
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    m.topLeftCorner<3, 3>() = Hat(twist.tail<3>());
    m.topRightCorner<3, 1>() = twist.head<3>();
    Eigen::Matrix4d series = Eigen::Matrix4d::Identity();
    Eigen::Matrix4d term = Eigen::Matrix4d::Identity();
    for (int k = 1; k < 60; ++k) {
      term = term * m / k;
      series += term;
    }
    EXPECT_MATRIX_NEAR(ExpSE3(twist).matrix(), series, 1e-12) << "angle " << angle;
  }
}

TEST(SE3, LogOfExpIsIdentityNearZeroAndNearPi) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 300; ++trial) {
    for (double angle : {0.0, 1e-10, 1e-5, 0.7, 2.5, 3.1, std::numbers::pi - 1e-7}) {
      const Vector6d twist = RandomTwist(rng, angle);
      EXPECT_MATRIX_NEAR(LogSE3(ExpSE3(twist)), twist, 1e-9) << "angle " << angle;
    }
  }
}

TEST(SE3, ExpOfLogIsIdentityOnRandomPoses) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 2000; ++trial) {
    const Pose pose = RandomPose(rng);
    EXPECT_MATRIX_NEAR(ExpSE3(LogSE3(pose)).matrix(), pose.matrix(), 1e-12);
  }
}

TEST(SE3, AdjointTransformsTwists) {
  // T exp(xi) T^-1 = exp(Ad(T) xi).
  std::mt19937 rng(14);
  for (int trial = 0; trial < 100; ++trial) {
    const Pose t = RandomPose(rng);
    const Vector6d xi = RandomTwist(rng, 0.5);
    EXPECT_MATRIX_NEAR((t * ExpSE3(xi) * t.inverse()).matrix(), ExpSE3(Adjoint(t) * xi).matrix(),
                       1e-12);
  }
}

TEST(SE3, PoseVectorRoundTrip) {
  Vector6d v;
  v << 0.374, 0.0, 0.63, 0.1, -0.2, 1.3;
  EXPECT_MATRIX_NEAR(PoseToVector(PoseFromVector(v)), v, 1e-15);
}

TEST(SE3, InterpolationEndpointsAndMidpoint) {
  const Pose a = PoseFromPositionRotationVector({0, 0, 0}, {0, 0, 0});
  const Pose b = PoseFromPositionRotationVector({1, 2, 0}, {0, 0, 1.0});
  EXPECT_MATRIX_NEAR(InterpolatePose(a, b, 0.0).matrix(), a.matrix(), 1e-15);
  EXPECT_MATRIX_NEAR(InterpolatePose(a, b, 1.0).matrix(), b.matrix(), 1e-15);
  const Pose mid = InterpolatePose(a, b, 0.5);
  EXPECT_MATRIX_NEAR(mid.translation(), Eigen::Vector3d(0.5, 1.0, 0.0), 1e-15);
  EXPECT_MATRIX_NEAR(LogSO3(mid.linear()), Eigen::Vector3d(0, 0, 0.5), 1e-15);
  // The geodesic is a screw motion: its midpoint translation is rotated, not
  // the straight-line midpoint, but the endpoints agree.
  EXPECT_MATRIX_NEAR(InterpolateGeodesic(a, b, 1.0).matrix(), b.matrix(), 1e-14);
  const Pose screw_mid = InterpolateGeodesic(a, b, 0.5);
  EXPECT_MATRIX_NEAR((screw_mid * screw_mid).matrix(), b.matrix(), 1e-14);
}

TEST(SE3, DistanceAndValidity) {
  const Pose a = PoseFromPositionRotationVector({0, 0, 0}, {0, 0, 0});
  const Pose b = PoseFromPositionRotationVector({0.003, 0.004, 0}, {0, 0.002, 0});
  const PoseDistance d = Distance(a, b);
  EXPECT_NEAR(d.position, 0.005, 1e-15);
  EXPECT_NEAR(d.rotation, 0.002, 1e-15);
  EXPECT_TRUE(IsValidPose(b));
  Pose scaled = b;
  scaled.linear() *= 1.01;
  EXPECT_FALSE(IsValidPose(scaled));
}

}  // namespace
}  // namespace vilc
