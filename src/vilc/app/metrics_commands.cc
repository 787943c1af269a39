#include "vilc/app/metrics_commands.h"

#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/app/cli.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/metrics/trajectory_metrics.h"

namespace vilc {
namespace {

struct AteArgs {
  std::string reference;
  std::string estimate;
  std::string align = "none";
  double max_time_difference = 0.01;
  bool json = false;
};

int RunAte(const AteArgs& args, std::ostream& out, std::ostream& err) {
  if (args.align != "none" && args.align != "se3") {
    err << "error: --align must be none or se3, got '" << args.align << "'\n";
    return kExitInvalidInput;
  }
  if (!(args.max_time_difference >= 0.0)) {
    err << "error: --max-time-difference must be >= 0\n";
    return kExitInvalidInput;
  }
  StatusOr<std::vector<StampedPose>> reference = ReadTumTrajectory(args.reference);
  if (!reference.ok()) {
    err << "error: " << reference.status().message() << "\n";
    return kExitInvalidInput;
  }
  StatusOr<std::vector<StampedPose>> estimate = ReadTumTrajectory(args.estimate);
  if (!estimate.ok()) {
    err << "error: " << estimate.status().message() << "\n";
    return kExitInvalidInput;
  }
  StatusOr<StampedTrajectoryError> result = ComputeStampedTrajectoryError(
      *reference, *estimate, args.align == "se3" ? Alignment::kSe3 : Alignment::kNone,
      args.max_time_difference);
  if (!result.ok()) {
    err << "error: " << result.status().message() << "\n";
    return kExitInvalidInput;
  }
  const TrajectoryError& e = result->error;
  if (args.json) {
    nlohmann::json j;
    j["ate_position_m"] = e.ate_position;
    j["ate_rotation_rad"] = e.ate_rotation;
    j["ate_velocity_mps"] = e.ate_velocity;
    j["pairs"] = result->pairs;
    // The plain position RMS |p_i - p^_i|: evo_ape's translation APE.
    j["rms_position_difference_m"] = e.rms_position_difference;
    j["align"] = args.align;
    out << j.dump(2) << "\n";
  } else {
    out << fmt::format(
        "pairs {}  ATE position {:.6g} m  rotation {:.6g} rad  velocity {:.6g} m/s  "
        "(plain position RMS {:.6g} m, align {})\n",
        result->pairs, e.ate_position, e.ate_rotation, e.ate_velocity, e.rms_position_difference,
        args.align);
  }
  return kExitOk;
}

}  // namespace

void RegisterMetricsCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* metrics = app.add_subcommand("metrics", "Trajectory metrics");
  metrics->require_subcommand(1);
  auto args = std::make_shared<AteArgs>();
  CLI::App* ate = metrics->add_subcommand(
      "ate", "Absolute trajectory error of two TUM trajectories (thesis eqs. 2.36-2.41)");
  ate->add_option("--reference", args->reference, "reference TUM trajectory")->required();
  ate->add_option("--estimate", args->estimate, "estimated TUM trajectory")->required();
  ate->add_option("--align", args->align, "none (thesis definition) or se3 (Umeyama, as evo)")
      ->capture_default_str();
  ate->add_option("--max-time-difference", args->max_time_difference,
                  "largest timestamp difference of an associated pair (s)")
      ->capture_default_str();
  ate->add_flag("--json", args->json, "print JSON");
  ate->callback([args, &out, &err, exit_code] { *exit_code = RunAte(*args, out, err); });
}

}  // namespace vilc
