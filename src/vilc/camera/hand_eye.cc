#include "vilc/camera/hand_eye.h"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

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

}  // namespace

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
  if (!IsValidPose(result.flange_from_camera, 1e-6)) {
    return Status(StatusCode::kFailedPrecondition,
                  fmt::format("hand-eye ({}) gave no valid transform: are the rotations between "
                              "views about at least two different axes?",
                              HandEyeMethodName(method)));
  }

  std::vector<Pose> targets;
  Eigen::Vector3d mean_position = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < base_from_flange.size(); ++i) {
    targets.push_back(base_from_flange[i] * result.flange_from_camera * camera_from_target[i]);
    mean_position += targets.back().translation();
  }
  mean_position /= static_cast<double>(targets.size());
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

StatusOr<Pose> EstimateBoardPose(const CameraModel& camera,
                                 const std::vector<Eigen::Vector2d>& corners,
                                 const ChessboardOptions& board) {
  if (Status s = board.Validate(); !s.ok()) {
    return s;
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
