#include "vilc/app/odometry_commands.h"

#include <memory>
#include <string>
#include <vector>

#include "vilc/app/cli.h"
#include "vilc/odometry/pair_files.h"
#include "vilc/sim/snr_study_files.h"
#include "vilc/util/config_dir.h"

namespace vilc {
namespace {

struct PairArgs {
  PairFilesRequest request;
  bool json = false;
};

struct SnrStudyArgs {
  SnrStudyRequest request;
  bool no_plots = false;
};

int RunEstimatePair(const PairArgs& args, std::ostream& out, std::ostream& err) {
  std::vector<std::string> warnings;
  StatusOr<PairResult> result = EstimatePairFromFiles(args.request, &warnings);
  ReportWarnings(err, warnings);
  if (!result.ok()) {
    return ReportError(err, result.status());
  }
  out << PairResultJson(*result, args.json ? -1 : 2) << "\n";
  if (!result->estimate.ok()) {
    err << "error: " << OdometryStatusName(result->estimate.status) << ": "
        << result->estimate.message << "\n";
    return kExitNotSolved;
  }
  return kExitOk;
}

int RunSnrStudy(const SnrStudyArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<std::string> summary = RunSnrStudyFiles(args.request);
  if (!summary.ok()) {
    return ReportError(err, summary.status());
  }
  out << *summary;
  if (!args.no_plots && !PlotSnrStudy(args.request.out)) {
    err << "warning: gnuplot failed or is not installed; run 'gnuplot plots.gp' in "
        << args.request.out << "\n";
  }
  return kExitOk;
}

}  // namespace

void RegisterOdometryCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto pair = std::make_shared<PairArgs>();
  PairFilesRequest& p = pair->request;
  CLI::App* estimate = app.add_subcommand(
      "estimate-pair",
      "Pose deviation (R, t) = T_Cj_Cgt between a reference image with depth and a current image");
  estimate->add_option("--camera", p.camera,
                       "camera file (ROS camera_info or OpenCV); with --reference-map the map's");
  estimate->add_option("--reference", p.reference, "reference image");
  estimate->add_option(
      "--reference-map", p.reference_map,
      "map directory (vilc map --out, SESSION/reference/map) instead of --reference");
  estimate->add_option("--waypoint", p.waypoint, "with --reference-map: the reference image");
  estimate->add_option("--reference-depth", p.reference_depth,
                       "16-bit depth PNG of the reference image (0 = no depth)");
  estimate
      ->add_option("--depth-scale", p.depth_scale, "metres per depth unit (TUM: 1/5000, mm: 0.001)")
      ->capture_default_str();
  estimate->add_option("--current", p.current, "current image")->required();
  estimate->add_option("--residuals", p.residuals, "demo (thesis) or ml")->capture_default_str();
  estimate->add_option("--sigma", p.sigma, "keypoint noise, pixels")->capture_default_str();
  estimate->add_flag("--no-ransac", p.no_ransac,
                     "start at zero motion without outlier rejection (thesis)");
  estimate->add_flag("--json", pair->json, "one line of JSON");
  estimate->callback(
      [pair, &out, &err, exit_code] { *exit_code = RunEstimatePair(*pair, out, err); });

  auto study = std::make_shared<SnrStudyArgs>();
  SnrStudyRequest& s = study->request;
  s.camera = ShippedConfigDir() + "/cameras/photonfocus.yaml";
  CLI::App* snr = app.add_subcommand(
      "snr-study", "The SNR study of thesis 4.1.4 with both residual forms and the CRLB");
  snr->add_option("--preset", s.preset, "thesis (Table 4.3, 100 trials), quick or efficiency")
      ->capture_default_str();
  snr->add_option("--out", s.out, "output directory (CSV, summary, plots)")->required();
  snr->add_option("--camera", s.camera, "camera file")->capture_default_str();
  snr->add_option("--seed", s.seed, "random seed")->capture_default_str();
  snr->add_flag("--no-plots", study->no_plots, "do not run gnuplot");
  snr->callback([study, &out, &err, exit_code] { *exit_code = RunSnrStudy(*study, out, err); });
}

}  // namespace vilc
