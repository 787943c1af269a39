#include "vilc/geometry/deviation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

TEST(Deviation, OdometryStatusNamesParseBack) {
  for (OdometryStatus status : {OdometryStatus::kOk, OdometryStatus::kInvalidInput,
                                OdometryStatus::kTooFewMatches, OdometryStatus::kScaleUnobservable,
                                OdometryStatus::kDegenerate, OdometryStatus::kNoConvergence}) {
    StatusOr<OdometryStatus> back = ParseOdometryStatus(OdometryStatusName(status));
    ASSERT_TRUE(back.ok()) << OdometryStatusName(status);
    EXPECT_EQ(*back, status);
  }
  EXPECT_STREQ(OdometryStatusName(OdometryStatus::kScaleUnobservable), "scale_unobservable");
  EXPECT_EQ(ParseOdometryStatus("failed").status().message(),
            "unknown odometry status 'failed' (ok, invalid_input, too_few_matches, "
            "scale_unobservable, degenerate, no_convergence)");
  EXPECT_STREQ(DeviationStatusName(DeviationStatus::kFallback), "fallback");
  EXPECT_STREQ(DeviationStatusName(DeviationStatus::kFailed), "failed");
}

// A default deviation claims nothing: failed, no covariance.
TEST(Deviation, DefaultIsFailedAndACovarianceMustBeOne) {
  CameraDeviation d;
  EXPECT_FALSE(d.usable());
  EXPECT_FALSE(d.has_covariance());
  d.status = DeviationStatus::kFallback;
  EXPECT_TRUE(d.usable());
  d.covariance(0, 0) = 1e-6;
  EXPECT_TRUE(d.has_covariance());
  d.covariance(1, 2) = std::nan("");
  EXPECT_FALSE(d.has_covariance());
}

// A camera moved by +1 cm along its own x axis and turned about its z axis
// by 0.1 rad sees the reference frame at T_Cj_Cgt = T_W_Cj^-1 T_W_Cgt:
// rotation -0.1 rad about z, translation -R^T (0.01, 0, 0).
TEST(Deviation, PerfectDeviationIsTheInverseOfM37) {
  const Pose world_from_reference =
      MakePose(ExpSO3(Eigen::Vector3d(0.3, -0.2, 0.1)), Eigen::Vector3d(0.5, 0.1, 0.4));
  const Eigen::Matrix3d turn = ExpSO3(Eigen::Vector3d(0.0, 0.0, 0.1));
  const Pose reference_from_current = MakePose(turn, Eigen::Vector3d(0.01, 0.0, 0.0));
  const CameraDeviation d =
      PerfectDeviation(world_from_reference, world_from_reference * reference_from_current);
  EXPECT_EQ(d.status, DeviationStatus::kOk);
  EXPECT_EQ(d.odometry_status, OdometryStatus::kOk);
  EXPECT_FALSE(d.has_covariance());
  EXPECT_TRUE(d.current_from_reference.linear().isApprox(turn.transpose(), 1e-15));
  EXPECT_TRUE(d.current_from_reference.translation().isApprox(
      -turn.transpose() * Eigen::Vector3d(0.01, 0.0, 0.0), 1e-14));
}

}  // namespace
}  // namespace vilc
