#include "vilc/app/odometry_commands.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/app/cli.h"
#include "vilc/camera/camera_io.h"
#include "vilc/geometry/so3.h"
#include "vilc/mapping/feature_map.h"
#include "vilc/odometry/image_pipeline.h"
#include "vilc/odometry/map_reference.h"
#include "vilc/sim/snr_study.h"
#include "vilc/util/config_dir.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

const std::string kConfigDir = ShippedConfigDir();

struct PairArgs {
  std::string camera;
  std::string reference;
  std::string reference_depth;
  std::string reference_map;  // a map directory (vilc map --out, SESSION/reference/map)
  int waypoint = -1;
  double depth_scale = 0.001;
  std::string current;
  std::string residuals = "ml";
  double sigma = 1.0;
  bool no_ransac = false;
  bool json = false;
};

struct StudyArgs {
  std::string preset = "quick";
  std::string out;
  std::string camera = kConfigDir + "/cameras/photonfocus.yaml";
  uint64_t seed = 1;
  bool no_plots = false;
};

int Fail(std::ostream& err, const Status& status, int code = kExitInvalidInput) {
  err << "error: " << status.message() << "\n";
  return code;
}

StatusOr<cv::Mat> ReadImage(const std::string& path, int flags, const char* what) {
  if (!std::filesystem::exists(path)) {
    return NotFound("{} '{}' does not exist", what, path);
  }
  cv::Mat image = cv::imread(path, flags);
  if (image.empty()) {
    return IoError("cannot read {} '{}' as an image", what, path);
  }
  return image;
}

nlohmann::ordered_json EstimateJson(const PairResult& result) {
  const PoseEstimate& e = result.estimate;
  const Eigen::Vector3d r = LogSO3(e.current_from_reference.linear());
  const Eigen::Vector3d t = e.current_from_reference.translation();
  nlohmann::ordered_json covariance = nlohmann::ordered_json::array();
  for (int i = 0; i < 6; ++i) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (int j = 0; j < 6; ++j) {
      row.push_back(e.covariance(i, j));
    }
    covariance.push_back(row);
  }
  return {{"status", OdometryStatusName(e.status)},
          {"message", e.message},
          {"rotation_vector", {r.x(), r.y(), r.z()}},
          {"translation", {t.x(), t.y(), t.z()}},
          {"inliers", e.depth_inliers + e.bearing_inliers},
          {"inliers_with_depth", e.depth_inliers},
          {"inliers_without_depth", e.bearing_inliers},
          {"matches", result.matches},
          {"matches_with_depth", e.depth_matches},
          {"reference_features", result.reference_features},
          {"current_features", result.current_features},
          {"covariance", covariance},
          {"covariance_order", "tx ty tz rx ry rz (rotation as a left perturbation)"},
          {"rms_error_px", e.rms_error_px},
          {"median_error_px", e.median_error_px},
          {"iterations", e.iterations}};
}

// The reference side: an image with an optional depth image, or one
// reference image of a map (its features with the map's depths).
struct Reference {
  CameraModel camera;
  ReferenceView view;
};

StatusOr<Reference> LoadReference(const PairArgs& args) {
  if (args.reference.empty() == args.reference_map.empty()) {
    return InvalidArgument("give either --reference (with --reference-depth) or --reference-map");
  }
  if (!args.reference_map.empty()) {
    if (args.waypoint < 0) {
      return InvalidArgument("--reference-map needs --waypoint N (the reference image's index)");
    }
    StatusOr<FeatureMap> map = LoadFeatureMap(args.reference_map + "/map.vmap");
    if (!map.ok()) {
      return map.status();
    }
    if (!args.camera.empty()) {
      StatusOr<CameraModel> camera = ReadCameraModel(args.camera);
      if (!camera.ok()) {
        return camera.status();
      }
      if (camera->width != map->camera.width || camera->height != map->camera.height) {
        return InvalidArgument("--camera is {}x{}, the map's camera {}x{}", camera->width,
                               camera->height, map->camera.width, map->camera.height);
      }
    }
    StatusOr<ReferenceView> view = ReferenceViewFromMap(*map, args.waypoint);
    if (!view.ok()) {
      return view.status();
    }
    return Reference{map->camera, std::move(view).value()};
  }
  if (args.camera.empty()) {
    return InvalidArgument("--reference needs --camera");
  }
  StatusOr<CameraModel> camera = ReadCameraModel(args.camera);
  if (!camera.ok()) {
    return camera.status();
  }
  StatusOr<cv::Mat> reference = ReadImage(args.reference, cv::IMREAD_GRAYSCALE, "reference image");
  if (!reference.ok()) {
    return reference.status();
  }
  cv::Mat depth;
  if (!args.reference_depth.empty()) {
    StatusOr<cv::Mat> d = ReadImage(args.reference_depth, cv::IMREAD_ANYDEPTH, "reference depth");
    if (!d.ok()) {
      return d.status();
    }
    depth = *d;
    if (depth.type() != CV_16UC1) {
      return InvalidArgument("the reference depth must be a 16-bit single-channel PNG");
    }
  }
  StatusOr<ReferenceView> view = MakeReferenceView(*camera, *reference, depth, args.depth_scale);
  if (!view.ok()) {
    return view.status();
  }
  return Reference{*camera, std::move(view).value()};
}

int RunEstimatePair(const PairArgs& args, std::ostream& out, std::ostream& err) {
  if (args.residuals != "ml" && args.residuals != "demo") {
    return Fail(err, InvalidArgument("--residuals must be demo or ml, not '{}'", args.residuals));
  }
  if (!(args.sigma > 0.0)) {
    return Fail(err, InvalidArgument("--sigma must be positive"));
  }
  StatusOr<Reference> ref = LoadReference(args);
  if (!ref.ok()) {
    return Fail(err, ref.status());
  }
  StatusOr<cv::Mat> current = ReadImage(args.current, cv::IMREAD_GRAYSCALE, "current image");
  if (!current.ok()) {
    return Fail(err, current.status());
  }
  const CameraModel* camera = &ref->camera;
  const ReferenceView* view = &ref->view;
  for (const std::string& w : view->warnings) {
    err << "warning: " << w << "\n";
  }
  PairOptions options;
  options.estimator.solver.residuals =
      args.residuals == "demo" ? ResidualForm::kDemo : ResidualForm::kMl;
  options.estimator.solver.pixel_sigma = args.sigma;
  options.estimator.solver.reference_pixel_sigma = args.sigma;
  options.estimator.ransac = !args.no_ransac;
  const PairResult result = EstimatePair(*camera, *view, *current, options);
  if (result.estimate.status == OdometryStatus::kInvalidInput) {
    return Fail(err, InvalidArgument("{}", result.estimate.message));
  }
  const nlohmann::ordered_json json = EstimateJson(result);
  if (args.json) {
    out << json.dump() << "\n";
  } else {
    out << json.dump(2) << "\n";
  }
  if (!result.estimate.ok()) {
    err << "error: " << OdometryStatusName(result.estimate.status) << ": "
        << result.estimate.message << "\n";
    return kExitNotSolved;
  }
  return kExitOk;
}

int RunSnrStudy(const StudyArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<StudyPreset> preset = MakeStudyPreset(args.preset);
  if (!preset.ok()) {
    return Fail(err, preset.status());
  }
  preset.value().seed = args.seed;
  StatusOr<CameraModel> camera = ReadCameraModel(args.camera);
  if (!camera.ok()) {
    return Fail(err, camera.status());
  }
  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) {
    return Fail(err, IoError("cannot create '{}': {}", args.out, ec.message()));
  }
  const auto start = std::chrono::steady_clock::now();
  const std::vector<StudyResult> results = RunStudy(*preset, *camera);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string summary =
      StudySummary(*preset, results) + fmt::format("\nwall time: {:.1f} s\n", seconds);
  const std::filesystem::path dir(args.out);
  for (const auto& [name, text] :
       {std::pair<std::string, std::string>{"snr_study.csv", StudyCsv(results)},
        {"summary.txt", summary},
        {"plots.gp", StudyGnuplotScript(results)}}) {
    if (Status s = WriteFileAtomic((dir / name).string(), text); !s.ok()) {
      return Fail(err, s);
    }
  }
  out << summary;
  if (!args.no_plots) {
    // Plots by gnuplot (scripts/install-deps installs it); the script stays for later use.
    const std::string command = fmt::format("cd '{}' && gnuplot plots.gp > /dev/null 2>&1",
                                            std::filesystem::absolute(dir).string());
    if (std::system(command.c_str()) != 0) {  // NOLINT(cert-env33-c): fixed command, quoted path
      err << "warning: gnuplot failed or is not installed; run 'gnuplot plots.gp' in " << args.out
          << "\n";
    }
  }
  return kExitOk;
}

}  // namespace

void RegisterOdometryCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto pair = std::make_shared<PairArgs>();
  CLI::App* estimate = app.add_subcommand(
      "estimate-pair",
      "Pose deviation (R, t) = T_Cj_Cgt between a reference image with depth and a current image");
  estimate->add_option("--camera", pair->camera,
                       "camera file (ROS camera_info or OpenCV); with --reference-map the map's");
  estimate->add_option("--reference", pair->reference, "reference image");
  estimate->add_option(
      "--reference-map", pair->reference_map,
      "map directory (vilc map --out, SESSION/reference/map) instead of --reference");
  estimate->add_option("--waypoint", pair->waypoint, "with --reference-map: the reference image");
  estimate->add_option("--reference-depth", pair->reference_depth,
                       "16-bit depth PNG of the reference image (0 = no depth)");
  estimate
      ->add_option("--depth-scale", pair->depth_scale,
                   "metres per depth unit (TUM: 1/5000, mm: 0.001)")
      ->capture_default_str();
  estimate->add_option("--current", pair->current, "current image")->required();
  estimate->add_option("--residuals", pair->residuals, "demo (thesis) or ml")
      ->capture_default_str();
  estimate->add_option("--sigma", pair->sigma, "keypoint noise, pixels")->capture_default_str();
  estimate->add_flag("--no-ransac", pair->no_ransac,
                     "start at zero motion without outlier rejection (thesis)");
  estimate->add_flag("--json", pair->json, "one line of JSON");
  estimate->callback(
      [pair, &out, &err, exit_code] { *exit_code = RunEstimatePair(*pair, out, err); });

  auto study = std::make_shared<StudyArgs>();
  CLI::App* snr = app.add_subcommand(
      "snr-study", "The SNR study of thesis 4.1.4 with both residual forms and the CRLB");
  snr->add_option("--preset", study->preset, "thesis (Table 4.3, 100 trials), quick or efficiency")
      ->capture_default_str();
  snr->add_option("--out", study->out, "output directory (CSV, summary, plots)")->required();
  snr->add_option("--camera", study->camera, "camera file")->capture_default_str();
  snr->add_option("--seed", study->seed, "random seed")->capture_default_str();
  snr->add_flag("--no-plots", study->no_plots, "do not run gnuplot");
  snr->callback([study, &out, &err, exit_code] { *exit_code = RunSnrStudy(*study, out, err); });
}

}  // namespace vilc
