#include "vilc/app/metrics_commands.h"

#include <memory>

#include "vilc/app/cli.h"
#include "vilc/metrics/ate_files.h"

namespace vilc {
namespace {

struct AteArgs {
  AteFilesRequest request;
  bool json = false;
};

int RunAte(const AteArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<StampedTrajectoryError> result = ComputeAteOfFiles(args.request);
  if (!result.ok()) {
    return ReportError(err, result.status());
  }
  const std::string& align = args.request.align;
  if (!args.json) {
    out << AteText(*result, align);
    return kExitOk;
  }
  return PrintJson(out, err, AteJson(*result, align));
}

}  // namespace

void RegisterMetricsCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* metrics = app.add_subcommand("metrics", "Trajectory metrics");
  metrics->require_subcommand(1);
  auto args = std::make_shared<AteArgs>();
  AteFilesRequest& r = args->request;
  CLI::App* ate = metrics->add_subcommand(
      "ate", "Absolute trajectory error of two TUM trajectories (thesis eqs. 2.36-2.41)");
  ate->add_option("--reference", r.reference, "reference TUM trajectory")->required();
  ate->add_option("--estimate", r.estimate, "estimated TUM trajectory")->required();
  ate->add_option("--align", r.align, "none (thesis definition) or se3 (Umeyama, as evo)")
      ->capture_default_str();
  ate->add_option("--max-time-difference", r.max_time_difference,
                  "largest timestamp difference of an associated pair (s)")
      ->capture_default_str();
  ate->add_flag("--json", args->json, "print JSON");
  ate->callback([args, &out, &err, exit_code] { *exit_code = RunAte(*args, out, err); });
}

}  // namespace vilc
