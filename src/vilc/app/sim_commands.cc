#include "vilc/app/sim_commands.h"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/app/cli.h"
#include "vilc/camera/camera_io.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/robot/joint_table.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scenario.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/config_dir.h"
#include "vilc/util/file_io.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

// Shipped defaults (configs/ of the source tree this binary was built from).
const std::string kConfigDir = ShippedConfigDir();

struct RenderArgs {
  std::string scene = kConfigDir + "/scenes/thesis_cell.yaml";
  std::string camera = kConfigDir + "/cameras/photonfocus.yaml";
  std::string rig = kConfigDir + "/rigs/irb120_photonfocus.yaml";
  std::string pose;
  int waypoint = -1;
  double noise = 0.0;
  uint64_t seed = 0;
  std::string out;
  std::string depth;
  bool json = false;
};

int Fail(std::ostream& err, const Status& status, int code = kExitInvalidInput) {
  err << "error: " << status.message() << "\n";
  return code;
}

// world_from_camera from --pose, or the reference view at thesis waypoint N:
// FK(q_N) * flange_from_camera of the rig.
StatusOr<Pose> RenderPose(const RenderArgs& args) {
  if ((args.waypoint >= 0) == !args.pose.empty()) {
    return InvalidArgument("give exactly one of --pose and --waypoint");
  }
  if (!args.pose.empty()) {
    StatusOr<std::vector<double>> v = ParseDoubleList(args.pose, 6);
    if (!v.ok()) {
      return InvalidArgument("--pose: {}", v.status().message());
    }
    return PoseFromVector(Eigen::Map<const Vector6d>(v->data()));
  }
  if (args.waypoint >= kThesisWaypoints) {
    return InvalidArgument("--waypoint {} is not in [0, {}]", args.waypoint, kThesisWaypoints - 1);
  }
  StatusOr<Rig> rig = LoadRig(args.rig);
  if (!rig.ok()) {
    return rig.status();
  }
  StatusOr<ThesisPath> path = MakeThesisPath(rig->robot);
  if (!path.ok()) {
    return path.status();
  }
  return rig->WorldFromCamera(path->joints[args.waypoint]);
}

// PNG encoded in memory, then written atomically.
Status WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> buffer;
  if (!cv::imencode(".png", image, buffer)) {
    return IoError("cannot encode '{}' as PNG", path);
  }
  return WriteFileAtomic(path, std::string(buffer.begin(), buffer.end()));
}

// Metric depth (m, 0 = nothing) as 16-bit millimetres, the TUM RGB-D convention.
cv::Mat DepthMillimetres(const cv::Mat& depth) {
  cv::Mat mm;
  depth.convertTo(mm, CV_16U, 1000.0);
  return mm;
}

int RunRender(const RenderArgs& args, std::ostream& out, std::ostream& err) {
  if (args.out.empty()) {
    return Fail(err, InvalidArgument("--out is required"));
  }
  StatusOr<Pose> pose = RenderPose(args);
  if (!pose.ok()) {
    return Fail(err, pose.status());
  }
  StatusOr<Scene> scene = LoadScene(args.scene);
  StatusOr<CameraModel> camera = ReadCameraModel(args.camera);
  if (!scene.ok() || !camera.ok()) {
    return Fail(err, !scene.ok() ? scene.status() : camera.status());
  }
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(*scene, *camera);
  if (!renderer.ok()) {
    return Fail(err, renderer.status());
  }
  SensorOptions sensor;
  sensor.noise_sigma = args.noise;
  sensor.noise_seed = args.seed;
  if (Status status = sensor.Validate(); !status.ok()) {
    return Fail(err, status);
  }
  const RenderResult result = (*renderer)->Render(*pose, sensor);
  for (const std::string& warning : result.warnings) {
    err << "warning: " << warning << "\n";
  }
  if (!result.status.ok()) {
    return Fail(err, result.status, kExitNotSolved);  // no image is written
  }
  if (Status status = WritePng(args.out, result.image); !status.ok()) {
    return Fail(err, status);
  }
  if (!args.depth.empty()) {
    if (Status status = WritePng(args.depth, DepthMillimetres(result.depth)); !status.ok()) {
      return Fail(err, status);
    }
  }
  const Vector6d v = PoseToVector(*pose);
  if (args.json) {
    const nlohmann::ordered_json json = {{"position", {v[0], v[1], v[2]}},
                                         {"rotation_vector", {v[3], v[4], v[5]}},
                                         {"hit_fraction", result.hit_fraction}};
    out << json.dump() << "\n";
  } else {
    out << fmt::format("rendered {}x{} to {} ({:.1f} % of the pixels see the scene)\n",
                       result.image.cols, result.image.rows, args.out, 100.0 * result.hit_fraction);
  }
  return kExitOk;
}

// --- vilc sim run / path / report -------------------------------------------

struct ScenarioArgs {
  std::string scenario = "thesis";
  std::string camera;  // overrides the scenario's camera when set
  double speed = 0.0;  // overrides the scenario's speed when > 0
};

struct RunArgs {
  ScenarioArgs scenario;
  std::string commanded;
  int run = 1;
  std::string out;
  bool truth_depth = false;
  bool json = false;
};

struct PathArgs {
  ScenarioArgs scenario;
  std::string out;
};

struct ReportArgs {
  ScenarioArgs scenario;
  int runs = 200;
  bool json = false;
};

StatusOr<Scenario> ResolveScenario(const ScenarioArgs& args) {
  StatusOr<Scenario> scenario = LoadScenarioByName(args.scenario);
  if (!scenario.ok()) {
    return scenario.status();
  }
  Scenario result = std::move(scenario).value();
  if (!args.camera.empty()) {
    result.camera_file = args.camera;
  }
  if (args.speed != 0.0) {
    result.timing.speed_override = args.speed;
    if (Status s = result.timing.Validate(); !s.ok()) {
      return InvalidArgument("--speed: {}", s.message());
    }
  }
  return result;
}

// The simulated cell of the scenario the arguments name (its scenario() has
// the overrides applied).
StatusOr<std::unique_ptr<SimulatedCell>> CellFor(const ScenarioArgs& args, bool render) {
  StatusOr<Scenario> scenario = ResolveScenario(args);
  if (!scenario.ok()) {
    return scenario.status();
  }
  return SimulatedCell::Create(*scenario, render);
}

void AddScenarioOptions(CLI::App* command, ScenarioArgs* args) {
  command->add_option("--scenario", args->scenario, "preset name (thesis, cobot) or scenario YAML")
      ->capture_default_str();
  command->add_option("--camera", args->camera, "camera file overriding the scenario's");
  command->add_option("--speed", args->speed, "speed override in (0, 1] instead of the scenario's");
}

std::string ImageName(size_t index) { return fmt::format("{:04d}.png", index); }

std::string RunYaml(const Scenario& scenario, const SimulatedRun& run, size_t commanded) {
  YAML::Emitter yaml;
  yaml << YAML::BeginMap;
  yaml << YAML::Key << "scenario" << YAML::Value << scenario.name;
  yaml << YAML::Key << "scenario_file" << YAML::Value << scenario.source;
  yaml << YAML::Key << "seed" << YAML::Value << scenario.seed;
  yaml << YAML::Key << "run" << YAML::Value << run.run;
  yaml << YAML::Key << "waypoints" << YAML::Value << commanded;
  yaml << YAML::Key << "speed" << YAML::Value << scenario.timing.speed_override;
  yaml << YAML::Key << "profile" << YAML::Value << TimingProfileName(scenario.timing.profile);
  yaml << YAML::Key << "duration_s" << YAML::Value << run.duration;
  yaml << YAML::Key << "gain" << YAML::Value << run.gain;
  yaml << YAML::Key << "blur_samples" << YAML::Value << YAML::Flow << run.blur_samples;
  yaml << YAML::Key << "warnings" << YAML::Value << run.warnings;
  yaml << YAML::EndMap;
  return std::string(yaml.c_str()) + "\n";
}

// The run directory (docs/sim.md): images/NNNN.png, joints.csv (measured,
// with the image times), commanded.csv, run.yaml, and truth/ for metrics only.
Status WriteRun(StagedDirectory& staged, const Scenario& scenario,
                const std::vector<JointVector>& commanded, const SimulatedRun& run) {
  const std::string dir = staged.path();
  for (const char* sub : {"images", "truth", "truth/depth"}) {
    if (std::string(sub) == "truth/depth" && run.depths.empty()) {
      continue;
    }
    if (Status s = staged.MakeSubdirectory(sub); !s.ok()) {
      return s;
    }
  }
  JointTable measured;
  std::vector<StampedPose> truth;
  for (size_t i = 0; i < run.waypoints.size(); ++i) {
    measured.joints.push_back(run.waypoints[i].measured_joints);
    measured.times.push_back(run.waypoints[i].time);
    truth.push_back({run.waypoints[i].time, run.waypoints[i].world_from_camera});
    if (!run.images.empty()) {
      if (Status s = WritePng(dir + "/images/" + ImageName(i), run.images[i]); !s.ok()) {
        return s;
      }
    }
    if (!run.depths.empty()) {
      if (Status s =
              WritePng(dir + "/truth/depth/" + ImageName(i), DepthMillimetres(run.depths[i]));
          !s.ok()) {
        return s;
      }
    }
  }
  for (const Status& s :
       {WriteJointTable(dir + "/joints.csv", measured),
        WriteJointTable(dir + "/commanded.csv", JointTable{commanded, {}}),
        WriteTumTrajectory(dir + "/truth/camera_poses.tum", truth),
        WriteFileAtomic(dir + "/run.yaml", RunYaml(scenario, run, commanded.size()))}) {
    if (!s.ok()) {
      return s;
    }
  }
  return staged.Commit();
}

int RunSimRun(const RunArgs& args, std::ostream& out, std::ostream& err) {
  // The output directory first: an existing run is refused before any work.
  StatusOr<StagedDirectory> staged = StagedDirectory::Create(args.out);
  if (!staged.ok()) {
    return Fail(err, staged.status());
  }
  StatusOr<std::unique_ptr<SimulatedCell>> cell = CellFor(args.scenario, true);
  if (!cell.ok()) {
    return Fail(err, cell.status());
  }
  const Scenario& scenario = (*cell)->scenario();
  std::vector<JointVector> commanded = (*cell)->nominal_waypoints();
  if (!args.commanded.empty()) {
    StatusOr<JointTable> table = ReadJointTable(args.commanded, (*cell)->rig().robot.num_joints());
    if (!table.ok()) {
      return Fail(err, table.status());
    }
    commanded = table->joints;
  }
  StatusOr<SimulatedRun> run = (*cell)->Execute(
      commanded, args.run, RunRequest{.images = true, .truth_depth = args.truth_depth});
  if (!run.ok()) {
    // Nothing is written. Bad commands are invalid input; a view that cannot
    // be rendered (camera inside an object, nothing in view) is a failed run.
    return Fail(
        err, run.status(),
        run.status().code() == StatusCode::kInvalidArgument ? kExitInvalidInput : kExitNotSolved);
  }
  for (const std::string& warning : run->warnings) {
    err << "warning: " << warning << "\n";
  }
  if (Status s = WriteRun(*staged, scenario, commanded, *run); !s.ok()) {
    return Fail(err, s);
  }
  if (args.json) {
    const nlohmann::ordered_json json = {{"out", args.out},
                                         {"scenario", scenario.name},
                                         {"run", run->run},
                                         {"waypoints", run->waypoints.size()},
                                         {"duration_s", run->duration},
                                         {"gain", run->gain}};
    out << json.dump() << "\n";
  } else {
    out << fmt::format("run {} of scenario '{}': {} waypoints in {:.2f} s, written to {}\n",
                       run->run, scenario.name, run->waypoints.size(), run->duration, args.out);
  }
  return kExitOk;
}

int RunSimPath(const PathArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<std::unique_ptr<SimulatedCell>> cell = CellFor(args.scenario, false);
  if (!cell.ok()) {
    return Fail(err, cell.status());
  }
  if (Status s = WriteJointTable(args.out, JointTable{(*cell)->nominal_waypoints(), {}}); !s.ok()) {
    return Fail(err, s);
  }
  out << fmt::format("wrote the {} commanded waypoints of the thesis path to {}\n",
                     (*cell)->nominal_waypoints().size(), args.out);
  return kExitOk;
}

nlohmann::ordered_json AteJson(double position, double rotation) {
  return {{"position_m", position}, {"rotation_rad", rotation}};
}

int RunSimReport(const ReportArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<std::unique_ptr<SimulatedCell>> cell = CellFor(args.scenario, false);
  if (!cell.ok()) {
    return Fail(err, cell.status());
  }
  StatusOr<ScenarioErrors> errors = MeasureScenarioErrors(**cell, args.runs);
  if (!errors.ok()) {
    return Fail(err, errors.status());
  }
  const Scenario& scenario = (*cell)->scenario();
  const ScenarioErrors::Point& last = errors->drift.back();
  if (args.json) {
    nlohmann::ordered_json drift = nlohmann::ordered_json::array();
    for (const ScenarioErrors::Point& p : errors->drift) {
      drift.push_back({{"run", p.run}, {"ate", AteJson(p.ate_position, p.ate_rotation)}});
    }
    const nlohmann::ordered_json json = {
        {"scenario", scenario.name},
        {"speed", scenario.timing.speed_override},
        {"initial_ate", AteJson(errors->initial.ate_position, errors->initial.ate_rotation)},
        {"drift_end", AteJson(last.ate_position, last.ate_rotation)},
        {"drift", drift}};
    out << json.dump() << "\n";
    return kExitOk;
  }
  out << fmt::format("scenario '{}' at {:.0f} % speed\n", scenario.name,
                     100.0 * scenario.timing.speed_override);
  out << fmt::format("initial ATE (run 1 vs reference): {:.4f} m / {:.4f} rad\n",
                     errors->initial.ate_position, errors->initial.ate_rotation);
  out << fmt::format("drift without learning (run {} vs run 1): {:.4f} m / {:.4f} rad\n", last.run,
                     last.ate_position, last.ate_rotation);
  return kExitOk;
}

}  // namespace

void RegisterSimCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* sim = app.add_subcommand("sim", "The simulated robot cell");
  sim->require_subcommand(1);
  auto args = std::make_shared<RenderArgs>();
  CLI::App* render = sim->add_subcommand("render", "Render one camera image of the cell");
  render->add_option("--scene", args->scene, "scene YAML")->capture_default_str();
  render->add_option("--camera", args->camera, "camera file (ROS camera_info or OpenCV)")
      ->capture_default_str();
  render->add_option("--rig", args->rig, "rig file for --waypoint")->capture_default_str();
  render->add_option("--pose", args->pose,
                     "world_from_camera tx,ty,tz,rx,ry,rz (m, rotation vector rad)");
  render->add_option("--waypoint", args->waypoint,
                     "reference view at waypoint N (0-22) of the thesis path");
  render->add_option("--noise", args->noise, "Gaussian pixel noise sigma (grey levels)");
  render->add_option("--seed", args->seed, "noise seed");
  render->add_option("--out", args->out, "output PNG")->required();
  render->add_option("--depth", args->depth, "also write depth: 16-bit PNG in mm, 0 = nothing");
  render->add_flag("--json", args->json, "print the pose used as JSON");
  render->callback([args, &out, &err, exit_code] { *exit_code = RunRender(*args, out, err); });

  auto run_args = std::make_shared<RunArgs>();
  CLI::App* run = sim->add_subcommand(
      "run", "Execute commanded waypoints in the simulated cell and record the run");
  AddScenarioOptions(run, &run_args->scenario);
  run->add_option("--commanded", run_args->commanded,
                  "commanded waypoints CSV (waypoint,q1..qn; default: the thesis path)");
  run->add_option("--run", run_args->run, "run number: 0 = the reference run, 1, 2, ... later runs")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  run->add_option("--out", run_args->out, "run directory to create (must not exist or be empty)")
      ->required();
  run->add_flag("--truth-depth", run_args->truth_depth,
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
}

}  // namespace vilc
