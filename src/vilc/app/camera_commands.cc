#include "vilc/app/camera_commands.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/app/cli.h"
#include "vilc/camera/calibration.h"
#include "vilc/camera/camera_io.h"
#include "vilc/camera/camera_limits.h"
#include "vilc/camera/hand_eye.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/pose_yaml.h"
#include "vilc/robot/rig.h"
#include "vilc/util/file_io.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr double kDeg = 180.0 / M_PI;
// Progress lines on stderr only when there are at least this many images.
constexpr int kProgressMinImages = 10;

struct BoardArgs {
  std::string board = "9x6";
  double square = 0.025;
};

struct CalibrateCameraArgs {
  std::string images;
  BoardArgs board;
  bool fix_aspect = false;
  std::string camera_name;
  std::string out;
};

struct HandEyeArgs {
  std::string camera;
  std::string images;
  std::string flange_poses;
  BoardArgs board;
  std::string method = "refined";
  std::string robot;
  std::string out;
};

struct LimitsArgs {
  std::string spec;
  bool json = false;
};

int Fail(std::ostream& err, const Status& status) {
  err << "error: " << status.message() << "\n";
  return kExitInvalidInput;
}

void AddBoardOptions(CLI::App* command, BoardArgs* args) {
  command->add_option("--board", args->board, "inner corners COLSxROWS")->capture_default_str();
  command->add_option("--square", args->square, "square size (m)")->capture_default_str();
}

StatusOr<ChessboardOptions> MakeBoard(const BoardArgs& args) {
  ChessboardOptions board;
  const size_t x = args.board.find('x');
  const auto parse_int = [](const std::string& text, int* value) {
    if (text.empty() || text.size() > 4 ||
        !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      return false;
    }
    *value = std::stoi(text);
    return true;
  };
  if (x == std::string::npos || !parse_int(args.board.substr(0, x), &board.cols) ||
      !parse_int(args.board.substr(x + 1), &board.rows)) {
    return InvalidArgument("--board must be COLSxROWS inner corners (e.g. 9x6), not '{}'",
                           args.board);
  }
  board.square_size = args.square;
  if (Status s = board.Validate(); !s.ok()) {
    return s;
  }
  return board;
}

bool HasWildcard(const std::string& text) { return text.find_first_of("*?[") != std::string::npos; }

// --images: a glob ('DIR/*.jpg', sorted) or a text file with one image path
// per line ('#' comments; relative paths are relative to the list file).
StatusOr<std::vector<std::string>> ExpandImages(const std::string& spec) {
  std::vector<std::string> paths;
  if (HasWildcard(spec)) {
    glob_t matches{};
    const int rc = ::glob(spec.c_str(), 0, nullptr, &matches);
    for (size_t i = 0; rc == 0 && i < matches.gl_pathc; ++i) {
      paths.emplace_back(matches.gl_pathv[i]);
    }
    ::globfree(&matches);
    if (paths.empty()) {
      return NotFound("no images match '{}'", spec);
    }
    std::sort(paths.begin(), paths.end());
    return paths;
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

CalibrationProgress MakeProgress(std::ostream& err, size_t count, const char* what) {
  if (count < static_cast<size_t>(kProgressMinImages)) {
    return {};
  }
  return [&err, what](int done, int total, const std::string& path) {
    err << fmt::format("{}: [{}/{}] {}\n", what, done, total, path);
  };
}

int RunCalibrateCamera(const CalibrateCameraArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<ChessboardOptions> board = MakeBoard(args.board);
  if (!board.ok()) {
    return Fail(err, board.status());
  }
  StatusOr<std::vector<std::string>> images = ExpandImages(args.images);
  if (!images.ok()) {
    return Fail(err, images.status());
  }
  CalibrationOptions options;
  options.board = *board;
  options.fix_aspect_ratio = args.fix_aspect;
  StatusOr<CalibrationResult> result =
      CalibrateFromImages(*images, options, MakeProgress(err, images->size(), "calibrate camera"));
  if (!result.ok()) {
    return Fail(err, result.status());
  }
  const std::string name =
      args.camera_name.empty() ? fs::path(args.out).stem().string() : args.camera_name;
  if (Status s = WriteRosCameraInfo(args.out, MakeCameraInfo(result->camera, name)); !s.ok()) {
    return Fail(err, s);
  }
  out << result->Summary();
  out << fmt::format("{} of {} images used; camera written to {}\n", result->views.size(),
                     images->size(), args.out);
  return kExitOk;
}

// One flange pose per line. Without a robot: "tx,ty,tz,rx,ry,rz" (m,
// rotation vector in rad; commas or spaces) or TUM "t tx ty tz qx qy qz qw".
// With a robot: joint values q1,...,qn, turned into poses by FK. '#' lines
// and a non-numeric first line (a CSV header) are skipped.
StatusOr<std::vector<Pose>> ReadFlangePoses(const std::string& path,
                                            const std::optional<KinematicModel>& robot) {
  StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  std::vector<std::vector<double>> rows;
  std::vector<int> line_numbers;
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
      if (rows.empty() && line_numbers.empty()) {
        line_numbers.push_back(-line_number);  // header seen; only once
        continue;
      }
      return ParseError("{} line {}: not a list of numbers", path, line_number);
    }
    rows.push_back(std::move(values));
    line_numbers.push_back(line_number);
  }
  if (!line_numbers.empty() && line_numbers.front() < 0) {
    line_numbers.erase(line_numbers.begin());
  }
  std::vector<Pose> poses;
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::vector<double>& v = rows[i];
    if (robot) {
      if (static_cast<int>(v.size()) != robot->num_joints()) {
        return ParseError("{} line {}: expected {} joint values for {}, got {}", path,
                          line_numbers[i], robot->num_joints(), robot->name(), v.size());
      }
      const JointVector q = Eigen::Map<const Eigen::VectorXd>(v.data(), robot->num_joints());
      poses.push_back(robot->FlangePose(q));
    } else if (v.size() == 6) {
      poses.push_back(PoseFromVector(Eigen::Map<const Vector6d>(v.data())));
    } else if (v.size() == 8) {
      const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
      if (std::abs(q.norm() - 1.0) > kTumQuaternionNormTolerance) {
        return ParseError("{} line {}: TUM quaternion has norm {}, not 1", path, line_numbers[i],
                          q.norm());
      }
      poses.push_back(MakePose(q.normalized().toRotationMatrix(), {v[1], v[2], v[3]}));
    } else {
      return ParseError(
          "{} line {}: expected 6 values tx,ty,tz,rx,ry,rz or 8 TUM values t tx ty tz qx qy qz "
          "qw, got {}",
          path, line_numbers[i], v.size());
    }
  }
  if (poses.empty()) {
    return ParseError("{}: no flange poses", path);
  }
  return poses;
}

struct DetectedViews {
  std::vector<std::string> images;
  std::vector<Pose> base_from_flange;
  std::vector<std::vector<Eigen::Vector2d>> corners;
  std::vector<SkippedImage> skipped;
};

StatusOr<DetectedViews> DetectViews(const CameraModel& camera, const ChessboardOptions& board,
                                    const std::vector<std::string>& images,
                                    const std::vector<Pose>& poses, std::ostream& err) {
  DetectedViews views;
  const CalibrationProgress progress = MakeProgress(err, images.size(), "calibrate hand-eye");
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string& path = images[i];
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      return NotFound("image '{}' does not exist", path);
    }
    const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (gray.empty()) {
      return IoError("image '{}' cannot be read as an image", path);
    }
    if (gray.cols != camera.width || gray.rows != camera.height) {
      return InvalidArgument("image '{}' is {}x{}, the camera is {}x{}", path, gray.cols, gray.rows,
                             camera.width, camera.height);
    }
    std::optional<std::vector<Eigen::Vector2d>> corners = DetectChessboard(gray, board);
    if (corners) {
      views.images.push_back(path);
      views.base_from_flange.push_back(poses[i]);
      views.corners.push_back(std::move(*corners));
    } else {
      views.skipped.push_back(
          {path, fmt::format("{}x{} chessboard not found", board.cols, board.rows)});
    }
    if (progress) {
      progress(static_cast<int>(i + 1), static_cast<int>(images.size()), path);
    }
  }
  if (views.corners.size() < 3) {
    return InvalidArgument("the chessboard was found in {} of {} images; hand-eye needs at least 3",
                           views.corners.size(), images.size());
  }
  return views;
}

YAML::Node Statistics(const HandEyeResult& result, double rms_px) {
  YAML::Node node;
  node["reprojection_rms_px"] = rms_px;
  node["target_position_spread_m"] = result.target_position_spread;
  node["target_rotation_spread_rad"] = result.target_rotation_spread;
  return node;
}

std::string FormatHandEyeFile(const HandEyeCalibration& calibration, const DetectedViews& views) {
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

std::string HandEyeSummary(const HandEyeCalibration& calibration, const DetectedViews& views,
                           size_t num_images) {
  const Vector6d v = PoseToVector(calibration.result.flange_from_camera);
  std::string text = fmt::format(
      "hand-eye ({}) from {} of {} views\n"
      "flange_from_camera translation [m]: {:.6f} {:.6f} {:.6f}\n"
      "flange_from_camera rotation vector [rad]: {:.6f} {:.6f} {:.6f}\n"
      "reprojection RMS {:.4f} px; base_from_target spread {:.3f} mm, {:.4f} deg\n",
      calibration.method, views.corners.size(), num_images, v[0], v[1], v[2], v[3], v[4], v[5],
      calibration.rms_px, 1e3 * calibration.result.target_position_spread,
      kDeg * calibration.result.target_rotation_spread);
  for (const HandEyeMethodResult& m : calibration.closed_form) {
    text += fmt::format(
        "  {:<10} RMS {:.4f} px, spread {:.3f} mm, {:.4f} deg\n", HandEyeMethodName(m.method),
        m.rms_px, 1e3 * m.result.target_position_spread, kDeg * m.result.target_rotation_spread);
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

int RunCalibrateHandEye(const HandEyeArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<ChessboardOptions> board = MakeBoard(args.board);
  if (!board.ok()) {
    return Fail(err, board.status());
  }
  std::optional<HandEyeMethod> method;
  if (args.method != "refined") {
    StatusOr<HandEyeMethod> parsed = ParseHandEyeMethod(args.method);
    if (!parsed.ok()) {
      return Fail(err, InvalidArgument("--method: {} or refined", parsed.status().message()));
    }
    method = *parsed;
  }
  StatusOr<CameraModel> camera = ReadCameraModel(args.camera);
  if (!camera.ok()) {
    return Fail(err, camera.status());
  }
  std::optional<KinematicModel> robot;
  if (!args.robot.empty()) {
    StatusOr<KinematicModel> model = LoadRobotModel(args.robot);
    if (!model.ok()) {
      return Fail(err, model.status());
    }
    robot = *model;
  }
  StatusOr<std::vector<Pose>> poses = ReadFlangePoses(args.flange_poses, robot);
  if (!poses.ok()) {
    return Fail(err, poses.status());
  }
  StatusOr<std::vector<std::string>> images = ExpandImages(args.images);
  if (!images.ok()) {
    return Fail(err, images.status());
  }
  if (images->size() != poses->size()) {
    return Fail(err,
                InvalidArgument("{} images in '{}' but {} flange poses in '{}': give one "
                                "pose per image, in the same order",
                                images->size(), args.images, poses->size(), args.flange_poses));
  }
  StatusOr<DetectedViews> views = DetectViews(*camera, *board, *images, *poses, err);
  if (!views.ok()) {
    return Fail(err, views.status());
  }
  StatusOr<HandEyeCalibration> calibration =
      CalibrateHandEye(*camera, *board, views->base_from_flange, views->corners, method);
  if (!calibration.ok()) {
    err << "error: " << calibration.status().message() << "\n";
    return kExitNotSolved;
  }
  if (Status s = WriteFileAtomic(args.out, FormatHandEyeFile(*calibration, *views)); !s.ok()) {
    return Fail(err, s);
  }
  out << HandEyeSummary(*calibration, *views, images->size());
  out << fmt::format("hand-eye written to {}\n", args.out);
  return kExitOk;
}

int RunLimits(const LimitsArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<CameraSpec> spec = ReadCameraSpec(args.spec);
  if (!spec.ok()) {
    return Fail(err, spec.status());
  }
  const CameraLimits l = ComputeCameraLimits(*spec);
  if (args.json) {
    const Json json = {{"camera", spec->name},
                       {"working_distance", spec->working_distance},
                       {"overlap", spec->overlap},
                       {"min_translation_x", l.min_translation_x},
                       {"min_translation_y", l.min_translation_y},
                       {"fov_horizontal", l.fov_horizontal},
                       {"fov_vertical", l.fov_vertical},
                       {"min_angle", l.min_angle},
                       {"min_angle_vertical", l.min_angle_vertical},
                       {"transfer_time", l.transfer_time},
                       {"max_frame_rate", l.max_frame_rate},
                       {"max_rotation_speed_horizontal", l.max_rotation_speed_horizontal},
                       {"max_rotation_speed_vertical", l.max_rotation_speed_vertical},
                       {"pixel_angle_center", l.pixel_angle_center},
                       {"pixel_angle_border", l.pixel_angle_border},
                       {"max_blur_free_speed_center", l.max_blur_free_speed_center},
                       {"max_blur_free_speed_border", l.max_blur_free_speed_border},
                       {"units", "m, rad, s, Hz, rad/s"}};
    out << json.dump(2) << "\n";
    return kExitOk;
  }
  out << fmt::format(
      "camera {} ({}x{} px, {:.2f} um pixels, f = {:.2f} mm, {} {:.3g} Gbit/s, {} bit, exposure "
      "{:.2f} ms)\n",
      spec->name, spec->width_px, spec->height_px, 1e6 * spec->pixel_size, 1e3 * spec->focal_length,
      spec->interface, 1e-9 * spec->bandwidth, spec->bits_per_pixel, 1e3 * spec->exposure);
  out << fmt::format(
      "  min detectable translation (3.1) at {:.3f} m: {:.4f} mm (x), {:.4f} mm (y)\n"
      "  field of view (3.2):                 {:.3f} x {:.3f} deg\n"
      "  min detectable angle (3.3):          {:.5f} deg (horizontal), {:.5f} deg (vertical)\n"
      "  max frame rate (3.4):                {:.3f} Hz (read-out {:.3f} ms)\n"
      "  max rotation speed (3.5), {:.0f} % overlap: {:.2f} deg/s (horizontal FoV), {:.2f} deg/s "
      "(vertical FoV)\n"
      "  max speed for < 1 px blur:           {:.3f} deg/s (image centre), {:.3f} deg/s (border)\n",
      spec->working_distance, 1e3 * l.min_translation_x, 1e3 * l.min_translation_y,
      kDeg * l.fov_horizontal, kDeg * l.fov_vertical, kDeg * l.min_angle,
      kDeg * l.min_angle_vertical, l.max_frame_rate, 1e3 * l.transfer_time, 100.0 * spec->overlap,
      kDeg * l.max_rotation_speed_horizontal, kDeg * l.max_rotation_speed_vertical,
      kDeg * l.max_blur_free_speed_center, kDeg * l.max_blur_free_speed_border);
  return kExitOk;
}

}  // namespace

void RegisterCameraCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* calibrate = app.add_subcommand("calibrate", "Camera and hand-eye calibration");
  calibrate->require_subcommand(1);

  auto cam = std::make_shared<CalibrateCameraArgs>();
  CLI::App* cam_cmd =
      calibrate->add_subcommand("camera", "Intrinsic calibration from chessboard images");
  cam_cmd->add_option("--images", cam->images, "glob 'DIR/*.jpg' or a file with one path per line")
      ->required();
  AddBoardOptions(cam_cmd, &cam->board);
  cam_cmd->add_flag("--fix-aspect", cam->fix_aspect, "keep fx = fy (square pixels)");
  cam_cmd->add_option("--camera-name", cam->camera_name, "camera_name (default: --out's stem)");
  cam_cmd->add_option("--out", cam->out, "camera file to write (ROS camera_info YAML)")->required();
  cam_cmd->callback(
      [cam, &out, &err, exit_code] { *exit_code = RunCalibrateCamera(*cam, out, err); });

  auto he = std::make_shared<HandEyeArgs>();
  CLI::App* he_cmd = calibrate->add_subcommand(
      "hand-eye", "Eye-in-hand calibration: camera pose on the flange from board views");
  he_cmd->add_option("--camera", he->camera, "camera file (ROS camera_info or OpenCV YAML)")
      ->required();
  he_cmd->add_option("--images", he->images, "glob or list file, in the order of the poses")
      ->required();
  he_cmd
      ->add_option("--flange-poses", he->flange_poses,
                   "one flange pose per image: CSV tx,ty,tz,rx,ry,rz or TUM lines; joint values "
                   "with --robot")
      ->required();
  AddBoardOptions(he_cmd, &he->board);
  he_cmd->add_option("--method", he->method, "tsai | park | horaud | daniilidis | refined")
      ->capture_default_str();
  he_cmd->add_option("--robot", he->robot,
                     "'irb120' or a URDF: --flange-poses holds joint values (FK)");
  he_cmd->add_option("--out", he->out, "hand-eye file to write (YAML)")->required();
  he_cmd->callback(
      [he, &out, &err, exit_code] { *exit_code = RunCalibrateHandEye(*he, out, err); });

  CLI::App* camera = app.add_subcommand("camera", "Camera selection");
  camera->require_subcommand(1);
  auto limits = std::make_shared<LimitsArgs>();
  CLI::App* limits_cmd =
      camera->add_subcommand("limits", "Resolution, frame-rate and blur limits (thesis 3.1.2)");
  limits_cmd->add_option("--spec", limits->spec, "camera and lens spec YAML")->required();
  limits_cmd->add_flag("--json", limits->json, "print JSON (SI units)");
  limits_cmd->callback(
      [limits, &out, &err, exit_code] { *exit_code = RunLimits(*limits, out, err); });
}

}  // namespace vilc
