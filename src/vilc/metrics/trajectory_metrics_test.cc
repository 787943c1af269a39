#include "vilc/metrics/trajectory_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

Pose At(double x, double y, double z, Eigen::Vector3d rotation = Eigen::Vector3d::Zero()) {
  return PoseFromPositionRotationVector(Eigen::Vector3d(x, y, z), rotation);
}

TEST(FiniteDifferenceVelocities, CentralInsideOneSidedAtTheEnds) {
  const auto v = *FiniteDifferenceVelocities({At(0, 0, 0), At(1, 0, 0), At(4, 0, 0)}, {0, 1, 2});
  EXPECT_MATRIX_NEAR(v[0], Eigen::Vector3d(1, 0, 0), 1e-15);
  EXPECT_MATRIX_NEAR(v[1], Eigen::Vector3d(2, 0, 0), 1e-15);
  EXPECT_MATRIX_NEAR(v[2], Eigen::Vector3d(3, 0, 0), 1e-15);
  EXPECT_FALSE(FiniteDifferenceVelocities({At(0, 0, 0), At(1, 0, 0)}, {1, 1}).ok());
}

// x = a t^2 / 2 along a tilted axis at t = 0, 0.5, ..., 3: |a| exact inside;
// at the ends the one-sided velocities make it a / 2 (hand-computed: v_0 =
// a h / 2, v_1 = a h, so (v_1 - v_0) / h = a / 2).
TEST(FiniteDifferenceAccelerations, ExactForAUniformlySampledQuadraticPath) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 2) / 3.0;
  const double accel = 1.2;  // m/s^2
  std::vector<Pose> poses;
  std::vector<double> times;
  for (int i = 0; i <= 6; ++i) {
    const double t = 0.5 * i;
    const Eigen::Vector3d x = 0.5 * accel * t * t * axis;
    poses.push_back(At(x.x(), x.y(), x.z()));
    times.push_back(t);
  }
  const std::vector<double> a = *FiniteDifferenceAccelerations(poses, times);
  ASSERT_EQ(a.size(), 7U);
  for (size_t i = 2; i <= 4; ++i) {
    EXPECT_NEAR(a[i], accel, 1e-12) << i;
  }
  EXPECT_NEAR(a[0], accel / 2.0, 1e-12);
  EXPECT_FALSE(FiniteDifferenceAccelerations({At(0, 0, 0)}, {0}).ok());
}

TEST(RelativeError, HandComputedAndInvariantToAGlobalTransform) {
  const std::vector<Pose> truth = {At(0, 0, 0), At(1, 0, 0), At(2, 0, 0)};
  const std::vector<Pose> bumped = {At(0, 0, 0), At(1, 0.1, 0), At(2, 0, 0)};
  // Motions (1, 0.1, 0) and (1, -0.1, 0) against (1, 0, 0): 0.1 m each.
  const RelativeError e = *ComputeRelativeError(truth, bumped, 1);
  EXPECT_EQ(e.pairs, 2);
  EXPECT_NEAR(e.rms_position, 0.1, 1e-15);
  EXPECT_NEAR(e.median_position, 0.1, 1e-15);
  EXPECT_NEAR(e.max_position, 0.1, 1e-15);
  EXPECT_EQ(e.rms_rotation, 0.0);
  const RelativeError two = *ComputeRelativeError(truth, bumped, 2);
  EXPECT_EQ(two.pairs, 1);
  EXPECT_NEAR(two.rms_position, 0.0, 1e-15);
  // A global transform of the estimate changes the ATE but not the RE.
  const Pose global = At(0.3, -0.2, 0.1, Eigen::Vector3d(0.1, 0.2, -0.3));
  std::vector<Pose> moved;
  for (const Pose& p : truth) {
    moved.push_back(global * p);
  }
  const RelativeError invariant = *ComputeRelativeError(truth, moved, 1);
  EXPECT_NEAR(invariant.rms_position, 0.0, 1e-15);
  EXPECT_NEAR(invariant.rms_rotation, 0.0, 1e-7);  // angle of a rounding-level rotation
  EXPECT_FALSE(ComputeRelativeError(truth, bumped, 3).ok());
}

TEST(JointErrorStatistics, HandComputed) {
  JointVector a(2);
  a << 1.0, -2.0;
  JointVector b(2);
  b << 3.0, 2.0;
  const JointErrorStatistics s = *ComputeJointErrorStatistics({a, b});
  EXPECT_MATRIX_NEAR(s.rms, Eigen::Vector2d(std::sqrt(5.0), 2.0), 1e-15);
  EXPECT_MATRIX_NEAR(s.mean, Eigen::Vector2d(2.0, 0.0), 1e-15);
  EXPECT_MATRIX_NEAR(s.max_abs, Eigen::Vector2d(3.0, 2.0), 1e-15);
  EXPECT_FALSE(ComputeJointErrorStatistics({a, JointVector::Zero(3)}).ok());
}

// Window means for h = 5 (runs 1-based): run 6 averages runs 1-11 =
// (15 + 8) / 11 = 2.09, run 7 averages runs 2-12 = (10 + 9) / 11 = 1.73 < 2.
TEST(ConvergenceIteration, FirstWindowMeanBelowThreshold) {
  const std::vector<double> errors = {5, 5, 5, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  EXPECT_EQ(ConvergenceIteration(errors, 2.0), 7);
  EXPECT_EQ(ConvergenceIteration(errors, 2.0, 0), 4);
  EXPECT_FALSE(ConvergenceIteration(errors, 0.5).has_value());
}

// A static offset s everywhere and extra errors at the two high-acceleration
// waypoints: the dynamic ATE sees only the extras, 2 mm and 4 mm.
TEST(DynamicAte, RemovesTheStaticErrorOfLowAccelerationWaypoints) {
  const std::vector<Pose> truth = {At(0, 0, 0), At(1, 0, 0), At(2, 0, 0), At(3, 0, 0)};
  const std::vector<Pose> estimate = {At(0.001, 0, 0), At(1.001, 0, 0), At(2.001, 0.002, 0),
                                      At(3.001, 0.004, 0)};
  const DynamicAte d = *ComputeDynamicAte(truth, estimate, {0.0, 0.1, 2.0, 3.0}, 1.0);
  EXPECT_EQ(d.high_count, 2);
  EXPECT_EQ(d.low_count, 2);
  EXPECT_NEAR(d.ate_position, std::sqrt(10.0) * 1e-3, 1e-15);
  EXPECT_NEAR(d.mean_position, 3e-3, 1e-15);
  EXPECT_NEAR(d.std_position, 1e-3, 1e-15);
  EXPECT_EQ(d.ate_rotation, 0.0);
  EXPECT_FALSE(ComputeDynamicAte(truth, estimate, {0, 0, 0, 0}, 1.0).ok());
}

TEST(SignalToNoise, HandComputed) {
  const Pose truth = At(0.01, 0, 0, Eigen::Vector3d(0, 0, 0.02));
  const std::vector<Pose> truths = {truth, truth};
  const std::vector<Pose> estimates = {At(0.011, 0, 0, Eigen::Vector3d(0, 0, 0.022)),
                                       At(0.009, 0, 0, Eigen::Vector3d(0, 0, 0.018))};
  const SignalToNoise snr = *ComputeSignalToNoise(truths, estimates);
  EXPECT_NEAR(snr.signal_position, 0.01, 1e-15);
  EXPECT_NEAR(snr.noise_position, 0.001, 1e-15);
  EXPECT_NEAR(snr.snr_position, 10.0, 1e-12);
  EXPECT_NEAR(snr.snr_rotation, 10.0, 1e-9);
  EXPECT_TRUE(std::isinf(ComputeSignalToNoise(truths, truths)->snr_position));
}

TEST(AssociateByTimestamp, NearestWithinTheMaximumDifferenceUsedOnce) {
  std::vector<StampedPose> reference;
  for (double t : {0.0, 1.0, 2.0, 3.0}) {
    reference.push_back({t, Pose::Identity()});
  }
  std::vector<StampedPose> estimate;
  for (double t : {5.0, 2.995, 0.004, 1.02, 2.0}) {
    estimate.push_back({t, Pose::Identity()});
  }
  const auto pairs = AssociateByTimestamp(reference, estimate, 0.01);
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0], (std::pair<size_t, size_t>{0, 2}));
  EXPECT_EQ(pairs[1], (std::pair<size_t, size_t>{2, 4}));
  EXPECT_EQ(pairs[2], (std::pair<size_t, size_t>{3, 1}));
}

// Umeyama recovers a known rigid transform; after it the error is 0, and
// any other transform gives a larger position RMS.
TEST(AlignRigid, RecoversAKnownTransform) {
  std::vector<StampedPose> reference;
  std::vector<StampedPose> estimate;
  const Pose offset = At(0.5, -0.3, 0.2, Eigen::Vector3d(0.3, -0.2, 0.5));
  for (int i = 0; i < 12; ++i) {
    const double s = 0.4 * i;
    const Pose p = At(std::cos(s), std::sin(s), 0.1 * s, Eigen::Vector3d(0.1 * s, 0, 0.05));
    reference.push_back({s, p});
    estimate.push_back({s, offset.inverse() * p});
  }
  const StampedTrajectoryError aligned =
      *ComputeStampedTrajectoryError(reference, estimate, Alignment::kSe3);
  EXPECT_MATRIX_NEAR(aligned.alignment.matrix(), offset.matrix(), 1e-12);
  EXPECT_NEAR(aligned.error.ate_position, 0.0, 1e-12);
  EXPECT_NEAR(aligned.error.ate_rotation, 0.0, 1e-7);
  EXPECT_NEAR(aligned.error.ate_velocity, 0.0, 1e-12);
  EXPECT_EQ(aligned.pairs, 12);
  const StampedTrajectoryError raw =
      *ComputeStampedTrajectoryError(reference, estimate, Alignment::kNone);
  EXPECT_GT(raw.error.ate_position, 0.1);
  // Alignment none is exactly the thesis ATE of trajectory_error.h.
  std::vector<Pose> truth;
  std::vector<Pose> est;
  for (size_t i = 0; i < reference.size(); ++i) {
    truth.push_back(reference[i].pose);
    est.push_back(estimate[i].pose);
  }
  const TrajectoryError direct = *ComputeTrajectoryError(truth, est);
  EXPECT_EQ(raw.error.ate_position, direct.ate_position);
  EXPECT_EQ(raw.error.ate_rotation, direct.ate_rotation);
  std::vector<Pose> collinear = {At(0, 0, 0), At(1, 0, 0), At(2, 0, 0)};
  EXPECT_FALSE(AlignRigid(collinear, collinear).ok());
}

}  // namespace
}  // namespace vilc
