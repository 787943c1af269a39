#include "vilc/camera/hand_eye.h"

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <fmt/format.h>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

// The refinement's stopping tolerances are tight: on exact data the optimum is the true
// cell to 1e-9.
constexpr double kRefinementFunctionTolerance = 1e-15;
constexpr double kRefinementGradientTolerance = 1e-15;
constexpr double kRefinementParameterTolerance = 1e-12;
// A closed-form result is a rigid transform when its linear part is a rotation to this
// tolerance (IsValidPose).
constexpr double kClosedFormPoseTolerance = 1e-6;

cv::HandEyeCalibrationMethod ToOpenCv(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kTsai:
      return cv::CALIB_HAND_EYE_TSAI;
    case HandEyeMethod::kPark:
      return cv::CALIB_HAND_EYE_PARK;
    case HandEyeMethod::kHoraud:
      return cv::CALIB_HAND_EYE_HORAUD;
    case HandEyeMethod::kDaniilidis:
      return cv::CALIB_HAND_EYE_DANIILIDIS;
  }
  VILC_CHECK(false, "unknown hand-eye method {}", static_cast<int>(method));
}

void Split(const std::vector<Pose>& poses, std::vector<cv::Mat>* rotations,
           std::vector<cv::Mat>* translations) {
  for (const Pose& pose : poses) {
    cv::Mat R;
    cv::Mat t;
    cv::eigen2cv(Eigen::Matrix3d(pose.linear()), R);
    cv::eigen2cv(Eigen::Vector3d(pose.translation()), t);
    rotations->push_back(R);
    translations->push_back(t);
  }
}

// Chordal L2 mean of rotations: the rotation closest in Frobenius norm to the
// sum of the matrices, i.e. U V^T of its SVD (with det fixed to +1).
Eigen::Matrix3d MeanRotation(const std::vector<Pose>& poses) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const Pose& pose : poses) {
    sum += pose.linear();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * S * svd.matrixV().transpose();
}

// The pixel of a point in camera coordinates with the analytic Jacobian of
// CameraModel::Project (checked by finite differences in
// camera_model_test.cc), so the autodiff functor below can chain through the
// distortion model without a templated copy of it.
class ProjectionCost final : public ceres::SizedCostFunction<2, 3> {
 public:
  explicit ProjectionCost(const CameraModel& camera) : camera_(camera) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Vector3d> point_in_camera(parameters[0]);
    const bool want_jacobian = jacobians != nullptr && jacobians[0] != nullptr;
    Matrix23d J;
    const std::optional<Eigen::Vector2d> pixel =
        camera_.Project(point_in_camera, want_jacobian ? &J : nullptr, nullptr);
    if (!pixel) {
      return false;  // behind the camera: Ceres rejects the step
    }
    residuals[0] = pixel->x();
    residuals[1] = pixel->y();
    if (want_jacobian) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J_out(jacobians[0]);
      J_out = J;
    }
    return true;
  }

 private:
  CameraModel camera_;
};

// r_ij = u_ij - Project(X^-1 * base_from_flange_i^-1 * T * X_j) for one
// corner. Parameter blocks: X rotation (quaternion x y z w), X translation,
// T rotation, T translation.
class CornerReprojection {
 public:
  CornerReprojection(const CameraModel& camera, const Pose& base_from_flange,
                     const Eigen::Vector3d& point_in_target, const Eigen::Vector2d& observed)
      : project_(new ProjectionCost(camera)),
        flange_from_base_(base_from_flange.inverse()),
        point_in_target_(point_in_target),
        observed_(observed) {}

  template <typename T>
  bool operator()(const T* flange_q_camera, const T* flange_t_camera, const T* base_q_target,
                  const T* base_t_target, T* residual) const {
    using Vector3T = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const Eigen::Quaternion<T>> q_fc(flange_q_camera);
    const Eigen::Map<const Vector3T> t_fc(flange_t_camera);
    const Eigen::Map<const Eigen::Quaternion<T>> q_bt(base_q_target);
    const Eigen::Map<const Vector3T> t_bt(base_t_target);
    const Vector3T point_in_base = q_bt * point_in_target_.cast<T>() + t_bt;
    const Vector3T point_in_flange = flange_from_base_.linear().cast<T>() * point_in_base +
                                     flange_from_base_.translation().cast<T>();
    // X^-1 p = R^T (p - t); the quaternion stays unit on the manifold.
    const Vector3T point_in_camera = q_fc.conjugate() * (point_in_flange - t_fc);
    T pixel[2];
    if (!project_(point_in_camera.data(), pixel)) {
      return false;
    }
    residual[0] = T(observed_.x()) - pixel[0];
    residual[1] = T(observed_.y()) - pixel[1];
    return true;
  }

 private:
  ceres::CostFunctionToFunctor<2, 3> project_;
  Pose flange_from_base_;
  Eigen::Vector3d point_in_target_;
  Eigen::Vector2d observed_;
};

Status CheckViews(const ChessboardOptions& board, const std::vector<Pose>& base_from_flange,
                  const std::vector<std::vector<Eigen::Vector2d>>& corners) {
  if (Status s = board.Validate(); !s.ok()) {
    return InvalidArgument("board.{}", s.message());
  }
  if (base_from_flange.size() != corners.size()) {
    return InvalidArgument("hand-eye needs one flange pose per view, got {} poses and {} views",
                           base_from_flange.size(), corners.size());
  }
  if (corners.size() < 3) {
    return InvalidArgument("hand-eye needs at least 3 views, got {}", corners.size());
  }
  for (size_t i = 0; i < corners.size(); ++i) {
    if (static_cast<int>(corners[i].size()) != board.num_corners()) {
      return InvalidArgument("view {} has {} corners, the {}x{} board has {}", i, corners[i].size(),
                             board.cols, board.rows, board.num_corners());
    }
    if (!IsValidPose(base_from_flange[i])) {
      return InvalidArgument("flange pose {} is not a rigid transform with finite entries", i);
    }
  }
  return Status::Ok();
}

}  // namespace

HandEyeResult TargetConsistency(const std::vector<Pose>& base_from_flange,
                                const Pose& flange_from_camera,
                                const std::vector<Pose>& camera_from_target) {
  VILC_CHECK(base_from_flange.size() == camera_from_target.size() && !base_from_flange.empty(),
             "TargetConsistency needs matching non-empty pose lists, got {} and {}",
             base_from_flange.size(), camera_from_target.size());
  std::vector<Pose> targets;
  Eigen::Vector3d mean_position = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < base_from_flange.size(); ++i) {
    targets.push_back(base_from_flange[i] * flange_from_camera * camera_from_target[i]);
    mean_position += targets.back().translation();
  }
  mean_position /= static_cast<double>(targets.size());
  HandEyeResult result;
  result.flange_from_camera = flange_from_camera;
  result.base_from_target = MakePose(MeanRotation(targets), mean_position);
  double sum_position = 0.0;
  double sum_rotation = 0.0;
  for (const Pose& target : targets) {
    const PoseDistance d = Distance(target, result.base_from_target);
    sum_position += d.position * d.position;
    sum_rotation += d.rotation * d.rotation;
  }
  result.target_position_spread = std::sqrt(sum_position / static_cast<double>(targets.size()));
  result.target_rotation_spread = std::sqrt(sum_rotation / static_cast<double>(targets.size()));
  return result;
}

const char* HandEyeMethodName(HandEyeMethod method) {
  switch (method) {
    case HandEyeMethod::kTsai:
      return "tsai";
    case HandEyeMethod::kPark:
      return "park";
    case HandEyeMethod::kHoraud:
      return "horaud";
    case HandEyeMethod::kDaniilidis:
      return "daniilidis";
  }
  return "unknown";
}

StatusOr<HandEyeMethod> ParseHandEyeMethod(std::string_view name) {
  for (HandEyeMethod method : {HandEyeMethod::kTsai, HandEyeMethod::kPark, HandEyeMethod::kHoraud,
                               HandEyeMethod::kDaniilidis}) {
    if (name == HandEyeMethodName(method)) {
      return method;
    }
  }
  return InvalidArgument("unknown hand-eye method '{}': use tsai, park, horaud or daniilidis",
                         name);
}

StatusOr<HandEyeResult> SolveHandEye(const std::vector<Pose>& base_from_flange,
                                     const std::vector<Pose>& camera_from_target,
                                     HandEyeMethod method) {
  if (base_from_flange.size() != camera_from_target.size()) {
    return InvalidArgument("hand-eye needs one flange pose per board pose, got {} and {}",
                           base_from_flange.size(), camera_from_target.size());
  }
  if (base_from_flange.size() < 3) {
    return InvalidArgument("hand-eye needs at least 3 views, got {}", base_from_flange.size());
  }
  for (size_t i = 0; i < base_from_flange.size(); ++i) {
    if (!IsValidPose(base_from_flange[i]) || !IsValidPose(camera_from_target[i])) {
      return InvalidArgument("pose {} is not a rigid transform with finite entries", i);
    }
  }
  std::vector<cv::Mat> R_flange;
  std::vector<cv::Mat> t_flange;
  std::vector<cv::Mat> R_target;
  std::vector<cv::Mat> t_target;
  Split(base_from_flange, &R_flange, &t_flange);
  Split(camera_from_target, &R_target, &t_target);
  cv::Mat R;
  cv::Mat t;
  try {
    cv::calibrateHandEye(R_flange, t_flange, R_target, t_target, R, t, ToOpenCv(method));
  } catch (const cv::Exception& e) {
    return Status(
        StatusCode::kFailedPrecondition,
        fmt::format("cv::calibrateHandEye ({}) failed: {}", HandEyeMethodName(method), e.what()));
  }
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  cv::cv2eigen(R, rotation);
  cv::cv2eigen(t, translation);
  HandEyeResult result;
  result.flange_from_camera = MakePose(rotation, translation);
  if (!IsValidPose(result.flange_from_camera, kClosedFormPoseTolerance)) {
    return Status(StatusCode::kFailedPrecondition,
                  fmt::format("hand-eye ({}) gave no valid transform: are the rotations between "
                              "views about at least two different axes?",
                              HandEyeMethodName(method)));
  }

  const HandEyeResult consistency =
      TargetConsistency(base_from_flange, result.flange_from_camera, camera_from_target);
  result.base_from_target = consistency.base_from_target;
  result.target_position_spread = consistency.target_position_spread;
  result.target_rotation_spread = consistency.target_rotation_spread;
  return result;
}

Status HandEyeRefinementOptions::Validate() const {
  if (!std::isfinite(huber_loss_px)) {
    return InvalidArgument("huber_loss_px must be finite (<= 0 for plain least squares), got {}",
                           huber_loss_px);
  }
  if (max_iterations < 1) {
    return InvalidArgument("max_iterations must be >= 1, got {}", max_iterations);
  }
  return Status::Ok();
}

double HandEyeReprojectionRms(const CameraModel& camera, const ChessboardOptions& board,
                              const std::vector<Pose>& base_from_flange,
                              const std::vector<std::vector<Eigen::Vector2d>>& corners,
                              const Pose& flange_from_camera, const Pose& base_from_target) {
  VILC_CHECK(base_from_flange.size() == corners.size(), "{} flange poses for {} views",
             base_from_flange.size(), corners.size());
  const Status valid = board.Validate();
  VILC_CHECK(valid.ok(), "HandEyeReprojectionRms needs a valid board: {}", valid.message());
  const std::vector<Eigen::Vector3d> points = ChessboardPoints(board);
  double sum_squared = 0.0;
  size_t count = 0;
  for (size_t i = 0; i < corners.size(); ++i) {
    VILC_CHECK(corners[i].size() == points.size(), "view {} has {} corners, expected {}", i,
               corners[i].size(), points.size());
    const Pose camera_from_target =
        (base_from_flange[i] * flange_from_camera).inverse() * base_from_target;
    for (size_t j = 0; j < points.size(); ++j) {
      const std::optional<Eigen::Vector2d> pixel = camera.Project(camera_from_target * points[j]);
      if (!pixel) {
        return std::numeric_limits<double>::infinity();
      }
      sum_squared += (corners[i][j] - *pixel).squaredNorm();
      ++count;
    }
  }
  return count == 0 ? 0.0 : std::sqrt(sum_squared / static_cast<double>(count));
}

namespace {

// The refinement's parameter blocks: X = flange_from_camera and T = base_from_target, each
// a unit quaternion (Eigen order x, y, z, w) and a translation.
struct HandEyeBlocks {
  Eigen::Quaterniond flange_q_camera;
  Eigen::Vector3d flange_t_camera;
  Eigen::Quaterniond base_q_target;
  Eigen::Vector3d base_t_target;
};

HandEyeBlocks InitialBlocks(const HandEyeResult& initial) {
  HandEyeBlocks blocks{Eigen::Quaterniond(initial.flange_from_camera.linear()),
                       initial.flange_from_camera.translation(),
                       Eigen::Quaterniond(initial.base_from_target.linear()),
                       initial.base_from_target.translation()};
  blocks.flange_q_camera.normalize();
  blocks.base_q_target.normalize();
  return blocks;
}

// r_ij of every corner of every view (hand_eye.h), Huber-robust when huber_loss_px > 0;
// both rotations on the quaternion manifold.
void AddCornerResiduals(const CameraModel& camera, const std::vector<Eigen::Vector3d>& points,
                        const std::vector<Pose>& base_from_flange,
                        const std::vector<std::vector<Eigen::Vector2d>>& corners,
                        const HandEyeRefinementOptions& options, HandEyeBlocks* blocks,
                        ceres::Problem* problem) {
  for (size_t i = 0; i < corners.size(); ++i) {
    for (size_t j = 0; j < points.size(); ++j) {
      auto* cost = new ceres::AutoDiffCostFunction<CornerReprojection, 2, 4, 3, 4, 3>(
          new CornerReprojection(camera, base_from_flange[i], points[j], corners[i][j]));
      ceres::LossFunction* loss =
          options.huber_loss_px > 0.0 ? new ceres::HuberLoss(options.huber_loss_px) : nullptr;
      problem->AddResidualBlock(
          cost, loss, blocks->flange_q_camera.coeffs().data(), blocks->flange_t_camera.data(),
          blocks->base_q_target.coeffs().data(), blocks->base_t_target.data());
    }
  }
  problem->SetManifold(blocks->flange_q_camera.coeffs().data(), new ceres::EigenQuaternionManifold);
  problem->SetManifold(blocks->base_q_target.coeffs().data(), new ceres::EigenQuaternionManifold);
}

ceres::Solver::Options RefinementSolverOptions(const HandEyeRefinementOptions& options) {
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;  // 12 parameters
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = kRefinementFunctionTolerance;
  solver_options.gradient_tolerance = kRefinementGradientTolerance;
  solver_options.parameter_tolerance = kRefinementParameterTolerance;
  solver_options.num_threads = 1;
  solver_options.logging_type = ceres::SILENT;
  return solver_options;
}

// The refined X and T, the consistency of X with the per-view PnP poses, and the
// reprojection RMS and largest |r_ij| after the refinement.
void FillRefinement(const CameraModel& camera, const ChessboardOptions& board,
                    const std::vector<Pose>& base_from_flange,
                    const std::vector<std::vector<Eigen::Vector2d>>& corners,
                    const std::vector<Pose>& camera_from_target, const HandEyeBlocks& blocks,
                    HandEyeRefinement* out) {
  const std::vector<Eigen::Vector3d> points = ChessboardPoints(board);
  const Pose flange_from_camera =
      MakePose(blocks.flange_q_camera.normalized().toRotationMatrix(), blocks.flange_t_camera);
  out->result = TargetConsistency(base_from_flange, flange_from_camera, camera_from_target);
  out->result.base_from_target =
      MakePose(blocks.base_q_target.normalized().toRotationMatrix(), blocks.base_t_target);
  out->rms_px = HandEyeReprojectionRms(camera, board, base_from_flange, corners, flange_from_camera,
                                       out->result.base_from_target);
  for (size_t i = 0; i < corners.size(); ++i) {
    const Pose camera_from_board =
        (base_from_flange[i] * flange_from_camera).inverse() * out->result.base_from_target;
    for (size_t j = 0; j < points.size(); ++j) {
      const std::optional<Eigen::Vector2d> pixel = camera.Project(camera_from_board * points[j]);
      out->max_px = pixel ? std::max(out->max_px, (corners[i][j] - *pixel).norm())
                          : std::numeric_limits<double>::infinity();
    }
  }
}

}  // namespace

StatusOr<HandEyeRefinement> RefineHandEye(const CameraModel& camera, const ChessboardOptions& board,
                                          const std::vector<Pose>& base_from_flange,
                                          const std::vector<std::vector<Eigen::Vector2d>>& corners,
                                          const std::vector<Pose>& camera_from_target,
                                          const HandEyeResult& initial,
                                          const HandEyeRefinementOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = camera.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = CheckViews(board, base_from_flange, corners); !s.ok()) {
    return s;
  }
  if (camera_from_target.size() != corners.size()) {
    return InvalidArgument("hand-eye needs one board pose per view, got {} poses and {} views",
                           camera_from_target.size(), corners.size());
  }
  HandEyeRefinement out;
  out.initial_rms_px = HandEyeReprojectionRms(camera, board, base_from_flange, corners,
                                              initial.flange_from_camera, initial.base_from_target);
  if (!std::isfinite(out.initial_rms_px)) {
    return Status(StatusCode::kFailedPrecondition,
                  "hand-eye refinement: a board corner lies behind the camera at the initial "
                  "guess");
  }
  HandEyeBlocks blocks = InitialBlocks(initial);
  ceres::Problem problem;
  AddCornerResiduals(camera, ChessboardPoints(board), base_from_flange, corners, options, &blocks,
                     &problem);
  ceres::Solver::Summary summary;
  ceres::Solve(RefinementSolverOptions(options), &problem, &summary);
  out.report = summary.BriefReport();
  out.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    return Status(StatusCode::kFailedPrecondition,
                  fmt::format("hand-eye refinement failed: {}", summary.message));
  }
  FillRefinement(camera, board, base_from_flange, corners, camera_from_target, blocks, &out);
  return out;
}

StatusOr<HandEyeCalibration> CalibrateHandEye(
    const CameraModel& camera, const ChessboardOptions& board,
    const std::vector<Pose>& base_from_flange,
    const std::vector<std::vector<Eigen::Vector2d>>& corners, std::optional<HandEyeMethod> method,
    const HandEyeRefinementOptions& options) {
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = camera.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = CheckViews(board, base_from_flange, corners); !s.ok()) {
    return s;
  }
  HandEyeCalibration out;
  for (size_t i = 0; i < corners.size(); ++i) {
    StatusOr<Pose> pose = EstimateBoardPose(camera, corners[i], board);
    if (!pose.ok()) {
      return Status(pose.status().code(), fmt::format("view {}: {}", i, pose.status().message()));
    }
    out.camera_from_target.push_back(*pose);
  }
  Status last_failure = Status::Ok();
  for (HandEyeMethod m : {HandEyeMethod::kTsai, HandEyeMethod::kPark, HandEyeMethod::kHoraud,
                          HandEyeMethod::kDaniilidis}) {
    StatusOr<HandEyeResult> result = SolveHandEye(base_from_flange, out.camera_from_target, m);
    if (!result.ok()) {
      if (method == m) {
        return result.status();
      }
      last_failure = result.status();
      continue;
    }
    const double rms = HandEyeReprojectionRms(camera, board, base_from_flange, corners,
                                              result->flange_from_camera, result->base_from_target);
    out.closed_form.push_back({m, *result, rms});
  }
  if (out.closed_form.empty()) {
    return last_failure;
  }
  const HandEyeMethodResult* best = &out.closed_form.front();
  for (const HandEyeMethodResult& candidate : out.closed_form) {
    if (method ? candidate.method == *method : candidate.rms_px < best->rms_px) {
      best = &candidate;
    }
  }
  if (method) {
    out.method = HandEyeMethodName(*method);
    out.result = best->result;
    out.rms_px = best->rms_px;
    return out;
  }
  StatusOr<HandEyeRefinement> refinement = RefineHandEye(
      camera, board, base_from_flange, corners, out.camera_from_target, best->result, options);
  if (!refinement.ok()) {
    return refinement.status();
  }
  out.method = "refined";
  out.result = refinement->result;
  out.rms_px = refinement->rms_px;
  out.refinement = std::move(refinement).value();
  return out;
}

StatusOr<Pose> EstimateBoardPose(const CameraModel& camera,
                                 const std::vector<Eigen::Vector2d>& corners,
                                 const ChessboardOptions& board) {
  if (Status s = board.Validate(); !s.ok()) {
    return InvalidArgument("board.{}", s.message());
  }
  if (static_cast<int>(corners.size()) != board.num_corners()) {
    return InvalidArgument("{} corners given, the {}x{} board has {}", corners.size(), board.cols,
                           board.rows, board.num_corners());
  }
  std::vector<cv::Point3d> object;
  object.reserve(corners.size());
  for (const Eigen::Vector3d& p : ChessboardPoints(board)) {
    object.emplace_back(p.x(), p.y(), p.z());
  }
  std::vector<cv::Point2d> image;
  image.reserve(corners.size());
  for (const Eigen::Vector2d& c : corners) {
    image.emplace_back(c.x(), c.y());
  }
  cv::Mat K;
  cv::eigen2cv(camera.CameraMatrix(), K);
  const Distortion::Vector d = camera.distortion.AsVector();
  const std::vector<double> D(d.data(), d.data() + 5);
  cv::Mat rvec;
  cv::Mat tvec;
  if (!cv::solvePnP(object, image, K, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) {
    return Status(StatusCode::kFailedPrecondition, "solvePnP found no board pose");
  }
  const Eigen::Vector3d r(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return MakePose(ExpSO3(r), t);
}

}  // namespace vilc
