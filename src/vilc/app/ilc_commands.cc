#include "vilc/app/ilc_commands.h"

#include <memory>

#include "vilc/app/cli.h"
#include "vilc/sim/ilc_study.h"

namespace vilc {
namespace {

struct StudyArgs {
  IlcStudyOptions options;
  IlcStudyText text;  // laws and DH errors; empty errors: the defaults of IlcStudyOptions
};

int RunStudyCommand(const StudyArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<IlcStudyOptions> options = ApplyStudyText(args.options, args.text);
  StatusOr<IlcStudy> study = options.ok() ? RunIlcStudy(*options) : options.status();
  if (!study.ok()) {
    return ReportError(err, study.status());
  }
  return PrintJson(out, err, study->ToJson());
}

}  // namespace

void RegisterIlcCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Reports that measure the system");
  bench->require_subcommand(1);
  auto args = std::make_shared<StudyArgs>();
  CLI::App* ilc = bench->add_subcommand(
      "ilc", "Kinematic-only convergence of the learning laws on the thesis path (JSON)");
  ilc->add_option("--laws", args->text.laws, "comma-separated laws")->capture_default_str();
  ilc->add_option("--runs", args->options.runs, "runs per law")->capture_default_str();
  ilc->add_option("--max-step", args->options.max_step, "rad per waypoint and run")
      ->capture_default_str();
  ilc->add_option("--speed", args->options.speed_override, "speed override of the path timing")
      ->capture_default_str();
  ilc->add_option("--joint-offset", args->text.joint_offset,
                  "DH joint offsets of the true arm, 6 values (rad)");
  ilc->add_option("--a-error", args->text.a_error, "DH a errors of the true arm, 6 values (m)");
  ilc->add_option("--d-error", args->text.d_error, "DH d errors of the true arm, 6 values (m)");
  ilc->callback([args, &out, &err, exit_code] { *exit_code = RunStudyCommand(*args, out, err); });
}

}  // namespace vilc
