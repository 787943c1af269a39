#include "vilc/odometry/pose_solver.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/sphere_manifold.h>
#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "vilc/geometry/so3.h"
#include "vilc/odometry/residuals.h"
#include "vilc/util/status.h"

namespace vilc {
namespace {

using odometry_internal::DemoDepthResidual;
using odometry_internal::DemoEpipolarResidual;
using odometry_internal::MlBatchCost;
using odometry_internal::ReprojectionSqrtInformation;
using odometry_internal::ReprojectionTerm;
using odometry_internal::RotationVectorManifold;
using odometry_internal::SampsonTerm;

Eigen::Vector3d Ray(const Eigen::Matrix3d& kinv, const Eigen::Vector2d& pixel) {
  const Eigen::Vector3d ray = kinv * Eigen::Vector3d(pixel.x(), pixel.y(), 1.0);
  return ray / ray.z();
}

Eigen::Vector2d ProjectPinhole(const Eigen::Matrix3d& k, const Eigen::Vector3d& point) {
  const Eigen::Vector3d h = k * point;
  return h.head<2>() / h.z();
}

ceres::LossFunction* MakeLoss(RobustLoss loss, double scale) {
  switch (loss) {
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(scale);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(scale);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

Status ValidateCameraMatrix(const Eigen::Matrix3d& k) {
  if (!k.allFinite() || !(k(0, 0) > 0.0) || !(k(1, 1) > 0.0) || k(1, 0) != 0.0 || k(2, 0) != 0.0 ||
      k(2, 1) != 0.0 || k(2, 2) != 1.0) {
    return InvalidArgument("the camera matrix is not [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  }
  return Status::Ok();
}

Status ValidateMatches(const Correspondences& matches) {
  for (size_t i = 0; i < matches.with_depth.size(); ++i) {
    const DepthCorrespondence& m = matches.with_depth[i];
    if (!m.reference_point.allFinite() || !m.current_pixel.allFinite()) {
      return InvalidArgument("match {} with depth is not finite (NaN depth or pixel)", i);
    }
    if (!(m.reference_point.z() > 0.0)) {
      return InvalidArgument("match {} with depth lies at depth {} <= 0", i, m.reference_point.z());
    }
  }
  for (size_t i = 0; i < matches.without_depth.size(); ++i) {
    const BearingCorrespondence& m = matches.without_depth[i];
    if (!m.reference_pixel.allFinite() || !m.current_pixel.allFinite()) {
      return InvalidArgument("match {} without depth is not finite", i);
    }
  }
  return Status::Ok();
}

PoseEstimate Failed(OdometryStatus status, std::string message, const Correspondences& matches) {
  PoseEstimate estimate;
  estimate.status = status;
  estimate.message = std::move(message);
  estimate.depth_matches = static_cast<int>(matches.with_depth.size());
  estimate.bearing_matches = static_cast<int>(matches.without_depth.size());
  return estimate;
}

// Pixel errors of the inliers at the solution.
void FillErrorStatistics(const Eigen::Matrix3d& k, const Correspondences& matches,
                         const std::vector<bool>& inlier, PoseEstimate* estimate) {
  std::vector<double> errors;
  const size_t m = matches.with_depth.size();
  for (size_t i = 0; i < m; ++i) {
    if (inlier[i]) {
      errors.push_back(
          ReprojectionErrorPx(k, estimate->current_from_reference, matches.with_depth[i]));
    }
  }
  for (size_t i = 0; i < matches.without_depth.size(); ++i) {
    if (inlier[m + i]) {
      errors.push_back(
          SampsonErrorPx(k, estimate->current_from_reference, matches.without_depth[i]));
    }
  }
  if (errors.empty()) {
    return;
  }
  double sum = 0.0;
  for (double e : errors) {
    sum += e * e;
  }
  estimate->rms_error_px = std::sqrt(sum / static_cast<double>(errors.size()));
  estimate->max_error_px = *std::max_element(errors.begin(), errors.end());
  std::nth_element(errors.begin(), errors.begin() + static_cast<long>(errors.size() / 2),
                   errors.end());
  estimate->median_error_px = errors[errors.size() / 2];
}

// The depth matches seen as bearing matches (their reference pixel is the projection of
// the reference point), for problems without enough depth to fix the scale.
Correspondences WithoutScale(const Eigen::Matrix3d& k, const Correspondences& matches,
                             const std::vector<bool>& inlier, std::vector<bool>* new_inlier) {
  Correspondences out;
  new_inlier->clear();
  const size_t m = matches.with_depth.size();
  for (size_t i = 0; i < m; ++i) {
    out.without_depth.push_back({ProjectPinhole(k, matches.with_depth[i].reference_point),
                                 matches.with_depth[i].current_pixel});
    new_inlier->push_back(inlier[i]);
  }
  for (size_t i = 0; i < matches.without_depth.size(); ++i) {
    out.without_depth.push_back(matches.without_depth[i]);
    new_inlier->push_back(inlier[m + i]);
  }
  return out;
}

// Option checks; each message names the field and the value.
Status CheckPositive(const char* field, double value) {
  if (!(value > 0.0)) {
    return InvalidArgument("{} must be > 0, got {}", field, value);
  }
  return Status::Ok();
}

Status CheckPositiveFinite(const char* field, double value) {
  if (Status s = CheckPositive(field, value); !s.ok()) {
    return s;
  }
  if (!std::isfinite(value)) {
    return InvalidArgument("{} must be finite, got {}", field, value);
  }
  return Status::Ok();
}

Status CheckNonNegativeFinite(const char* field, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    return InvalidArgument("{} must be >= 0 and finite, got {}", field, value);
  }
  return Status::Ok();
}

Status CheckAtLeast(const char* field, int value, int minimum) {
  if (value < minimum) {
    return InvalidArgument("{} must be >= {}, got {}", field, minimum, value);
  }
  return Status::Ok();
}

// The first failed check, or ok.
Status FirstFailure(std::initializer_list<Status> checks) {
  for (const Status& s : checks) {
    if (!s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

}  // namespace

const char* ResidualFormName(ResidualForm form) {
  return form == ResidualForm::kDemo ? "demo" : "ml";
}

Status SolverOptions::Validate() const {
  if (residuals != ResidualForm::kDemo && residuals != ResidualForm::kMl) {
    return InvalidArgument("residuals must be kDemo or kMl, got {}", static_cast<int>(residuals));
  }
  if (loss != RobustLoss::kNone && loss != RobustLoss::kHuber && loss != RobustLoss::kCauchy) {
    return InvalidArgument("loss must be kNone, kHuber or kCauchy, got {}", static_cast<int>(loss));
  }
  return FirstFailure({
      CheckPositiveFinite("pixel_sigma", pixel_sigma),
      CheckNonNegativeFinite("reference_pixel_sigma", reference_pixel_sigma),
      CheckPositiveFinite("loss_scale", loss_scale),
      CheckNonNegativeFinite("function_tolerance", function_tolerance),
      CheckNonNegativeFinite("gradient_tolerance", gradient_tolerance),
      CheckNonNegativeFinite("parameter_tolerance", parameter_tolerance),
      CheckAtLeast("max_iterations", max_iterations, 1),
      CheckAtLeast("bearing_only_below_depth_matches", bearing_only_below_depth_matches, 0),
      CheckAtLeast("min_matches", min_matches, 1),
      CheckAtLeast("min_depth_matches", min_depth_matches, 1),
      CheckPositive("max_translation_sigma", max_translation_sigma),
      CheckPositive("max_rotation_sigma", max_rotation_sigma),
  });
}

Status EstimatorOptions::Validate() const {
  if (Status s = solver.Validate(); !s.ok()) {
    return InvalidArgument("solver.{}", s.message());
  }
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    return InvalidArgument("ransac_confidence must lie in (0, 1), got {}", ransac_confidence);
  }
  if (!(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0)) {
    return InvalidArgument("min_inlier_ratio must lie in [0, 1], got {}", min_inlier_ratio);
  }
  return FirstFailure({
      CheckPositiveFinite("ransac_threshold_px", ransac_threshold_px),
      CheckAtLeast("ransac_iterations", ransac_iterations, 1),
      CheckPositiveFinite("inlier_threshold_sigma", inlier_threshold_sigma),
      CheckAtLeast("refine_rounds", refine_rounds, 0),
      CheckAtLeast("min_inliers", min_inliers, 0),
  });
}

double ReprojectionErrorPx(const Eigen::Matrix3d& camera_matrix, const Pose& current_from_reference,
                           const DepthCorrespondence& match) {
  const Eigen::Vector3d q = current_from_reference * match.reference_point;
  if (!(q.z() > 0.0)) {
    return std::numeric_limits<double>::infinity();
  }
  return (ProjectPinhole(camera_matrix, q) - match.current_pixel).norm();
}

double SampsonErrorPx(const Eigen::Matrix3d& camera_matrix, const Pose& current_from_reference,
                      const BearingCorrespondence& match) {
  const Eigen::Matrix3d kinv = camera_matrix.inverse();
  const Eigen::Matrix3d f = kinv.transpose() * Hat(current_from_reference.translation()) *
                            current_from_reference.linear() * kinv;
  const Eigen::Vector3d xr(match.reference_pixel.x(), match.reference_pixel.y(), 1.0);
  const Eigen::Vector3d xc(match.current_pixel.x(), match.current_pixel.y(), 1.0);
  const Eigen::Vector3d fx = f * xr;
  const Eigen::Vector3d ftx = f.transpose() * xc;
  const double d = fx.head<2>().squaredNorm() + ftx.head<2>().squaredNorm();
  if (!(d > 0.0)) {
    return 0.0;
  }
  return std::abs(xc.dot(fx)) / std::sqrt(d);
}

namespace {

// A translation this short is none (m): no direction for a scale-free start.
constexpr double kZeroTranslation = 1e-12;
// kMl whitens each reprojection residual with its covariance at the current pose: at the
// start, then at the first solution, so at most this many solves.
constexpr int kWhiteningPasses = 2;
// The whitening depends on the pose through G (about |dt| / z + |dtheta|): a solution this
// close to the pose it was computed at changes the weights by less than 1 %, and the
// second pass is skipped.
constexpr double kWhiteningTranslationChange = 1e-3;  // m
constexpr double kWhiteningRotationChange = 1e-2;     // rad
// J^T J counts as singular when its smallest eigenvalue is below this share of its largest.
constexpr double kMinInformationRatio = 1e-14;

// SolvePose step 1: which matches enter the problem.
struct ProblemSelection {
  std::vector<bool> inlier;  // the caller's flags (D first, then N); all when none are given
  int depth_used = 0;        // inliers with depth
  int used = 0;              // all inliers
  // Too little depth (fewer than min_depth_matches): the scale of t is not observable. The
  // problem is then R and the direction of t, |t| = 1, with every match as a bearing match.
  bool scale_free = false;
  Correspondences scale_free_matches;
  std::vector<bool> scale_free_inlier;
  // The inliers that enter the solve: with enough depth the matches without depth stay out
  // of a kMl solve (SolverOptions::bearing_only_below_depth_matches).
  std::vector<bool> solve_inlier;
  int solve_used = 0;

  const Correspondences& Matches(const Correspondences& matches) const {
    return scale_free ? scale_free_matches : matches;
  }
  const std::vector<bool>& Inlier() const { return scale_free ? scale_free_inlier : solve_inlier; }
};

// Counts the inliers, and selects the problem when there are at least min_matches.
ProblemSelection SelectMatches(const Eigen::Matrix3d& k, const Correspondences& matches,
                               const SolverOptions& options, const std::vector<bool>& is_inlier) {
  ProblemSelection s;
  const size_t total = matches.with_depth.size() + matches.without_depth.size();
  VILC_CHECK(is_inlier.empty() || is_inlier.size() == total, "{} inlier flags for {} matches",
             is_inlier.size(), total);
  s.inlier = is_inlier.empty() ? std::vector<bool>(total, true) : is_inlier;
  for (size_t i = 0; i < matches.with_depth.size(); ++i) {
    s.depth_used += s.inlier[i] ? 1 : 0;
  }
  s.used = static_cast<int>(std::count(s.inlier.begin(), s.inlier.end(), true));
  if (s.used < options.min_matches) {
    return s;
  }
  s.scale_free = s.depth_used < options.min_depth_matches;
  if (s.scale_free) {
    s.scale_free_matches = WithoutScale(k, matches, s.inlier, &s.scale_free_inlier);
  }
  s.solve_inlier = s.inlier;
  const bool without_bearing = options.residuals == ResidualForm::kMl && !s.scale_free &&
                               options.bearing_only_below_depth_matches > 0 &&
                               s.depth_used >= options.bearing_only_below_depth_matches;
  if (without_bearing) {
    std::fill(s.solve_inlier.begin() + static_cast<std::ptrdiff_t>(matches.with_depth.size()),
              s.solve_inlier.end(), false);
  }
  s.solve_used = without_bearing ? s.depth_used : s.used;
  return s;
}

// SolvePose step 2: the start (t, theta) = `initial`, R = Exp(theta). The Sampson distance
// (M35) is undefined at t = 0 and jumps to its full size for any t != 0, so a kMl solve with
// bearing matches does not start there: the thesis form (whose M30 vanishes continuously)
// gives the start instead. A scale-free problem starts at t / |t|; false when t = 0 leaves
// it no direction.
bool StartPoint(const Eigen::Matrix3d& k, const Correspondences& matches, const Pose& initial,
                const SolverOptions& options, const ProblemSelection& s, Eigen::Vector3d* t,
                Eigen::Vector3d* theta) {
  *t = initial.translation();
  *theta = LogSO3(initial.linear());
  if (options.residuals == ResidualForm::kMl && !s.scale_free && s.solve_used > s.depth_used &&
      !(t->norm() > kZeroTranslation)) {
    SolverOptions demo = options;
    demo.residuals = ResidualForm::kDemo;
    const PoseEstimate start = SolvePose(k, matches, initial, demo, s.inlier);
    if (start.status == OdometryStatus::kOk || start.status == OdometryStatus::kDegenerate) {
      *t = start.current_from_reference.translation();
      *theta = LogSO3(start.current_from_reference.linear());
    }
  }
  if (s.scale_free) {
    if (!(t->norm() > kZeroTranslation)) {
      return false;
    }
    t->normalize();
  }
  return true;
}

// The noise of the residuals and the camera constants they use.
struct NoiseModel {
  Eigen::Matrix3d kinv;
  double f_mean = 0.0;  // px
  // A reprojection residual carries the noise of both images (M34).
  double sigma_reprojection = 0.0;
  // The Sampson distance (M35) is the first-order distance in the joint space of both pixels.
  double sigma_sampson = 0.0;
};

NoiseModel MakeNoiseModel(const Eigen::Matrix3d& k, const SolverOptions& options) {
  NoiseModel noise;
  noise.kinv = k.inverse();
  noise.f_mean = 0.5 * (k(0, 0) + k(1, 1));
  noise.sigma_reprojection = std::hypot(options.pixel_sigma, options.reference_pixel_sigma);
  noise.sigma_sampson = noise.sigma_reprojection / std::sqrt(2.0);
  return noise;
}

// The problem of the latest solve pass, and what the covariance needs of it afterwards. The
// parameter blocks are t and theta, R = Exp(theta) on RotationVectorManifold.
struct PoseProblem {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d theta = Eigen::Vector3d::Zero();
  // The problems do not own their losses: they live here, as long as `problem`.
  std::vector<std::unique_ptr<ceres::LossFunction>> losses;
  std::unique_ptr<ceres::Problem> problem;
  MlBatchCost* ml_cost = nullptr;  // kMl: owned by `problem`
  int residual_count = 0;
  ceres::Solver::Summary summary;
  int iterations = 0;         // over all passes
  double initial_cost = 0.0;  // of the first pass
};

// kDemo, one block per match: thesis eqs. 3.8-3.9 (M28) for D, whose robust loss scale is
// the pixel noise in the units of these residuals (normalised coordinates times depth), and
// eq. 3.11 (M30) for N, whose scale grows with |t|, so without a loss (RANSAC removed the
// outliers).
void AddDemoResiduals(const Correspondences& matches, const std::vector<bool>& inlier,
                      const SolverOptions& options, const NoiseModel& noise, PoseProblem* p) {
  for (size_t i = 0; i < matches.with_depth.size(); ++i) {
    if (!inlier[i]) {
      continue;
    }
    const DepthCorrespondence& m = matches.with_depth[i];
    auto* cost = new ceres::AutoDiffCostFunction<DemoDepthResidual, 2, 3, 3>(
        new DemoDepthResidual{m.reference_point, Ray(noise.kinv, m.current_pixel).head<2>(), 1.0});
    const double scale =
        options.loss_scale * noise.sigma_reprojection / noise.f_mean * m.reference_point.z();
    p->losses.emplace_back(MakeLoss(options.loss, scale));
    p->problem->AddResidualBlock(cost, p->losses.back().get(), p->t.data(), p->theta.data());
    p->residual_count += 2;
  }
  const size_t m_count = matches.with_depth.size();
  for (size_t i = 0; i < matches.without_depth.size(); ++i) {
    if (!inlier[m_count + i]) {
      continue;
    }
    const BearingCorrespondence& m = matches.without_depth[i];
    auto* cost =
        new ceres::AutoDiffCostFunction<DemoEpipolarResidual, 1, 3, 3>(new DemoEpipolarResidual{
            Ray(noise.kinv, m.reference_pixel), Ray(noise.kinv, m.current_pixel)});
    p->problem->AddResidualBlock(cost, nullptr, p->t.data(), p->theta.data());
    p->residual_count += 1;
  }
}

// kMl, every residual in one MlBatchCost with one loss object applied per term inside it:
// the reprojection residuals (M34) whitened with their covariance at `whitening_pose`,
// Sigma = sigma_cur^2 I + sigma_ref^2 G G^T (the reference point sits on the noisy
// reference ray; G is the derivative of the predicted pixel w.r.t. the reference pixel),
// and the Sampson distances (M35) divided by their noise.
void AddMlResiduals(const Eigen::Matrix3d& k, const Correspondences& matches,
                    const std::vector<bool>& inlier, const SolverOptions& options,
                    const NoiseModel& noise, const Pose& whitening_pose, PoseProblem* p) {
  ceres::LossFunction* loss = MakeLoss(options.loss, options.loss_scale);
  p->losses.emplace_back(loss);
  std::vector<ReprojectionTerm> reprojection_terms;
  std::vector<SampsonTerm> sampson_terms;
  reprojection_terms.reserve(matches.with_depth.size());
  sampson_terms.reserve(matches.without_depth.size());
  for (size_t i = 0; i < matches.with_depth.size(); ++i) {
    if (!inlier[i]) {
      continue;
    }
    const DepthCorrespondence& m = matches.with_depth[i];
    reprojection_terms.push_back(
        {m.reference_point, m.current_pixel,
         ReprojectionSqrtInformation(k, whitening_pose, m.reference_point, options.pixel_sigma,
                                     options.reference_pixel_sigma)});
    p->residual_count += 2;
  }
  const size_t m_count = matches.with_depth.size();
  for (size_t i = 0; i < matches.without_depth.size(); ++i) {
    if (inlier[m_count + i]) {
      const BearingCorrespondence& m = matches.without_depth[i];
      sampson_terms.push_back({m.reference_pixel, m.current_pixel, noise.sigma_sampson});
      p->residual_count += 1;
    }
  }
  p->ml_cost = new MlBatchCost(k, std::move(reprojection_terms), sampson_terms, loss,
                               MlBatchCost::Output::kSquareRoot);
  p->problem->AddResidualBlock(p->ml_cost, nullptr, p->t.data(), p->theta.data());
}

// Levenberg-Marquardt with the stopping criteria of thesis Table 3.3.
ceres::Solver::Options LevenbergMarquardtOptions(const SolverOptions& options) {
  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type = ceres::DENSE_QR;  // robust to a rank-deficient step
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  return solver_options;
}

// One solve: a new problem at the current (t, theta), whitened at `whitening_pose`.
void SolvePass(const Eigen::Matrix3d& k, const Correspondences& matches, const ProblemSelection& s,
               const SolverOptions& options, const NoiseModel& noise, const Pose& whitening_pose,
               PoseProblem* p) {
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  p->problem = std::make_unique<ceres::Problem>(problem_options);
  p->residual_count = 0;
  p->ml_cost = nullptr;
  if (options.residuals == ResidualForm::kDemo) {
    AddDemoResiduals(s.Matches(matches), s.Inlier(), options, noise, p);
  } else {
    AddMlResiduals(k, s.Matches(matches), s.Inlier(), options, noise, whitening_pose, p);
  }
  p->problem->SetManifold(p->theta.data(), new RotationVectorManifold);
  if (s.scale_free) {
    p->problem->SetManifold(p->t.data(), new ceres::SphereManifold<3>);
  }
  ceres::Solve(LevenbergMarquardtOptions(options), p->problem.get(), &p->summary);
}

// SolvePose step 3: the solve, in kWhiteningPasses passes for kMl (the whitening at the
// start, then at the first solution) and in one for kDemo and scale-free problems.
void Solve(const Eigen::Matrix3d& k, const Correspondences& matches, const ProblemSelection& s,
           const SolverOptions& options, PoseProblem* p) {
  const NoiseModel noise = MakeNoiseModel(k, options);
  const int passes = options.residuals == ResidualForm::kMl && !s.scale_free ? kWhiteningPasses : 1;
  for (int pass = 0; pass < passes; ++pass) {
    const Pose whitening_pose = MakePose(ExpSO3(p->theta), p->t);
    SolvePass(k, matches, s, options, noise, whitening_pose, p);
    p->iterations += static_cast<int>(p->summary.iterations.size()) - 1;
    if (pass == 0) {
      p->initial_cost = p->summary.initial_cost;
    }
    if (p->summary.termination_type != ceres::CONVERGENCE) {
      break;
    }
    const Pose solved = MakePose(ExpSO3(p->theta), p->t);
    if ((solved.translation() - whitening_pose.translation()).norm() <
            kWhiteningTranslationChange &&
        RotationAngle(solved.linear() * whitening_pose.linear().transpose()) <
            kWhiteningRotationChange) {
      break;
    }
  }
}

// The covariance of the tangent parameters at the solution, and the eigenvalue range of
// the information J^T J it comes from.
struct TangentCovariance {
  bool singular = false;
  double smallest = 0.0;
  double largest = 0.0;
  Eigen::MatrixXd covariance;  // [t; delta], or [t on the sphere (2); delta] when scale-free
};

// M36: s^2 (J^T J)^-1 with J the Jacobian of the residuals without the robust loss, taken
// in the tangent space of the manifolds (Problem::Evaluate), and s^2 = 2 cost / (m - n)
// the residual variance of m residuals and n parameters (1 without redundancy).
//
// By hand rather than with ceres::Covariance, which gives the same values at a higher
// cost. Measured against ceres::Covariance (DENSE_SVD and SPARSE_QR, no loss, the same s^2)
// on synthetic problems (Photonfocus pinhole, 1 px noise, 300-1000 matches, kMl and kDemo,
// 0-100 % with depth; 10 problems x 20 runs, interleaved in one run): the covariances
// agree to 2e-15 .. 1.4e-12 (relative, Frobenius), and to 2.5e-8 with 2 % of the matches
// with depth (cond(J^T J) eps); the covariance step takes 3.4-18x as long with
// ceres::Covariance (kMl, 1000 points, half with depth: 17-18 us against 62-104 us) and a whole
// SolvePose 1.2-10x (0.13-0.16 ms against 0.34-0.81 ms), as the Problem's destruction
// also takes longer after Covariance::Compute.
TangentCovariance ComputeTangentCovariance(PoseProblem* p) {
  ceres::Problem::EvaluateOptions evaluate_options;
  evaluate_options.apply_loss_function = false;
  if (p->ml_cost != nullptr) {
    p->ml_cost->set_apply_loss(false);
  }
  ceres::CRSMatrix crs;
  double cost = 0.0;
  p->problem->Evaluate(evaluate_options, &cost, nullptr, nullptr, &crs);
  Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int idx = crs.rows[r]; idx < crs.rows[r + 1]; ++idx) {
      jacobian(r, crs.cols[idx]) = crs.values[idx];
    }
  }
  const Eigen::MatrixXd information = jacobian.transpose() * jacobian;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(information);
  TangentCovariance out;
  out.largest = eigen.eigenvalues().maxCoeff();
  out.smallest = eigen.eigenvalues().minCoeff();
  const int residuals = p->residual_count;
  const double dof = std::max(1, residuals - static_cast<int>(information.rows()));
  const double s2 = residuals > information.rows() ? 2.0 * cost / dof : 1.0;
  out.singular = !(out.smallest > kMinInformationRatio * out.largest) || !(out.largest > 0.0);
  if (!out.singular) {
    out.covariance = s2 * information.inverse();
  }
  return out;
}

// SolvePose step 4: the estimate at the solution, with its pixel errors (of all inliers).
PoseEstimate MakeEstimate(const Eigen::Matrix3d& k, const Correspondences& matches,
                          const ProblemSelection& s, const PoseProblem& p) {
  PoseEstimate estimate;
  estimate.depth_matches = static_cast<int>(matches.with_depth.size());
  estimate.bearing_matches = static_cast<int>(matches.without_depth.size());
  estimate.depth_inliers = s.depth_used;
  estimate.bearing_inliers = s.used - s.depth_used;
  estimate.iterations = p.iterations;
  estimate.initial_cost = p.initial_cost;
  estimate.final_cost = p.summary.final_cost;
  estimate.current_from_reference = MakePose(ExpSO3(p.theta), p.t);
  FillErrorStatistics(k, matches, s.inlier, &estimate);
  return estimate;
}

// SolvePose step 5: the covariance and the status. kDegenerate when J^T J is singular or
// the standard deviation of t or R exceeds its limit; kScaleUnobservable (with the
// rotation's covariance only) for a scale-free problem.
void FinishEstimate(const SolverOptions& options, const ProblemSelection& s, PoseProblem* p,
                    PoseEstimate* estimate) {
  const TangentCovariance tangent = ComputeTangentCovariance(p);
  if (tangent.singular) {
    estimate->status = OdometryStatus::kDegenerate;
    estimate->message = fmt::format("the normal matrix is singular (eigenvalues {:.3g} .. {:.3g})",
                                    tangent.smallest, tangent.largest);
    return;
  }
  if (s.scale_free) {
    estimate->covariance.bottomRightCorner<3, 3>() = tangent.covariance.bottomRightCorner<3, 3>();
    estimate->status = OdometryStatus::kScaleUnobservable;
    estimate->message = fmt::format(
        "{} matches with depth (at least {} needed): rotation and direction of t only, |t| = 1",
        s.depth_used, options.min_depth_matches);
    return;
  }
  estimate->covariance = tangent.covariance;
  const double translation_sigma = std::sqrt(estimate->covariance.topLeftCorner<3, 3>().trace());
  const double rotation_sigma = std::sqrt(estimate->covariance.bottomRightCorner<3, 3>().trace());
  if (!(translation_sigma <= options.max_translation_sigma) ||
      !(rotation_sigma <= options.max_rotation_sigma)) {
    estimate->status = OdometryStatus::kDegenerate;
    estimate->message = fmt::format(
        "the estimate is not determined: sigma(t) = {:.3g} m (limit {:.3g}), sigma(R) = {:.3g} rad "
        "(limit {:.3g})",
        translation_sigma, options.max_translation_sigma, rotation_sigma,
        options.max_rotation_sigma);
    return;
  }
  estimate->status = OdometryStatus::kOk;
  estimate->message = fmt::format("converged in {} iterations", estimate->iterations);
}

}  // namespace

PoseEstimate SolvePose(const Eigen::Matrix3d& camera_matrix, const Correspondences& matches,
                       const Pose& initial, const SolverOptions& options,
                       const std::vector<bool>& is_inlier) {
  for (const Status& s :
       {options.Validate(), ValidateCameraMatrix(camera_matrix), ValidateMatches(matches)}) {
    if (!s.ok()) {
      return Failed(OdometryStatus::kInvalidInput, s.message(), matches);
    }
  }
  const ProblemSelection selection = SelectMatches(camera_matrix, matches, options, is_inlier);
  if (selection.used < options.min_matches) {
    return Failed(
        OdometryStatus::kTooFewMatches,
        fmt::format("{} matches, at least {} are needed", selection.used, options.min_matches),
        matches);
  }
  PoseProblem problem;
  if (!StartPoint(camera_matrix, matches, initial, options, selection, &problem.t,
                  &problem.theta)) {
    return Failed(OdometryStatus::kScaleUnobservable,
                  fmt::format("{} matches with depth (at least {} needed) and no translation "
                              "direction to start from",
                              selection.depth_used, options.min_depth_matches),
                  matches);
  }
  Solve(camera_matrix, matches, selection, options, &problem);
  PoseEstimate estimate = MakeEstimate(camera_matrix, matches, selection, problem);
  if (problem.summary.termination_type != ceres::CONVERGENCE || !problem.t.allFinite() ||
      !problem.theta.allFinite()) {
    estimate.status = OdometryStatus::kNoConvergence;
    estimate.message = fmt::format("the solver stopped after {} iterations: {}",
                                   estimate.iterations, problem.summary.message);
    return estimate;
  }
  FinishEstimate(options, selection, &problem, &estimate);
  return estimate;
}

namespace {

// P3P RANSAC runs on at least this many matches with depth (fewer go to the essential
// matrix); the five-point essential matrix needs five matches.
constexpr int kMinPnpMatches = 6;
constexpr size_t kMinEssentialMatches = 5;
// cv::recoverPose keeps points nearer than this (in units of |t| = 1): a far threshold,
// since the points of a small baseline lie far away.
constexpr double kRecoverPoseMaxDistance = 1e12;

struct Initialisation {
  bool ok = false;
  std::string message;
  Pose current_from_reference = Pose::Identity();
  std::vector<bool> inlier;
};

std::vector<cv::Point2d> ToCv(const std::vector<Eigen::Vector2d>& points) {
  std::vector<cv::Point2d> out;
  out.reserve(points.size());
  for (const Eigen::Vector2d& p : points) {
    out.emplace_back(p.x(), p.y());
  }
  return out;
}

// P3P RANSAC on the depth matches, then the bearing matches by their Sampson distance.
Initialisation InitialiseWithPnp(const Eigen::Matrix3d& k, const Correspondences& matches,
                                 const EstimatorOptions& options) {
  Initialisation init;
  std::vector<cv::Point3d> object;
  std::vector<Eigen::Vector2d> image;
  for (const DepthCorrespondence& m : matches.with_depth) {
    object.emplace_back(m.reference_point.x(), m.reference_point.y(), m.reference_point.z());
    image.push_back(m.current_pixel);
  }
  cv::Mat k_cv;
  cv::eigen2cv(k, k_cv);
  cv::Mat rvec;
  cv::Mat tvec;
  std::vector<int> inliers;
  bool found = false;
  try {
    found = cv::solvePnPRansac(object, ToCv(image), k_cv, cv::noArray(), rvec, tvec, false,
                               options.ransac_iterations,
                               static_cast<float>(options.ransac_threshold_px),
                               options.ransac_confidence, inliers, cv::SOLVEPNP_P3P);
  } catch (const cv::Exception& e) {
    init.message = fmt::format("PnP RANSAC failed: {}", e.what());
    return init;
  }
  if (!found || static_cast<int>(inliers.size()) < options.solver.min_depth_matches) {
    init.message = fmt::format("PnP RANSAC found {} inliers", inliers.size());
    return init;
  }
  Eigen::Vector3d r;
  Eigen::Vector3d tr;
  for (int i = 0; i < 3; ++i) {
    r[i] = rvec.at<double>(i);
    tr[i] = tvec.at<double>(i);
  }
  init.current_from_reference = MakePose(ExpSO3(r), tr);
  const size_t m = matches.with_depth.size();
  init.inlier.assign(m + matches.without_depth.size(), false);
  for (int i : inliers) {
    init.inlier[static_cast<size_t>(i)] = true;
  }
  for (size_t i = 0; i < matches.without_depth.size(); ++i) {
    init.inlier[m + i] = SampsonErrorPx(k, init.current_from_reference, matches.without_depth[i]) <
                         options.ransac_threshold_px;
  }
  init.ok = true;
  return init;
}

// Essential matrix RANSAC on all matches; the scale of t from the depth inliers by
// least squares on M28, which is linear in it.
Initialisation InitialiseWithEssential(const Eigen::Matrix3d& k, const Correspondences& matches,
                                       const EstimatorOptions& options) {
  Initialisation init;
  std::vector<Eigen::Vector2d> reference;
  std::vector<Eigen::Vector2d> current;
  for (const DepthCorrespondence& m : matches.with_depth) {
    reference.push_back(ProjectPinhole(k, m.reference_point));
    current.push_back(m.current_pixel);
  }
  for (const BearingCorrespondence& m : matches.without_depth) {
    reference.push_back(m.reference_pixel);
    current.push_back(m.current_pixel);
  }
  if (reference.size() < kMinEssentialMatches) {
    init.message = fmt::format("{} matches, the essential matrix needs {}", reference.size(),
                               kMinEssentialMatches);
    return init;
  }
  cv::Mat k_cv;
  cv::eigen2cv(k, k_cv);
  const std::vector<cv::Point2d> ref_cv = ToCv(reference);
  const std::vector<cv::Point2d> cur_cv = ToCv(current);
  cv::Mat mask;
  cv::Mat r_cv;
  cv::Mat t_cv;
  int good = 0;
  try {
    const cv::Mat e =
        cv::findEssentialMat(ref_cv, cur_cv, k_cv, cv::RANSAC, options.ransac_confidence,
                             options.ransac_threshold_px, mask);
    if (e.rows != 3 || e.cols != 3) {
      init.message = "no essential matrix found";
      return init;
    }
    good = cv::recoverPose(e, ref_cv, cur_cv, k_cv, r_cv, t_cv, kRecoverPoseMaxDistance, mask);
  } catch (const cv::Exception& ex) {
    init.message = fmt::format("essential matrix RANSAC failed: {}", ex.what());
    return init;
  }
  if (good < options.solver.min_matches) {
    init.message = fmt::format("essential matrix RANSAC found {} inliers", good);
    return init;
  }
  Eigen::Matrix3d r;
  Eigen::Vector3d direction;
  cv::cv2eigen(r_cv, r);
  cv::cv2eigen(t_cv, direction);
  init.inlier.assign(reference.size(), false);
  for (size_t i = 0; i < reference.size(); ++i) {
    init.inlier[i] = mask.at<uchar>(static_cast<int>(i)) != 0;
  }
  const Eigen::Matrix3d kinv = k.inverse();
  double num = 0.0;
  double den = 0.0;
  for (size_t i = 0; i < matches.with_depth.size(); ++i) {
    if (!init.inlier[i]) {
      continue;
    }
    const Eigen::Vector3d rp = r * matches.with_depth[i].reference_point;
    const Eigen::Vector3d ray = Ray(kinv, matches.with_depth[i].current_pixel);
    for (int row = 0; row < 2; ++row) {
      const double a = direction[row] - ray[row] * direction.z();
      const double b = rp[row] - ray[row] * rp.z();
      num += a * b;
      den += a * a;
    }
  }
  const double scale = den > 0.0 ? -num / den : 1.0;
  init.current_from_reference = MakePose(NearestRotation(r), scale * direction);
  init.ok = true;
  return init;
}

// Whitened pixel error below the threshold: reprojection for D (its covariance as in
// kMl), Sampson distance for N.
std::vector<bool> SelectInliers(const Eigen::Matrix3d& k, const Correspondences& matches,
                                const Pose& pose, const EstimatorOptions& options) {
  const SolverOptions& solver = options.solver;
  const double sigma_sampson =
      std::hypot(solver.pixel_sigma, solver.reference_pixel_sigma) / std::sqrt(2.0);
  std::vector<bool> inlier;
  inlier.reserve(matches.with_depth.size() + matches.without_depth.size());
  for (const DepthCorrespondence& m : matches.with_depth) {
    const Eigen::Vector3d q = pose * m.reference_point;
    if (!(q.z() > 0.0)) {
      inlier.push_back(false);
      continue;
    }
    const Eigen::Matrix2d l = odometry_internal::ReprojectionSqrtInformation(
        k, pose, m.reference_point, solver.pixel_sigma, solver.reference_pixel_sigma);
    inlier.push_back((l * (ProjectPinhole(k, q) - m.current_pixel)).norm() <
                     options.inlier_threshold_sigma);
  }
  for (const BearingCorrespondence& m : matches.without_depth) {
    inlier.push_back(SampsonErrorPx(k, pose, m) / sigma_sampson < options.inlier_threshold_sigma);
  }
  return inlier;
}

}  // namespace

PoseEstimate EstimatePose(const Eigen::Matrix3d& camera_matrix, const Correspondences& matches,
                          const EstimatorOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    return Failed(OdometryStatus::kInvalidInput, s.message(), matches);
  }
  if (Status s = ValidateCameraMatrix(camera_matrix); !s.ok()) {
    return Failed(OdometryStatus::kInvalidInput, s.message(), matches);
  }
  if (Status s = ValidateMatches(matches); !s.ok()) {
    return Failed(OdometryStatus::kInvalidInput, s.message(), matches);
  }
  const int total = static_cast<int>(matches.with_depth.size() + matches.without_depth.size());
  if (total < options.solver.min_matches) {
    return Failed(
        OdometryStatus::kTooFewMatches,
        fmt::format("{} matches, at least {} are needed", total, options.solver.min_matches),
        matches);
  }
  if (!options.ransac) {
    if (static_cast<int>(matches.with_depth.size()) >= options.solver.min_depth_matches) {
      return SolvePose(camera_matrix, matches, Pose::Identity(), options.solver);
    }
    // Without the scale the solve needs a translation direction to start from.
    const Initialisation init = InitialiseWithEssential(camera_matrix, matches, options);
    if (!init.ok) {
      return Failed(OdometryStatus::kTooFewMatches, init.message, matches);
    }
    return SolvePose(camera_matrix, matches, init.current_from_reference, options.solver);
  }
  Initialisation init;
  if (static_cast<int>(matches.with_depth.size()) >=
      std::max(kMinPnpMatches, options.solver.min_depth_matches)) {
    init = InitialiseWithPnp(camera_matrix, matches, options);
  }
  if (!init.ok) {
    const std::string pnp_message = init.message;
    init = InitialiseWithEssential(camera_matrix, matches, options);
    if (!init.ok && !pnp_message.empty()) {
      init.message = pnp_message + "; " + init.message;
    }
  }
  if (!init.ok) {
    PoseEstimate failed = Failed(OdometryStatus::kTooFewMatches, init.message, matches);
    return failed;
  }
  std::vector<bool> inlier =
      SelectInliers(camera_matrix, matches, init.current_from_reference, options);
  PoseEstimate estimate =
      SolvePose(camera_matrix, matches, init.current_from_reference, options.solver, inlier);
  for (int round = 0; round < options.refine_rounds && estimate.ok(); ++round) {
    std::vector<bool> refined =
        SelectInliers(camera_matrix, matches, estimate.current_from_reference, options);
    if (refined == inlier) {
      break;
    }
    inlier = std::move(refined);
    estimate =
        SolvePose(camera_matrix, matches, estimate.current_from_reference, options.solver, inlier);
  }
  const int inliers = estimate.depth_inliers + estimate.bearing_inliers;
  if (estimate.ok() && (inliers < options.min_inliers ||
                        inliers < options.min_inlier_ratio * static_cast<double>(total))) {
    estimate.status = OdometryStatus::kTooFewMatches;
    estimate.message =
        fmt::format("{} inliers of {} matches (at least {} and {:.0f} % needed)", inliers, total,
                    options.min_inliers, 100.0 * options.min_inlier_ratio);
  }
  return estimate;
}

void ApplyFallback(std::vector<PoseEstimate>* estimates) {
  for (size_t i = 0; i < estimates->size(); ++i) {
    PoseEstimate& e = (*estimates)[i];
    if (e.ok() || i == 0) {
      continue;
    }
    const PoseEstimate& previous = (*estimates)[i - 1];
    if (!previous.ok() && !previous.fallback) {
      continue;  // nothing to fall back to
    }
    e.current_from_reference = previous.current_from_reference;
    e.covariance = previous.covariance;
    e.fallback = true;
    e.fallback_source = previous.fallback ? previous.fallback_source : static_cast<int>(i - 1);
    e.message += fmt::format("; fallback: the estimate of waypoint {}", e.fallback_source);
  }
}

std::vector<PoseEstimate> EstimateRun(const Eigen::Matrix3d& camera_matrix,
                                      const std::vector<Correspondences>& waypoints,
                                      const EstimatorOptions& options) {
  std::vector<PoseEstimate> estimates(waypoints.size());
  tbb::parallel_for(size_t{0}, waypoints.size(), [&](size_t i) {
    estimates[i] = EstimatePose(camera_matrix, waypoints[i], options);
  });
  ApplyFallback(&estimates);
  return estimates;
}

}  // namespace vilc
