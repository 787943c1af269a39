#include "vilc/app/sim_commands.h"

#include <memory>
#include <string>

#include <fmt/format.h>

#include "vilc/app/cli.h"
#include "vilc/app/sim_serve_command.h"
#include "vilc/sim/render_files.h"
#include "vilc/sim/run_files.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

// Shipped defaults (configs/ of the source tree this binary was built from).

struct RenderArgs {
  RenderRequest request;
  bool json = false;
};

struct SimRunArgs {
  SimRunRequest request;
  bool json = false;
};

struct PathArgs {
  ScenarioChoice scenario;
  std::string out;
};

struct ReportArgs {
  ScenarioChoice scenario;
  int runs = 200;
  bool json = false;
};

int RunRender(const RenderArgs& args, std::ostream& out, std::ostream& err) {
  const RenderRequest& r = args.request;
  if (Status s =
          CheckOutputsAreNew({{"--scene", r.scene}, {"--camera", r.camera}, {"--rig", r.rig}},
                             {{"--out", r.out}, {"--depth", r.depth}});
      !s.ok()) {
    return ReportError(err, s);
  }
  StatusOr<RenderedView> view = RenderRequestedView(args.request);
  if (!view.ok()) {
    return ReportError(err, view.status());
  }
  ReportWarnings(err, view->result.warnings);
  if (!view->result.status.ok()) {
    return ReportError(err, view->result.status, kExitNotSolved);  // no image is written
  }
  if (Status status = WriteRenderedView(args.request, *view); !status.ok()) {
    return ReportError(err, status);
  }
  if (args.json) {
    return PrintJson(out, err, view->ToJson());
  }
  out << view->Summary(args.request.out);
  return kExitOk;
}

int RunSimRun(const SimRunArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<SimRunSetup> setup = PrepareSimRun(args.request);
  if (!setup.ok()) {
    return ReportError(err, setup.status());
  }
  StatusOr<SimulatedRun> run =
      setup->cell->Execute(setup->commanded, args.request.run,
                           RunRequest{.images = true, .truth_depth = args.request.truth_depth});
  if (!run.ok()) {
    // Nothing is written. Bad commands are invalid input; a view that cannot
    // be rendered (camera inside an object, nothing in view) is a failed run.
    const bool invalid = run.status().code() == StatusCode::kInvalidArgument;
    return ReportError(err, run.status(), invalid ? kExitInvalidInput : kExitNotSolved);
  }
  ReportWarnings(err, run->warnings);
  if (Status s = WriteRunDirectory(*setup, *run); !s.ok()) {
    return ReportError(err, s);
  }
  if (args.json) {
    return PrintJson(out, err, SimulatedRunJson(*setup, *run));
  }
  out << SimulatedRunText(*setup, *run);
  return kExitOk;
}

int RunSimPath(const PathArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<size_t> count = WriteNominalPath(args.scenario, args.out);
  if (!count.ok()) {
    return ReportError(err, count.status());
  }
  out << fmt::format("wrote the {} commanded waypoints of the thesis path to {}\n", *count,
                     args.out);
  return kExitOk;
}

int RunSimReport(const ReportArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<std::unique_ptr<SimulatedCell>> cell = CreateCell(args.scenario, false);
  StatusOr<ScenarioErrors> errors =
      cell.ok() ? MeasureScenarioErrors(**cell, args.runs) : cell.status();
  if (!errors.ok()) {
    return ReportError(err, errors.status());
  }
  const Scenario& scenario = (*cell)->scenario();
  if (args.json) {
    return PrintJson(out, err, ScenarioErrorsJson(scenario, *errors));
  }
  out << ScenarioErrorsText(scenario, *errors);
  return kExitOk;
}

void AddScenarioOptions(CLI::App* command, ScenarioChoice* args) {
  command->add_option("--scenario", args->scenario, "preset name (thesis, cobot) or scenario YAML")
      ->capture_default_str();
  command->add_option("--camera", args->camera, "camera file overriding the scenario's");
  command->add_option("--speed", args->speed, "speed override in (0, 1] instead of the scenario's");
}

}  // namespace

void RegisterSimCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* sim = app.add_subcommand("sim", "The simulated robot cell");
  sim->require_subcommand(1);
  auto render_args = std::make_shared<RenderArgs>();
  RenderRequest& r = render_args->request;
  const std::string config_dir = ShippedConfigDir();
  r.scene = config_dir + "/scenes/thesis_cell.yaml";
  r.camera = config_dir + "/cameras/photonfocus.yaml";
  r.rig = config_dir + "/rigs/irb120_photonfocus.yaml";
  CLI::App* render = sim->add_subcommand("render", "Render one camera image of the cell");
  render->add_option("--scene", r.scene, "scene YAML")->capture_default_str();
  render->add_option("--camera", r.camera, "camera file (ROS camera_info or OpenCV)")
      ->capture_default_str();
  render->add_option("--rig", r.rig, "rig file for --waypoint")->capture_default_str();
  render->add_option("--pose", r.pose,
                     "world_from_camera tx,ty,tz,rx,ry,rz (m, rotation vector rad)");
  render->add_option("--waypoint", r.waypoint,
                     "reference view at waypoint N (0-22) of the thesis path");
  render->add_option("--noise", r.noise, "Gaussian pixel noise sigma (grey levels)");
  render->add_option("--seed", r.seed, "noise seed");
  render->add_option("--out", r.out, "output PNG")->required();
  render->add_option("--depth", r.depth, "also write depth: 16-bit PNG in mm, 0 = nothing");
  render->add_flag("--json", render_args->json, "print the pose used as JSON");
  render->callback(
      [render_args, &out, &err, exit_code] { *exit_code = RunRender(*render_args, out, err); });

  auto run_args = std::make_shared<SimRunArgs>();
  SimRunRequest& s = run_args->request;
  CLI::App* run = sim->add_subcommand(
      "run", "Execute commanded waypoints in the simulated cell and record the run");
  AddScenarioOptions(run, &s.scenario);
  run->add_option("--commanded", s.commanded,
                  "commanded waypoints CSV (waypoint,q1..qn; default: the thesis path)");
  run->add_option("--run", s.run, "run number: 0 = the reference run, 1, 2, ... later runs")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  run->add_option("--out", s.out, "run directory to create (must not exist or be empty)")
      ->required();
  run->add_flag("--truth-depth", s.truth_depth,
                "also write truth/depth/NNNN.png (16-bit mm; for evaluation only)");
  run->add_flag("--json", run_args->json, "print a JSON summary");
  run->callback([run_args, &out, &err, exit_code] { *exit_code = RunSimRun(*run_args, out, err); });

  auto path_args = std::make_shared<PathArgs>();
  CLI::App* path = sim->add_subcommand("path", "Write the thesis path's commanded waypoints (CSV)");
  AddScenarioOptions(path, &path_args->scenario);
  path->add_option("--out", path_args->out, "output CSV")->required();
  path->callback(
      [path_args, &out, &err, exit_code] { *exit_code = RunSimPath(*path_args, out, err); });

  auto report_args = std::make_shared<ReportArgs>();
  CLI::App* report = sim->add_subcommand(
      "report", "Camera error of a scenario without learning: initial ATE and drift (no images)");
  AddScenarioOptions(report, &report_args->scenario);
  report->add_option("--runs", report_args->runs, "runs for the drift curve")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  report->add_flag("--json", report_args->json, "print JSON (with the whole drift curve)");
  report->callback(
      [report_args, &out, &err, exit_code] { *exit_code = RunSimReport(*report_args, out, err); });

  RegisterSimServeCommand(sim, out, err, exit_code);
}

}  // namespace vilc
