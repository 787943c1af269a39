#include "vilc/mapping/triangulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <utility>

#include <Eigen/Eigenvalues>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDegree = M_PI / 180.0;

// Gauss-Newton stops when the step is below this (m).
constexpr double kRefineStep = 1e-12;
// Levenberg-Marquardt damping relative to the diagonal of J^T J.
constexpr double kRefineDamping = 1e-6;
// A DLT solution (a unit 4-vector) with |w| below this is a point at infinity.
constexpr double kMinHomogeneousScale = 1e-12;

Eigen::Vector3d CameraCentre(const Pose& camera_from_world) {
  return -(camera_from_world.linear().transpose() * camera_from_world.translation());
}

// World direction of an observation's viewing ray.
Eigen::Vector3d RayDirection(const TrackView& v) {
  return (v.camera_from_world.linear().transpose() * v.ray).normalized();
}

double DirectionAngle(const TrackView& a, const TrackView& b) {
  const double c = std::clamp(RayDirection(a).dot(RayDirection(b)), -1.0, 1.0);
  return std::acos(c);
}

double Depth(const Pose& camera_from_world, const Eigen::Vector3d& point_in_world) {
  return (camera_from_world * point_in_world).z();
}

double FocalPx(const CameraModel& camera) { return 0.5 * (camera.fx + camera.fy); }

std::optional<double> ReprojectionPx(const CameraModel& camera, const TrackView& v,
                                     const Eigen::Vector3d& point_in_world) {
  const std::optional<Eigen::Vector2d> p = camera.Project(v.camera_from_world * point_in_world);
  if (!p) {
    return std::nullopt;
  }
  return (*p - v.pixel).norm();
}

// Largest angle between two rays of the subset through the point.
double MaxAngleDeg(const Eigen::Vector3d& point, const std::vector<TrackView>& views,
                   const std::vector<int>& subset) {
  double best = 0.0;
  for (size_t i = 0; i < subset.size(); ++i) {
    for (size_t j = i + 1; j < subset.size(); ++j) {
      best = std::max(best, RayAngle(point, views[subset[i]], views[subset[j]]));
    }
  }
  return best / kDegree;
}

// Gauss-Newton with a little Levenberg-Marquardt damping on the pixel
// reprojection errors r_j = pi(R_j X + t_j) - u_j; J_j = dpi/dp * R_j.
bool RefinePoint(const CameraModel& camera, const std::vector<TrackView>& views,
                 const std::vector<int>& subset, int iterations, Eigen::Vector3d* point) {
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (int j : subset) {
      const TrackView& v = views[j];
      Matrix23d J_point;
      const std::optional<Eigen::Vector2d> p =
          camera.Project(v.camera_from_world * *point, &J_point, nullptr);
      if (!p) {
        return false;
      }
      const Eigen::Matrix<double, 2, 3> J = J_point * v.camera_from_world.linear();
      const Eigen::Vector2d r = *p - v.pixel;
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    H.diagonal() *= 1.0 + kRefineDamping;
    const Eigen::Vector3d step = H.ldlt().solve(-g);
    if (!step.allFinite()) {
      return false;
    }
    *point += step;
    if (step.norm() < kRefineStep) {
      break;
    }
  }
  return point->allFinite();
}

void FillDepths(const std::vector<TrackView>& views, TriangulationResult* result) {
  result->depth.assign(views.size(), kNaN);
  for (size_t j = 0; j < views.size(); ++j) {
    if (result->inlier[j]) {
      result->depth[j] = Depth(views[j].camera_from_world, result->point_in_world);
    }
  }
}

void FillReprojection(const CameraModel& camera, const std::vector<TrackView>& views,
                      TriangulationResult* result) {
  double sum = 0.0;
  int n = 0;
  std::vector<int> inliers;
  for (size_t j = 0; j < views.size(); ++j) {
    if (!result->inlier[j]) {
      continue;
    }
    inliers.push_back(static_cast<int>(j));
    if (std::optional<double> e = ReprojectionPx(camera, views[j], result->point_in_world)) {
      sum += *e;
      ++n;
    }
  }
  result->mean_reprojection_px = n > 0 ? sum / n : 0.0;
  result->max_angle_deg = MaxAngleDeg(result->point_in_world, views, inliers);
}

// True when some pair of viewing rays meets at min_angle or more.
bool HasBaseline(const std::vector<TrackView>& views, double min_angle) {
  for (size_t a = 0; a < views.size(); ++a) {
    for (size_t b = a + 1; b < views.size(); ++b) {
      if (DirectionAngle(views[a], views[b]) >= min_angle) {
        return true;
      }
    }
  }
  return false;
}

// --- kStrong --------------------------------------------------------------

TriangulationResult TriangulateStrong(const CameraModel& camera,
                                      const std::vector<TrackView>& views,
                                      const TriangulationOptions& options) {
  TriangulationResult result;
  if (!HasBaseline(views, options.min_angle_deg * kDegree)) {
    result.status = TriangulationStatus::kNoBaseline;
    return result;
  }
  std::vector<int> subset(views.size());
  std::iota(subset.begin(), subset.end(), 0);
  Eigen::Vector3d point;
  while (true) {
    if (subset.size() < 2) {
      result.status = TriangulationStatus::kReprojection;
      return result;
    }
    const std::optional<Eigen::Vector3d> linear = TriangulateDlt(views, subset);
    if (!linear) {
      result.status = TriangulationStatus::kSolverFailure;
      return result;
    }
    point = *linear;
    if (!RefinePoint(camera, views, subset, options.max_refine_iterations, &point)) {
      // The linear point is behind a camera or degenerate: fall back to it
      // for the checks below, which will reject it.
      point = *linear;
    }
    // Drop the worst observation while one is beyond the tolerance.
    int worst = -1;
    double worst_error = options.max_reprojection_px;
    for (size_t k = 0; k < subset.size(); ++k) {
      const std::optional<double> e = ReprojectionPx(camera, views[subset[k]], point);
      const double error = e ? *e : std::numeric_limits<double>::infinity();
      if (error > worst_error) {
        worst_error = error;
        worst = static_cast<int>(k);
      }
    }
    if (worst < 0) {
      break;
    }
    subset.erase(subset.begin() + worst);
  }
  for (int j : subset) {
    if (Depth(views[j].camera_from_world, point) <= kMinProjectionDepth) {
      result.status = TriangulationStatus::kBehindCamera;
      return result;
    }
  }
  result.point_in_world = point;
  result.inlier.assign(views.size(), false);
  for (int j : subset) {
    result.inlier[j] = true;
  }
  FillReprojection(camera, views, &result);
  if (result.max_angle_deg < options.min_angle_deg) {
    result.status = TriangulationStatus::kNoBaseline;
    return result;
  }
  FillDepths(views, &result);
  result.status = TriangulationStatus::kOk;
  return result;
}

// --- kThesis --------------------------------------------------------------

struct PairPoint {
  int a = 0;
  int b = 0;
  Eigen::Vector3d point;
};

// Two-view point of a pair, if the pair has baseline and the point lies in
// front of both cameras.
std::optional<Eigen::Vector3d> PairTriangulation(const std::vector<TrackView>& views, int a, int b,
                                                 double min_angle) {
  if (DirectionAngle(views[a], views[b]) < min_angle) {
    return std::nullopt;
  }
  std::optional<Eigen::Vector3d> p = TriangulateDlt(views, {a, b});
  if (!p || Depth(views[a].camera_from_world, *p) <= kMinProjectionDepth ||
      Depth(views[b].camera_from_world, *p) <= kMinProjectionDepth) {
    return std::nullopt;
  }
  return p;
}

// kThesis step 1: the epipolar (Sampson) distance of every pair of observations under the
// fundamental matrix of their known poses, symmetric, in pixels.
Eigen::MatrixXd PairwiseSampson(const std::vector<TrackView>& views, double focal) {
  const int n = static_cast<int>(views.size());
  Eigen::MatrixXd sampson(n, n);
  for (int a = 0; a < n; ++a) {
    sampson(a, a) = 0.0;
    for (int b = a + 1; b < n; ++b) {
      sampson(a, b) = sampson(b, a) = SampsonDistancePx(views[a], views[b], focal);
    }
  }
  return sampson;
}

// kThesis step 2: the RANSAC hypotheses, pairs (a, b) with a < b: all of them, or
// `ransac_iterations` drawn by a generator seeded with `seed` when there are more.
std::vector<std::pair<int, int>> Hypotheses(int n, int ransac_iterations, uint64_t seed) {
  std::vector<std::pair<int, int>> hypotheses;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      hypotheses.emplace_back(a, b);
    }
  }
  if (static_cast<int>(hypotheses.size()) > ransac_iterations) {
    std::mt19937_64 rng(seed);
    std::shuffle(hypotheses.begin(), hypotheses.end(), rng);
    hypotheses.resize(ransac_iterations);
  }
  return hypotheses;
}

// kThesis step 3: the largest consensus set (ties: the first hypothesis). A hypothesis
// (a, b) must pass its own epipolar test and meet at min_angle or more; observation c is
// its inlier when within the tolerance of both a and b. Empty when no hypothesis passes.
std::vector<bool> BestConsensus(const std::vector<TrackView>& views, const Eigen::MatrixXd& sampson,
                                const std::vector<std::pair<int, int>>& hypotheses,
                                double tolerance_px, double min_angle) {
  const int n = static_cast<int>(views.size());
  std::vector<bool> best;
  int best_count = 0;
  for (const auto& [a, b] : hypotheses) {
    if (sampson(a, b) > tolerance_px) {
      continue;
    }
    if (DirectionAngle(views[a], views[b]) < min_angle) {
      continue;
    }
    std::vector<bool> inlier(n, false);
    int count = 0;
    for (int c = 0; c < n; ++c) {
      inlier[c] =
          c == a || c == b || (sampson(c, a) <= tolerance_px && sampson(c, b) <= tolerance_px);
      count += inlier[c] ? 1 : 0;
    }
    if (count > best_count) {
      best_count = count;
      best = inlier;
    }
  }
  return best;
}

// kThesis step 4: the two-view point of every pair of consensus observations that has
// baseline and lies in front of both cameras.
std::vector<PairPoint> ConsensusPairPoints(const std::vector<TrackView>& views,
                                           const std::vector<bool>& consensus, double min_angle) {
  const int n = static_cast<int>(views.size());
  std::vector<PairPoint> pairs;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!consensus[a] || !consensus[b]) {
        continue;
      }
      if (std::optional<Eigen::Vector3d> p = PairTriangulation(views, a, b, min_angle)) {
        pairs.push_back({a, b, *p});
      }
    }
  }
  return pairs;
}

// kThesis step 5: the point is the mean of the pair points; the depth in view j the mean
// of the depths in camera j of the pairs containing j, which are the inliers.
void AveragePairPoints(const std::vector<TrackView>& views, const std::vector<PairPoint>& pairs,
                       TriangulationResult* result) {
  const int n = static_cast<int>(views.size());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<double> depth_sum(n, 0.0);
  std::vector<int> depth_count(n, 0);
  for (const PairPoint& p : pairs) {
    sum += p.point;
    for (int j : {p.a, p.b}) {
      depth_sum[j] += Depth(views[j].camera_from_world, p.point);
      ++depth_count[j];
    }
  }
  result->point_in_world = sum / static_cast<double>(pairs.size());
  result->inlier.assign(n, false);
  result->depth.assign(n, kNaN);
  for (int j = 0; j < n; ++j) {
    if (depth_count[j] > 0) {
      result->inlier[j] = true;
      result->depth[j] = depth_sum[j] / depth_count[j];
    }
  }
}

TriangulationResult TriangulateThesis(const CameraModel& camera,
                                      const std::vector<TrackView>& views,
                                      const TriangulationOptions& options, uint64_t seed) {
  TriangulationResult result;
  const double min_angle = options.min_angle_deg * kDegree;
  const Eigen::MatrixXd sampson = PairwiseSampson(views, FocalPx(camera));
  const std::vector<bool> consensus = BestConsensus(
      views, sampson, Hypotheses(static_cast<int>(views.size()), options.ransac_iterations, seed),
      options.epipolar_tolerance_px, min_angle);
  if (consensus.empty()) {
    // Distinguish "no pair with baseline" from "no consistent pair".
    result.status = HasBaseline(views, min_angle) ? TriangulationStatus::kNoConsensus
                                                  : TriangulationStatus::kNoBaseline;
    return result;
  }
  const std::vector<PairPoint> pairs = ConsensusPairPoints(views, consensus, min_angle);
  if (pairs.empty()) {
    result.status = TriangulationStatus::kNoBaseline;
    return result;
  }
  AveragePairPoints(views, pairs, &result);
  FillReprojection(camera, views, &result);
  result.status = TriangulationStatus::kOk;
  return result;
}

}  // namespace

const char* TriangulationMethodName(TriangulationMethod method) {
  switch (method) {
    case TriangulationMethod::kThesis:
      return "thesis";
    case TriangulationMethod::kStrong:
      return "strong";
  }
  return "unknown";
}

StatusOr<TriangulationMethod> ParseTriangulationMethod(const std::string& name) {
  if (name == "thesis") {
    return TriangulationMethod::kThesis;
  }
  if (name == "strong") {
    return TriangulationMethod::kStrong;
  }
  return InvalidArgument("unknown triangulation method '{}' (thesis | strong)", name);
}

const char* TriangulationStatusName(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk:
      return "ok";
    case TriangulationStatus::kTooFewViews:
      return "too few views";
    case TriangulationStatus::kNoBaseline:
      return "no baseline";
    case TriangulationStatus::kNoConsensus:
      return "no epipolar consensus";
    case TriangulationStatus::kBehindCamera:
      return "behind a camera";
    case TriangulationStatus::kReprojection:
      return "reprojection error too large";
    case TriangulationStatus::kSolverFailure:
      return "degenerate linear system";
    case TriangulationStatus::kInvalidOptions:
      return "invalid options";
  }
  return "unknown";
}

Status TriangulationOptions::Validate() const {
  if (method != TriangulationMethod::kThesis && method != TriangulationMethod::kStrong) {
    return InvalidArgument("method must be kThesis or kStrong, got {}", static_cast<int>(method));
  }
  if (!(min_angle_deg >= 0.0 && min_angle_deg < 90.0)) {
    return InvalidArgument("min_angle_deg must lie in [0, 90), got {}", min_angle_deg);
  }
  if (!(max_reprojection_px > 0.0)) {
    return InvalidArgument("max_reprojection_px must be > 0, got {}", max_reprojection_px);
  }
  if (max_refine_iterations < 0) {
    return InvalidArgument("max_refine_iterations must be >= 0, got {}", max_refine_iterations);
  }
  if (!(epipolar_tolerance_px > 0.0)) {
    return InvalidArgument("epipolar_tolerance_px must be > 0, got {}", epipolar_tolerance_px);
  }
  if (ransac_iterations < 1) {
    return InvalidArgument("ransac_iterations must be >= 1, got {}", ransac_iterations);
  }
  return Status::Ok();
}

std::optional<Eigen::Vector3d> TriangulateDlt(const std::vector<TrackView>& views,
                                              const std::vector<int>& subset) {
  if (subset.size() < 2) {
    return std::nullopt;
  }
  // Each view contributes x P3 - P1 = 0 and y P3 - P2 = 0 on the homogeneous
  // point, with P = [R | t] = camera_from_world and (x, y) = ray / ray.z.
  // With unit rows, the homogeneous least-squares solution (the right
  // singular vector of the smallest singular value of A) is the eigenvector
  // of the smallest eigenvalue of the 4x4 matrix A^T A.
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  for (int j : subset) {
    const TrackView& v = views[j];
    const Eigen::Matrix<double, 3, 4> P = v.camera_from_world.matrix().topRows<3>();
    const double x = v.ray.x() / v.ray.z();
    const double y = v.ray.y() / v.ray.z();
    const Eigen::RowVector4d r0 = (x * P.row(2) - P.row(0)).normalized();
    const Eigen::RowVector4d r1 = (y * P.row(2) - P.row(1)).normalized();
    AtA += r0.transpose() * r0 + r1.transpose() * r1;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eigen(AtA);
  if (eigen.info() != Eigen::Success) {
    return std::nullopt;
  }
  const Eigen::Vector4d X = eigen.eigenvectors().col(0);  // eigenvalues ascending
  if (std::abs(X[3]) < kMinHomogeneousScale || !X.allFinite()) {
    return std::nullopt;
  }
  return Eigen::Vector3d(X.head<3>() / X[3]);
}

double SampsonDistancePx(const TrackView& a, const TrackView& b, double focal_px) {
  // b_from_a = (R, t): x_b^T E x_a = 0 with E = [t]x R (normalised coordinates).
  const Pose b_from_a = b.camera_from_world * a.camera_from_world.inverse();
  const Eigen::Matrix3d E = Hat(b_from_a.translation()) * b_from_a.linear();
  const Eigen::Vector3d xa = a.ray / a.ray.z();
  const Eigen::Vector3d xb = b.ray / b.ray.z();
  const Eigen::Vector3d Ex = E * xa;
  const Eigen::Vector3d Etx = E.transpose() * xb;
  const double numerator = xb.dot(Ex);
  const double denominator = Ex.head<2>().squaredNorm() + Etx.head<2>().squaredNorm();
  if (denominator <= 0.0) {
    return 0.0;  // no baseline: every pair is consistent
  }
  return std::abs(numerator) / std::sqrt(denominator) * focal_px;
}

double RayAngle(const Eigen::Vector3d& point_in_world, const TrackView& a, const TrackView& b) {
  const Eigen::Vector3d da = (point_in_world - CameraCentre(a.camera_from_world)).normalized();
  const Eigen::Vector3d db = (point_in_world - CameraCentre(b.camera_from_world)).normalized();
  return std::acos(std::clamp(da.dot(db), -1.0, 1.0));
}

TriangulationResult TriangulateTrack(const CameraModel& camera, const std::vector<TrackView>& views,
                                     const TriangulationOptions& options, uint64_t seed) {
  if (Status s = options.Validate(); !s.ok()) {
    TriangulationResult result;
    result.status = TriangulationStatus::kInvalidOptions;
    result.message = s.message();
    return result;
  }
  if (views.size() < 2) {
    TriangulationResult result;
    result.status = TriangulationStatus::kTooFewViews;
    return result;
  }
  return options.method == TriangulationMethod::kThesis
             ? TriangulateThesis(camera, views, options, seed)
             : TriangulateStrong(camera, views, options);
}

}  // namespace vilc
