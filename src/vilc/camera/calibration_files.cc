#include "vilc/camera/calibration_files.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/pose_yaml.h"
#include "vilc/robot/joint_table.h"
#include "vilc/robot/kinematics_text.h"
#include "vilc/robot/rig.h"
#include "vilc/util/file_io.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;

constexpr double kDegreesPerRadian = 180.0 / M_PI;
// Hand-eye needs at least this many views of the board.
constexpr size_t kMinHandEyeViews = 3;
// Board sizes are given with at most this many digits per side.
constexpr size_t kMaxBoardDigits = 4;

bool ParseCount(const std::string& text, int* value) {
  if (text.empty() || text.size() > kMaxBoardDigits ||
      !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return false;
  }
  *value = std::stoi(text);
  return true;
}

bool HasWildcard(const std::string& text) { return text.find_first_of("*?[") != std::string::npos; }

StatusOr<std::vector<std::string>> Glob(const std::string& pattern) {
  std::vector<std::string> paths;
  glob_t matches{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &matches);
  for (size_t i = 0; rc == 0 && i < matches.gl_pathc; ++i) {
    paths.emplace_back(matches.gl_pathv[i]);
  }
  ::globfree(&matches);
  if (paths.empty()) {
    return NotFound("no images match '{}'", pattern);
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

// The numeric rows of a flange pose file and their line numbers.
struct NumberRows {
  std::vector<std::vector<double>> rows;
  std::vector<int> line_numbers;
};

StatusOr<NumberRows> ReadNumberRows(const std::string& path) {
  StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  NumberRows rows;
  bool header_seen = false;
  size_t start = 0;
  int line_number = 0;
  while (start < text->size()) {
    size_t end = text->find('\n', start);
    if (end == std::string::npos) {
      end = text->size();
    }
    ++line_number;
    std::string line(Trim(std::string_view(*text).substr(start, end - start)));
    start = end + 1;
    if (line.empty() || line.front() == '#') {
      continue;
    }
    std::replace(line.begin(), line.end(), ',', ' ');
    std::vector<double> values;
    bool numeric = true;
    for (std::string_view token : SplitWhitespace(line)) {
      StatusOr<double> v = ParseDouble(token);
      if (!v.ok()) {
        numeric = false;
        break;
      }
      values.push_back(*v);
    }
    if (!numeric) {
      if (rows.rows.empty() && !header_seen) {
        header_seen = true;  // a header line, skipped once
        continue;
      }
      return ParseError("{} line {}: not a list of numbers", path, line_number);
    }
    rows.rows.push_back(std::move(values));
    rows.line_numbers.push_back(line_number);
  }
  return rows;
}

// A flange farther than kMaxTargetDistance from the base, or turned by a
// rotation vector longer than kMaxRotationVectorNorm, is a corrupt line.
Status CheckFlangeRow(const std::string& path, int line, const Eigen::Vector3d& position,
                      double rotation_vector_norm) {
  if (!(position.stableNorm() <= kMaxTargetDistance)) {
    return ParseError("{} line {}: the flange is {:.6g} m from the base, outside [0, {}] m", path,
                      line, position.stableNorm(), kMaxTargetDistance);
  }
  if (!(rotation_vector_norm <= kMaxRotationVectorNorm)) {
    return ParseError("{} line {}: the rotation vector has norm {:.6g} rad, outside [0, 2 pi]",
                      path, line, rotation_vector_norm);
  }
  return Status::Ok();
}

StatusOr<Pose> FlangePoseOfJoints(const std::string& path, int line, const std::vector<double>& v,
                                  const KinematicModel& robot) {
  if (static_cast<int>(v.size()) != robot.num_joints()) {
    return ParseError("{} line {}: expected {} joint values for {}, got {}", path, line,
                      robot.num_joints(), robot.name(), v.size());
  }
  for (size_t i = 0; i < v.size(); ++i) {
    if (!(std::abs(v[i]) <= kMaxJointMagnitude)) {
      return ParseError("{} line {}: q{} = {} is outside [{}, {}] (rad or m)", path, line, i + 1,
                        v[i], -kMaxJointMagnitude, kMaxJointMagnitude);
    }
  }
  const JointVector q = Eigen::Map<const Eigen::VectorXd>(v.data(), robot.num_joints());
  return robot.FlangePose(q);
}

StatusOr<Pose> FlangePoseOfRow(const std::string& path, int line, const std::vector<double>& v,
                               const KinematicModel* robot) {
  if (robot != nullptr) {
    return FlangePoseOfJoints(path, line, v, *robot);
  }
  if (v.size() == 6) {
    const Vector6d pose = Eigen::Map<const Vector6d>(v.data());
    if (Status s = CheckFlangeRow(path, line, pose.head<3>(), pose.tail<3>().stableNorm());
        !s.ok()) {
      return s;
    }
    return PoseFromVector(pose);
  }
  if (v.size() == 8) {
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (!(std::abs(q.norm() - 1.0) <= kTumQuaternionNormTolerance)) {
      return ParseError("{} line {}: TUM quaternion has norm {}, not 1", path, line, q.norm());
    }
    if (Status s = CheckFlangeRow(path, line, {v[1], v[2], v[3]}, 0.0); !s.ok()) {
      return s;
    }
    return MakePose(q.normalized().toRotationMatrix(), {v[1], v[2], v[3]});
  }
  return ParseError(
      "{} line {}: expected 6 values tx,ty,tz,rx,ry,rz or 8 TUM values t tx ty tz qx qy qz "
      "qw, got {}",
      path, line, v.size());
}

// Progress for many images only (a few finish quickly).
CalibrationProgress ProgressFor(size_t count, const CalibrationProgress& progress) {
  return count < static_cast<size_t>(kProgressMinImages) ? CalibrationProgress{} : progress;
}

StatusOr<cv::Mat> ReadViewImage(const std::string& path, const CameraModel& camera) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    return NotFound("image '{}' does not exist", path);
  }
  cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) {
    return IoError("image '{}' cannot be read as an image", path);
  }
  if (gray.cols != camera.width || gray.rows != camera.height) {
    return InvalidArgument("image '{}' is {}x{}, the camera is {}x{}", path, gray.cols, gray.rows,
                           camera.width, camera.height);
  }
  return gray;
}

// Detects the board in every image; views->camera and ->board are set.
Status DetectViews(const std::vector<std::string>& images, const std::vector<Pose>& poses,
                   const CalibrationProgress& progress, HandEyeViews* views) {
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string& path = images[i];
    StatusOr<cv::Mat> gray = ReadViewImage(path, views->camera);
    if (!gray.ok()) {
      return gray.status();
    }
    std::optional<std::vector<Eigen::Vector2d>> corners = DetectChessboard(*gray, views->board);
    if (corners) {
      views->images.push_back(path);
      views->base_from_flange.push_back(poses[i]);
      views->corners.push_back(std::move(*corners));
    } else {
      views->skipped.push_back(
          {path, fmt::format("{}x{} chessboard not found", views->board.cols, views->board.rows)});
    }
    if (progress) {
      progress(static_cast<int>(i + 1), static_cast<int>(images.size()), path);
    }
  }
  if (views->corners.size() < kMinHandEyeViews) {
    return InvalidArgument("the chessboard was found in {} of {} images; hand-eye needs at least 3",
                           views->corners.size(), images.size());
  }
  return {};
}

StatusOr<std::optional<HandEyeMethod>> ParseMethod(const std::string& text) {
  if (text == "refined") {
    return std::optional<HandEyeMethod>();
  }
  StatusOr<HandEyeMethod> parsed = ParseHandEyeMethod(text);
  if (!parsed.ok()) {
    return InvalidArgument("--method: {} or refined", parsed.status().message());
  }
  return std::optional<HandEyeMethod>(*parsed);
}

// Board, method and camera of a request.
Status LoadSetup(const HandEyeRequest& request, HandEyeViews* views) {
  StatusOr<ChessboardOptions> board = ParseChessboard(request.board, request.square);
  if (!board.ok()) {
    return board.status();
  }
  StatusOr<std::optional<HandEyeMethod>> method = ParseMethod(request.method);
  if (!method.ok()) {
    return method.status();
  }
  StatusOr<CameraModel> camera = ReadCameraModel(request.camera);
  if (!camera.ok()) {
    return camera.status();
  }
  views->board = *board;
  views->method = *method;
  views->camera = *camera;
  return {};
}

YAML::Node Statistics(const HandEyeResult& result, double rms_px) {
  YAML::Node node;
  node["reprojection_rms_px"] = rms_px;
  node["target_position_spread_m"] = result.target_position_spread;
  node["target_rotation_spread_rad"] = result.target_rotation_spread;
  return node;
}

}  // namespace

StatusOr<ChessboardOptions> ParseChessboard(const std::string& corners, double square_size) {
  ChessboardOptions board;
  const size_t x = corners.find('x');
  if (x == std::string::npos || !ParseCount(corners.substr(0, x), &board.cols) ||
      !ParseCount(corners.substr(x + 1), &board.rows)) {
    return InvalidArgument("--board must be COLSxROWS inner corners (e.g. 9x6), not '{}'", corners);
  }
  board.square_size = square_size;
  if (Status s = board.Validate(); !s.ok()) {
    return s;
  }
  return board;
}

StatusOr<std::vector<std::string>> ExpandImageList(const std::string& spec) {
  if (HasWildcard(spec)) {
    return Glob(spec);
  }
  StatusOr<std::string> text = ReadTextFile(spec);
  if (!text.ok()) {
    return NotFound(
        "image list '{}' does not exist (give a glob such as 'DIR/*.jpg' or a text "
        "file with one path per line)",
        spec);
  }
  if (text->find('\0') != std::string::npos) {
    return InvalidArgument("image list '{}' is not a text file", spec);
  }
  const fs::path dir = fs::path(spec).parent_path();
  std::vector<std::string> paths;
  size_t start = 0;
  while (start <= text->size()) {
    size_t end = text->find('\n', start);
    if (end == std::string::npos) {
      end = text->size();
    }
    const std::string_view line = Trim(std::string_view(*text).substr(start, end - start));
    if (!line.empty() && line.front() != '#') {
      const fs::path p{std::string(line)};
      paths.push_back(p.is_absolute() ? p.string() : (dir / p).lexically_normal().string());
    }
    start = end + 1;
  }
  if (paths.empty()) {
    return InvalidArgument("image list '{}' names no images", spec);
  }
  return paths;
}

StatusOr<std::vector<Pose>> ReadFlangePoses(const std::string& path, const KinematicModel* robot) {
  StatusOr<NumberRows> rows = ReadNumberRows(path);
  if (!rows.ok()) {
    return rows.status();
  }
  std::vector<Pose> poses;
  for (size_t i = 0; i < rows->rows.size(); ++i) {
    StatusOr<Pose> pose = FlangePoseOfRow(path, rows->line_numbers[i], rows->rows[i], robot);
    if (!pose.ok()) {
      return pose.status();
    }
    poses.push_back(*pose);
  }
  if (poses.empty()) {
    return ParseError("{}: no flange poses", path);
  }
  return poses;
}

std::string CameraCalibrationFiles::Summary() const {
  return result.Summary() + fmt::format("{} of {} images used; camera written to {}\n",
                                        result.views.size(), num_images, out);
}

StatusOr<CameraCalibrationFiles> CalibrateCameraFiles(const CameraCalibrationRequest& request,
                                                      const CalibrationProgress& progress) {
  StatusOr<ChessboardOptions> board = ParseChessboard(request.board, request.square);
  if (!board.ok()) {
    return board.status();
  }
  StatusOr<std::vector<std::string>> images = ExpandImageList(request.images);
  if (!images.ok()) {
    return images.status();
  }
  CalibrationOptions options;
  options.board = *board;
  options.fix_aspect_ratio = request.fix_aspect;
  StatusOr<CalibrationResult> result =
      CalibrateFromImages(*images, options, ProgressFor(images->size(), progress));
  if (!result.ok()) {
    return result.status();
  }
  const std::string name =
      request.camera_name.empty() ? fs::path(request.out).stem().string() : request.camera_name;
  if (Status s = WriteRosCameraInfo(request.out, MakeCameraInfo(result->camera, name)); !s.ok()) {
    return s;
  }
  return CameraCalibrationFiles{std::move(result).value(), images->size(), request.out};
}

StatusOr<HandEyeViews> LoadHandEyeViews(const HandEyeRequest& request,
                                        const CalibrationProgress& progress) {
  HandEyeViews views;
  if (Status s = LoadSetup(request, &views); !s.ok()) {
    return s;
  }
  std::optional<KinematicModel> robot;
  if (!request.robot.empty()) {
    StatusOr<KinematicModel> model = LoadRobotModel(request.robot);
    if (!model.ok()) {
      return model.status();
    }
    robot = *model;
  }
  StatusOr<std::vector<Pose>> poses =
      ReadFlangePoses(request.flange_poses, robot ? &*robot : nullptr);
  if (!poses.ok()) {
    return poses.status();
  }
  StatusOr<std::vector<std::string>> images = ExpandImageList(request.images);
  if (!images.ok()) {
    return images.status();
  }
  if (images->size() != poses->size()) {
    return InvalidArgument(
        "{} images in '{}' but {} flange poses in '{}': give one pose per image, in the same "
        "order",
        images->size(), request.images, poses->size(), request.flange_poses);
  }
  views.num_images = images->size();
  if (Status s = DetectViews(*images, *poses, ProgressFor(images->size(), progress), &views);
      !s.ok()) {
    return s;
  }
  return views;
}

std::string HandEyeFileText(const HandEyeCalibration& calibration, const HandEyeViews& views) {
  YAML::Emitter yaml;
  yaml.SetDoublePrecision(17);
  YAML::Node root;
  root["flange_from_camera"] = PoseToYaml(calibration.result.flange_from_camera);
  root["base_from_target"] = PoseToYaml(calibration.result.base_from_target);
  root["method"] = calibration.method;
  root["views"] = static_cast<int>(views.corners.size());
  YAML::Node stats = Statistics(calibration.result, calibration.rms_px);
  if (calibration.refinement) {
    stats["reprojection_max_px"] = calibration.refinement->max_px;
    stats["initial_reprojection_rms_px"] = calibration.refinement->initial_rms_px;
    stats["solver_iterations"] = calibration.refinement->iterations;
  }
  root["residuals"] = stats;
  for (const HandEyeMethodResult& m : calibration.closed_form) {
    root["closed_form"][HandEyeMethodName(m.method)] = Statistics(m.result, m.rms_px);
  }
  for (const SkippedImage& s : views.skipped) {
    root["skipped_images"].push_back(s.image_path);
  }
  yaml << root;
  return std::string(
             "# Eye-in-hand calibration written by `vilc calibrate hand-eye`.\n"
             "# flange_from_camera is T_F_C (metres, radians); a rig file reads it with\n"
             "# `hand_eye: <this file>`.\n") +
         yaml.c_str() + "\n";
}

Status WriteHandEyeFile(const std::string& path, const HandEyeCalibration& calibration,
                        const HandEyeViews& views) {
  const HandEyeResult& r = calibration.result;
  if (!r.flange_from_camera.matrix().allFinite() || !r.base_from_target.matrix().allFinite() ||
      !std::isfinite(calibration.rms_px) || !std::isfinite(r.target_position_spread) ||
      !std::isfinite(r.target_rotation_spread)) {
    return InvalidArgument("{}: the hand-eye result is not finite (degenerate views); not written",
                           path);
  }
  return WriteFileAtomic(path, HandEyeFileText(calibration, views));
}

std::string HandEyeSummary(const HandEyeCalibration& calibration, const HandEyeViews& views) {
  const Vector6d v = PoseToVector(calibration.result.flange_from_camera);
  std::string text = fmt::format(
      "hand-eye ({}) from {} of {} views\n"
      "flange_from_camera translation [m]: {:.6f} {:.6f} {:.6f}\n"
      "flange_from_camera rotation vector [rad]: {:.6f} {:.6f} {:.6f}\n"
      "reprojection RMS {:.4f} px; base_from_target spread {:.3f} mm, {:.4f} deg\n",
      calibration.method, views.corners.size(), views.num_images, v[0], v[1], v[2], v[3], v[4],
      v[5], calibration.rms_px, 1e3 * calibration.result.target_position_spread,
      kDegreesPerRadian * calibration.result.target_rotation_spread);
  for (const HandEyeMethodResult& m : calibration.closed_form) {
    text +=
        fmt::format("  {:<10} RMS {:.4f} px, spread {:.3f} mm, {:.4f} deg\n",
                    HandEyeMethodName(m.method), m.rms_px, 1e3 * m.result.target_position_spread,
                    kDegreesPerRadian * m.result.target_rotation_spread);
  }
  if (calibration.refinement) {
    text += fmt::format("  refinement: RMS {:.4f} -> {:.4f} px (max {:.4f} px), {} iterations\n",
                        calibration.refinement->initial_rms_px, calibration.refinement->rms_px,
                        calibration.refinement->max_px, calibration.refinement->iterations);
  }
  for (const SkippedImage& s : views.skipped) {
    text += fmt::format("  skipped {}: {}\n", s.image_path, s.reason);
  }
  return text;
}

}  // namespace vilc
