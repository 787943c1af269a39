#include "vilc/odometry/pose_solver.h"

#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "vilc/geometry/so3.h"
#include "vilc/odometry/odometry_testing.h"
#include "vilc/sim/random.h"
#include "vilc/sim/synthetic.h"

namespace vilc {
namespace {

using testing::PhotonfocusPinhole;
using testing::RotationError;
using testing::SimultaneousMotion;
using testing::TranslationError;

SyntheticFeatures Features(const Pose& motion, double depth_ratio, double sigma, int points,
                           uint64_t seed) {
  DeterministicRandom random(seed);
  SyntheticOptions options;
  options.num_points = points;
  options.depth_ratio = depth_ratio;
  options.pixel_sigma = sigma;
  return MakeSyntheticFeatures(PhotonfocusPinhole(), motion, options, &random);
}

EstimatorOptions Options(ResidualForm form) {
  EstimatorOptions options;
  options.solver.residuals = form;
  return options;
}

const Eigen::Matrix3d kK = PhotonfocusPinhole().CameraMatrix();

class ExactRecovery : public ::testing::TestWithParam<std::tuple<ResidualForm, double>> {};

// Acceptance 1: noise-free data give the motion to 1e-9 with either residual form;
// without depth only R and the direction of t (|t| = 1, status scale_unobservable).
TEST_P(ExactRecovery, NoiseFreeDataGiveTheMotion) {
  const auto [form, depth_ratio] = GetParam();
  const Pose truth =
      MakePose(ExpSO3(Eigen::Vector3d(0.01, -0.02, 0.005)), Eigen::Vector3d(0.02, -0.01, 0.03));
  const SyntheticFeatures features = Features(truth, depth_ratio, 0.0, 600, 11);
  ASSERT_GT(features.projected, 100);
  const PoseEstimate estimate = EstimatePose(kK, features.matches, Options(form));
  EXPECT_LT(RotationError(estimate.current_from_reference, truth), 1e-9) << estimate.message;
  if (depth_ratio == 0.0) {
    EXPECT_EQ(estimate.status, OdometryStatus::kScaleUnobservable) << estimate.message;
    EXPECT_NEAR(estimate.current_from_reference.translation().norm(), 1.0, 1e-12);
    const Eigen::Vector3d direction = truth.translation().normalized();
    EXPECT_LT((estimate.current_from_reference.translation() - direction).norm(), 1e-9);
  } else {
    ASSERT_TRUE(estimate.ok()) << estimate.message;
    EXPECT_LT(TranslationError(estimate.current_from_reference, truth), 1e-9);
    EXPECT_EQ(estimate.depth_inliers + estimate.bearing_inliers, features.projected);
    EXPECT_LT(estimate.rms_error_px, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(FormsAndDepth, ExactRecovery,
                         ::testing::Combine(::testing::Values(ResidualForm::kDemo,
                                                              ResidualForm::kMl),
                                            ::testing::Values(0.0, 0.2, 1.0)));

// Without RANSAC the solve starts at x0 = 0 as in the thesis and still converges.
TEST(EstimatePose, ThesisStartAtZeroConverges) {
  const Pose truth = SimultaneousMotion(0.005, 0.005);
  const SyntheticFeatures features = Features(truth, 0.2, 0.0, 600, 12);
  for (ResidualForm form : {ResidualForm::kDemo, ResidualForm::kMl}) {
    EstimatorOptions options = Options(form);
    options.ransac = false;
    const PoseEstimate estimate = EstimatePose(kK, features.matches, options);
    ASSERT_TRUE(estimate.ok()) << estimate.message;
    EXPECT_LT(TranslationError(estimate.current_from_reference, truth), 1e-9);
    EXPECT_LT(RotationError(estimate.current_from_reference, truth), 1e-9);
  }
}

// With noise the error stays within a few standard deviations of the reported covariance.
TEST(EstimatePose, NoisyEstimateAgreesWithItsCovariance) {
  const Pose truth = SimultaneousMotion(0.01, 0.01);
  const SyntheticFeatures features = Features(truth, 0.5, 1.0, 1000, 13);
  const PoseEstimate estimate = EstimatePose(kK, features.matches, Options(ResidualForm::kMl));
  ASSERT_TRUE(estimate.ok()) << estimate.message;
  const Eigen::Vector3d dt = estimate.current_from_reference.translation() - truth.translation();
  const Eigen::Vector3d dr =
      LogSO3(estimate.current_from_reference.linear() * truth.linear().transpose());
  Vector6d error;
  error << dt, dr;
  const double mahalanobis = error.dot(estimate.covariance.inverse() * error);
  EXPECT_LT(mahalanobis, 22.5);  // chi^2(6) at 0.999
  EXPECT_GT(estimate.covariance(0, 0), 0.0);
  EXPECT_NEAR(estimate.rms_error_px, std::sqrt(2.0), 0.3);  // both images carry 1 px noise
}

// RANSAC removes gross mismatches in both sets.
TEST(EstimatePose, RejectsOutliers) {
  const Pose truth = SimultaneousMotion(0.01, 0.005);
  SyntheticFeatures features = Features(truth, 0.5, 0.5, 1000, 14);
  DeterministicRandom random(15);
  int outliers = 0;
  for (size_t i = 0; i < features.matches.with_depth.size(); i += 5, ++outliers) {
    features.matches.with_depth[i].current_pixel = {random.Uniform(0, 2047),
                                                    random.Uniform(0, 1087)};
  }
  for (size_t i = 0; i < features.matches.without_depth.size(); i += 5, ++outliers) {
    features.matches.without_depth[i].current_pixel = {random.Uniform(0, 2047),
                                                       random.Uniform(0, 1087)};
  }
  for (ResidualForm form : {ResidualForm::kDemo, ResidualForm::kMl}) {
    const PoseEstimate estimate = EstimatePose(kK, features.matches, Options(form));
    ASSERT_TRUE(estimate.ok()) << estimate.message;
    EXPECT_LT(TranslationError(estimate.current_from_reference, truth), 2e-3)
        << ResidualFormName(form);
    EXPECT_LT(RotationError(estimate.current_from_reference, truth), 5e-4);
    EXPECT_LE(estimate.depth_inliers + estimate.bearing_inliers,
              features.projected - outliers + 10);
  }
}

// Acceptance 6 (correspondence level): a status, never a crash or a silent zero motion.
TEST(EstimatePose, FewerThanSixMatchesIsTooFew) {
  const SyntheticFeatures features = Features(SimultaneousMotion(0.01, 0.01), 1.0, 0.0, 600, 16);
  Correspondences five;
  five.with_depth.assign(features.matches.with_depth.begin(),
                         features.matches.with_depth.begin() + 5);
  const PoseEstimate estimate = EstimatePose(kK, five, Options(ResidualForm::kMl));
  EXPECT_EQ(estimate.status, OdometryStatus::kTooFewMatches);
  EXPECT_FALSE(estimate.message.empty());
}

TEST(EstimatePose, NanDepthIsInvalidInput) {
  SyntheticFeatures features = Features(SimultaneousMotion(0.01, 0.01), 1.0, 0.0, 600, 17);
  features.matches.with_depth[3].reference_point.z() = std::numeric_limits<double>::quiet_NaN();
  const PoseEstimate estimate = EstimatePose(kK, features.matches, Options(ResidualForm::kMl));
  EXPECT_EQ(estimate.status, OdometryStatus::kInvalidInput);
  EXPECT_NE(estimate.message.find("NaN"), std::string::npos);
}

TEST(EstimatePose, AllPointsAtOneFarDepthAreDegenerate) {
  // Every point at 2 km: the translation is not observable at 1 px noise.
  DeterministicRandom random(18);
  const Pose truth = SimultaneousMotion(0.01, 0.001);
  Correspondences matches;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p(random.Uniform(-1800, 1800), random.Uniform(-900, 900), 2000.0);
    const std::optional<Eigen::Vector2d> u = PhotonfocusPinhole().Project(truth * p);
    ASSERT_TRUE(u.has_value());
    matches.with_depth.push_back({p, *u + Eigen::Vector2d(random.Normal(), random.Normal())});
  }
  for (ResidualForm form : {ResidualForm::kDemo, ResidualForm::kMl}) {
    const PoseEstimate estimate = EstimatePose(kK, matches, Options(form));
    EXPECT_EQ(estimate.status, OdometryStatus::kDegenerate) << estimate.message;
  }
}

// The residuals SolvePose minimises, written out without Ceres or MlBatchCost, for
// reference_pixel_sigma = 0 (the whitening of M34 is then 1 / sigma) and no loss. kMl: the
// reprojection error (M34) per depth match and the signed Sampson distance (M35) over
// sigma / sqrt(2) per bearing match; kDemo: thesis eqs. 3.8-3.9 and 3.11.
Eigen::VectorXd IndependentResiduals(const Correspondences& matches, const Pose& pose,
                                     const SolverOptions& options) {
  const Eigen::Matrix3d kinv = kK.inverse();
  const bool ml = options.residuals == ResidualForm::kMl;
  std::vector<double> r;
  for (const DepthCorrespondence& m : matches.with_depth) {
    const Eigen::Vector3d q = pose * m.reference_point;
    const Eigen::Vector3d h = kK * q;
    const Eigen::Vector3d ray = kinv * m.current_pixel.homogeneous();
    r.push_back(ml ? (h.x() / h.z() - m.current_pixel.x()) / options.pixel_sigma
                   : q.x() - ray.x() / ray.z() * q.z());
    r.push_back(ml ? (h.y() / h.z() - m.current_pixel.y()) / options.pixel_sigma
                   : q.y() - ray.y() / ray.z() * q.z());
  }
  const Eigen::Matrix3d f = kinv.transpose() * Hat(pose.translation()) * pose.linear() * kinv;
  for (const BearingCorrespondence& m : matches.without_depth) {
    const Eigen::Vector3d xr = m.reference_pixel.homogeneous();
    const Eigen::Vector3d xc = m.current_pixel.homogeneous();
    const Eigen::Vector3d fx = f * xr;
    const Eigen::Vector3d ftx = f.transpose() * xc;
    const double sampson =
        xc.dot(fx) / std::sqrt(fx.head<2>().squaredNorm() + ftx.head<2>().squaredNorm());
    r.push_back(ml ? sampson / (options.pixel_sigma / std::sqrt(2.0))
                   : pose.translation().cross(kinv * xc).dot(pose.linear() * (kinv * xr)));
  }
  return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

// Central differences in the tangent space [t; delta] of the solver, R <- Exp(delta) R.
Eigen::MatrixXd FiniteDifferenceJacobian(const Correspondences& matches, const Pose& pose,
                                         const SolverOptions& options) {
  constexpr double kStep = 1e-6;  // m and rad
  const auto perturbed = [&](int k, double h) {
    Vector6d d = Vector6d::Zero();
    d[k] = h;
    return IndependentResiduals(
        matches, MakePose(ExpSO3(d.tail<3>()) * pose.linear(), pose.translation() + d.head<3>()),
        options);
  };
  Eigen::MatrixXd j(IndependentResiduals(matches, pose, options).size(), 6);
  for (int k = 0; k < 6; ++k) {
    j.col(k) = (perturbed(k, kStep) - perturbed(k, -kStep)) / (2.0 * kStep);
  }
  return j;
}

class CovarianceTest : public ::testing::TestWithParam<ResidualForm> {};

// M36 against an independent computation: s^2 (J^T J)^-1 with J by finite differences of
// the residuals above and s^2 = |r|^2 / (m - 6), at the solver's solution.
TEST_P(CovarianceTest, MatchesFiniteDifferencesOfTheResiduals) {
  const Pose truth = SimultaneousMotion(0.01, 0.01);
  const SyntheticFeatures features = Features(truth, 0.5, 1.0, 300, 21);
  SolverOptions options;
  options.residuals = GetParam();
  options.loss = RobustLoss::kNone;
  options.reference_pixel_sigma = 0.0;
  options.bearing_only_below_depth_matches = 0;  // the bearing matches enter the solve
  const PoseEstimate estimate = SolvePose(kK, features.matches, truth, options);
  ASSERT_TRUE(estimate.ok()) << estimate.message;
  ASSERT_GT(estimate.bearing_inliers, 50);
  const Pose& solution = estimate.current_from_reference;
  const Eigen::VectorXd r = IndependentResiduals(features.matches, solution, options);
  const Eigen::MatrixXd j = FiniteDifferenceJacobian(features.matches, solution, options);
  const double s2 = r.squaredNorm() / static_cast<double>(r.size() - 6);
  const Matrix6d expected = s2 * (j.transpose() * j).inverse();
  EXPECT_NEAR(2.0 * estimate.final_cost, r.squaredNorm(), 1e-9 * r.squaredNorm());
  for (int a = 0; a < 6; ++a) {
    for (int b = 0; b < 6; ++b) {
      const double scale = std::sqrt(expected(a, a) * expected(b, b));
      EXPECT_NEAR(estimate.covariance(a, b), expected(a, b), 1e-6 * scale) << a << ", " << b;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Forms, CovarianceTest,
                         ::testing::Values(ResidualForm::kDemo, ResidualForm::kMl));

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Defaults, the session's kDemo and the SNR study's infinite sigma limits (sim/snr_study.cc)
// are valid.
TEST(SolverOptions, DefaultsAndUsedValuesAreValid) {
  SolverOptions options;
  EXPECT_TRUE(options.Validate().ok()) << options.Validate().message();
  options.residuals = ResidualForm::kDemo;
  options.reference_pixel_sigma = 0.0;
  options.max_translation_sigma = kInf;
  options.max_rotation_sigma = kInf;
  EXPECT_TRUE(options.Validate().ok()) << options.Validate().message();
  EXPECT_TRUE(EstimatorOptions{}.Validate().ok());
}

template <typename Options>
struct OptionCase {
  void (*set)(Options*);
  const char* message;
};

TEST(SolverOptions, EveryCheckNamesItsField) {
  const std::vector<OptionCase<SolverOptions>> cases = {
      {[](SolverOptions* o) { o->residuals = static_cast<ResidualForm>(7); },
       "residuals must be kDemo or kMl, got 7"},
      {[](SolverOptions* o) { o->loss = static_cast<RobustLoss>(9); },
       "loss must be kNone, kHuber or kCauchy, got 9"},
      {[](SolverOptions* o) { o->pixel_sigma = 0.0; }, "pixel_sigma must be > 0, got 0"},
      {[](SolverOptions* o) { o->pixel_sigma = kInf; }, "pixel_sigma must be finite, got inf"},
      {[](SolverOptions* o) { o->reference_pixel_sigma = -1.0; },
       "reference_pixel_sigma must be >= 0 and finite, got -1"},
      {[](SolverOptions* o) { o->loss_scale = 0.0; }, "loss_scale must be > 0, got 0"},
      {[](SolverOptions* o) { o->function_tolerance = -1.0; },
       "function_tolerance must be >= 0 and finite, got -1"},
      {[](SolverOptions* o) { o->gradient_tolerance = kNaN; },
       "gradient_tolerance must be >= 0 and finite, got nan"},
      {[](SolverOptions* o) { o->parameter_tolerance = kInf; },
       "parameter_tolerance must be >= 0 and finite, got inf"},
      {[](SolverOptions* o) { o->max_iterations = 0; }, "max_iterations must be >= 1, got 0"},
      {[](SolverOptions* o) { o->bearing_only_below_depth_matches = -1; },
       "bearing_only_below_depth_matches must be >= 0, got -1"},
      {[](SolverOptions* o) { o->min_matches = 0; }, "min_matches must be >= 1, got 0"},
      {[](SolverOptions* o) { o->min_depth_matches = 0; }, "min_depth_matches must be >= 1, got 0"},
      {[](SolverOptions* o) { o->max_translation_sigma = 0.0; },
       "max_translation_sigma must be > 0, got 0"},
      {[](SolverOptions* o) { o->max_rotation_sigma = kNaN; },
       "max_rotation_sigma must be > 0, got nan"},
  };
  for (const OptionCase<SolverOptions>& c : cases) {
    SolverOptions options;
    c.set(&options);
    const Status status = options.Validate();
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(status.message(), c.message);
  }
}

TEST(EstimatorOptions, EveryCheckNamesItsField) {
  const std::vector<OptionCase<EstimatorOptions>> cases = {
      {[](EstimatorOptions* o) { o->solver.pixel_sigma = 0.0; },
       "solver.pixel_sigma must be > 0, got 0"},
      {[](EstimatorOptions* o) { o->ransac_confidence = 1.0; },
       "ransac_confidence must lie in (0, 1), got 1"},
      {[](EstimatorOptions* o) { o->min_inlier_ratio = 1.5; },
       "min_inlier_ratio must lie in [0, 1], got 1.5"},
      {[](EstimatorOptions* o) { o->ransac_threshold_px = -3.0; },
       "ransac_threshold_px must be > 0, got -3"},
      {[](EstimatorOptions* o) { o->ransac_iterations = 0; },
       "ransac_iterations must be >= 1, got 0"},
      {[](EstimatorOptions* o) { o->inlier_threshold_sigma = kInf; },
       "inlier_threshold_sigma must be finite, got inf"},
      {[](EstimatorOptions* o) { o->refine_rounds = -1; }, "refine_rounds must be >= 0, got -1"},
      {[](EstimatorOptions* o) { o->min_inliers = -1; }, "min_inliers must be >= 0, got -1"},
  };
  for (const OptionCase<EstimatorOptions>& c : cases) {
    EstimatorOptions options;
    c.set(&options);
    EXPECT_EQ(options.Validate().message(), c.message);
  }
}

// pixel_sigma = 0 used to divide by zero in the whitening; the public entries return the
// error instead, before any arithmetic.
TEST(SolvePose, ZeroPixelSigmaIsInvalidInput) {
  const SyntheticFeatures features = Features(SimultaneousMotion(0.01, 0.01), 0.5, 1.0, 300, 19);
  EstimatorOptions options;
  options.solver.pixel_sigma = 0.0;
  const PoseEstimate solved = SolvePose(kK, features.matches, Pose::Identity(), options.solver);
  EXPECT_EQ(solved.status, OdometryStatus::kInvalidInput);
  EXPECT_EQ(solved.message, "pixel_sigma must be > 0, got 0");
  EXPECT_EQ(solved.depth_matches, static_cast<int>(features.matches.with_depth.size()));
  EXPECT_TRUE(solved.covariance.isZero(0.0));
  const PoseEstimate estimated = EstimatePose(kK, features.matches, options);
  EXPECT_EQ(estimated.status, OdometryStatus::kInvalidInput);
  EXPECT_EQ(estimated.message, "solver.pixel_sigma must be > 0, got 0");
  for (const PoseEstimate& e : EstimateRun(kK, {features.matches}, options)) {
    EXPECT_EQ(e.message, "solver.pixel_sigma must be > 0, got 0");
  }
}

TEST(EstimateRun, ParallelDeterministicAndFallsBackToThePreviousWaypoint) {
  std::vector<Correspondences> waypoints;
  std::vector<Pose> truth;
  for (int i = 0; i < 6; ++i) {
    truth.push_back(SimultaneousMotion(0.001 * (i + 1), 0.001 * (i + 1)));
    waypoints.push_back(Features(truth.back(), 0.5, 1.0, 500, 100 + i).matches);
  }
  waypoints[3].with_depth.resize(2);  // waypoint 3 fails: too few matches
  waypoints[3].without_depth.resize(2);
  waypoints[4].with_depth[0].reference_point.x() = std::numeric_limits<double>::infinity();
  const EstimatorOptions options = Options(ResidualForm::kMl);
  const std::vector<PoseEstimate> run = EstimateRun(kK, waypoints, options);
  const std::vector<PoseEstimate> again = EstimateRun(kK, waypoints, options);
  ASSERT_EQ(run.size(), 6u);
  for (size_t i = 0; i < run.size(); ++i) {
    EXPECT_TRUE(run[i].current_from_reference.matrix() == again[i].current_from_reference.matrix());
  }
  for (int i : {0, 1, 2, 5}) {
    EXPECT_TRUE(run[i].ok()) << run[i].message;
    EXPECT_FALSE(run[i].fallback);
    EXPECT_LT(TranslationError(run[i].current_from_reference, truth[i]),
              5.0 * std::sqrt(run[i].covariance.topLeftCorner<3, 3>().trace()));
  }
  EXPECT_EQ(run[3].status, OdometryStatus::kTooFewMatches);
  EXPECT_TRUE(run[3].fallback);
  EXPECT_EQ(run[3].fallback_source, 2);
  EXPECT_TRUE(run[3].current_from_reference.matrix() == run[2].current_from_reference.matrix());
  EXPECT_EQ(run[4].status, OdometryStatus::kInvalidInput);
  EXPECT_TRUE(run[4].fallback);
  EXPECT_EQ(run[4].fallback_source, 2);
}

TEST(ApplyFallback, FirstWaypointFailureHasNothingToFallBackTo) {
  std::vector<PoseEstimate> run(2);
  run[0].status = OdometryStatus::kTooFewMatches;
  run[1].status = OdometryStatus::kTooFewMatches;
  ApplyFallback(&run);
  EXPECT_FALSE(run[0].fallback);
  EXPECT_FALSE(run[1].fallback);
}

}  // namespace
}  // namespace vilc
