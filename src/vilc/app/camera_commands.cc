#include "vilc/app/camera_commands.h"

#include <memory>
#include <string>

#include <fmt/format.h>

#include "vilc/app/cli.h"
#include "vilc/camera/calibration_files.h"
#include "vilc/camera/camera_limits_report.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

struct HandEyeArgs {
  HandEyeRequest request;
  std::string out;
};

struct LimitsArgs {
  std::string spec;
  bool json = false;
};

template <typename Args>
void AddBoardOptions(CLI::App* command, Args* args) {
  command->add_option("--board", args->board, "inner corners COLSxROWS")->capture_default_str();
  command->add_option("--square", args->square, "square size (m)")->capture_default_str();
}

// Progress lines "WHAT: [done/total] path" on stderr.
CalibrationProgress Progress(std::ostream& err, const char* what) {
  return [&err, what](int done, int total, const std::string& path) {
    err << fmt::format("{}: [{}/{}] {}\n", what, done, total, path);
  };
}

int RunCalibrateCamera(const CameraCalibrationRequest& args, std::ostream& out, std::ostream& err) {
  if (Status s = CheckOutputsAreNew({{"--images", args.images}}, {{"--out", args.out}}); !s.ok()) {
    return ReportError(err, s);
  }
  StatusOr<CameraCalibrationFiles> result =
      CalibrateCameraFiles(args, Progress(err, "calibrate camera"));
  if (!result.ok()) {
    return ReportError(err, result.status());
  }
  out << result->Summary();
  return kExitOk;
}

int RunCalibrateHandEye(const HandEyeArgs& args, std::ostream& out, std::ostream& err) {
  const HandEyeRequest& r = args.request;
  if (Status s = CheckOutputsAreNew({{"--camera", r.camera},
                                     {"--images", r.images},
                                     {"--flange-poses", r.flange_poses},
                                     {"--robot", r.robot}},
                                    {{"--out", args.out}});
      !s.ok()) {
    return ReportError(err, s);
  }
  StatusOr<HandEyeViews> views =
      LoadHandEyeViews(args.request, Progress(err, "calibrate hand-eye"));
  if (!views.ok()) {
    return ReportError(err, views.status());
  }
  StatusOr<HandEyeCalibration> calibration = CalibrateHandEye(
      views->camera, views->board, views->base_from_flange, views->corners, views->method);
  if (!calibration.ok()) {
    return ReportError(err, calibration.status(), kExitNotSolved);
  }
  if (Status s = WriteHandEyeFile(args.out, *calibration, *views); !s.ok()) {
    return ReportError(err, s);
  }
  out << HandEyeSummary(*calibration, *views) << fmt::format("hand-eye written to {}\n", args.out);
  return kExitOk;
}

int RunLimits(const LimitsArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<CameraSpec> spec = ReadCameraSpec(args.spec);
  if (!spec.ok()) {
    return ReportError(err, spec.status());
  }
  const CameraLimits limits = ComputeCameraLimits(*spec);
  out << (args.json ? CameraLimitsJson(*spec, limits) + "\n" : CameraLimitsText(*spec, limits));
  return kExitOk;
}

}  // namespace

void RegisterCameraCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* calibrate = app.add_subcommand("calibrate", "Camera and hand-eye calibration");
  calibrate->require_subcommand(1);

  auto cam = std::make_shared<CameraCalibrationRequest>();
  CLI::App* cam_cmd =
      calibrate->add_subcommand("camera", "Intrinsic calibration from chessboard images");
  cam_cmd->add_option("--images", cam->images, "glob 'DIR/*.jpg' or a file with one path per line")
      ->required();
  AddBoardOptions(cam_cmd, cam.get());
  cam_cmd->add_flag("--fix-aspect", cam->fix_aspect, "keep fx = fy (square pixels)");
  cam_cmd->add_option("--camera-name", cam->camera_name, "camera_name (default: --out's stem)");
  cam_cmd->add_option("--out", cam->out, "camera file to write (ROS camera_info YAML)")->required();
  cam_cmd->callback(
      [cam, &out, &err, exit_code] { *exit_code = RunCalibrateCamera(*cam, out, err); });

  auto he = std::make_shared<HandEyeArgs>();
  HandEyeRequest& r = he->request;
  CLI::App* he_cmd = calibrate->add_subcommand(
      "hand-eye", "Eye-in-hand calibration: camera pose on the flange from board views");
  he_cmd->add_option("--camera", r.camera, "camera file (ROS camera_info or OpenCV YAML)")
      ->required();
  he_cmd->add_option("--images", r.images, "glob or list file, in the order of the poses")
      ->required();
  he_cmd
      ->add_option("--flange-poses", r.flange_poses,
                   "one flange pose per image: CSV tx,ty,tz,rx,ry,rz or TUM lines; joint values "
                   "with --robot")
      ->required();
  AddBoardOptions(he_cmd, &r);
  he_cmd->add_option("--method", r.method, "tsai | park | horaud | daniilidis | refined")
      ->capture_default_str();
  he_cmd->add_option("--robot", r.robot,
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
