#include "vilc/app/session_commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "vilc/app/cli.h"
#include "vilc/app/experiment.h"
#include "vilc/app/sim_commands.h"
#include "vilc/camera/camera_io.h"
#include "vilc/report/report.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

int Fail(std::ostream& err, const Status& status, int code = kExitInvalidInput) {
  err << "error: " << status.message() << "\n";
  return code;
}

// Bad files and arguments are invalid input (2); anything else that stops
// a step (a view that cannot be rendered, a map without baseline) is 3.
int FailStep(std::ostream& err, const Status& status) {
  const StatusCode code = status.code();
  const bool input = code == StatusCode::kInvalidArgument || code == StatusCode::kNotFound ||
                     code == StatusCode::kParseError;
  return Fail(err, status, input ? kExitInvalidInput : kExitNotSolved);
}

// The simulated cell as both drivers: Execute() renders the run, Images()
// hands out its images.
class SimDriver : public RobotDriver, public CameraDriver {
 public:
  explicit SimDriver(std::unique_ptr<SimulatedCell> cell) : cell_(std::move(cell)) {}

  StatusOr<RobotMotion> Execute(const std::vector<JointVector>& commanded, int run) override {
    StatusOr<SimulatedRun> executed = cell_->Execute(commanded, run);
    if (!executed.ok()) {
      return executed.status();
    }
    RobotMotion motion;
    for (const SimulatedWaypoint& w : executed->waypoints) {
      motion.measured.joints.push_back(w.measured_joints);
      motion.measured.times.push_back(w.time);
      motion.true_camera_poses.push_back({w.time, w.world_from_camera});
    }
    images_ = std::move(executed->images);
    run_ = run;
    return motion;
  }

  StatusOr<std::vector<cv::Mat>> Images(int run, int waypoints) override {
    if (run != run_ || static_cast<int>(images_.size()) != waypoints) {
      return InvalidArgument("no images of run {} ({} waypoints) were taken", run, waypoints);
    }
    return std::move(images_);
  }

  const SimulatedCell& cell() const { return *cell_; }

 private:
  std::unique_ptr<SimulatedCell> cell_;
  std::vector<cv::Mat> images_;
  int run_ = -1;
};

// The experiment of a session with its drivers.
struct Loaded {
  std::unique_ptr<SimDriver> sim;  // null for the files driver
  std::unique_ptr<Experiment> experiment;
  double speed = 1.0;  // the speed override of the runs
};

StatusOr<CellModel> FilesCell(const ExperimentConfig& config) {
  StatusOr<Rig> rig = LoadRig(config.rig);
  if (!rig.ok()) {
    return rig.status();
  }
  StatusOr<CameraModel> camera = ReadCameraModel(config.camera);
  if (!camera.ok()) {
    return camera.status();
  }
  StatusOr<JointTable> task = ReadJointTable(config.trajectory, rig->robot.num_joints());
  if (!task.ok()) {
    return task.status();
  }
  return CellModel{std::move(rig).value(), std::move(camera).value(), task->joints,
                   config.payload_mass};
}

// The payload on the flange: as configured, else the simulated camera's.
double SimPayloadMass(const ExperimentConfig& config, const Scenario& scenario) {
  return config.payload_mass > 0.0 ? config.payload_mass : scenario.runs.mount.camera_mass;
}

// The files a new session will be made from load: a bad camera, rig or
// trajectory file is an error naming it, and no session is created.
Status CheckInputs(const ExperimentConfig& config) {
  if (config.driver == "files") {
    return FilesCell(config).status();
  }
  StatusOr<Scenario> scenario = ScenarioOf(config);
  if (!scenario.ok()) {
    return scenario.status();
  }
  if (StatusOr<CameraModel> camera = ReadCameraModel(scenario->camera_file); !camera.ok()) {
    return camera.status();
  }
  if (!config.trajectory.empty()) {
    return ReadJointTable(config.trajectory).status();
  }
  return Status::Ok();
}

StatusOr<Loaded> Load(Session session) {
  const ExperimentConfig& config = session.config();
  Loaded loaded;
  std::optional<CellModel> cell;
  if (config.driver == "sim") {
    StatusOr<Scenario> scenario = ScenarioOf(config);
    if (!scenario.ok()) {
      return scenario.status();
    }
    StatusOr<std::unique_ptr<SimulatedCell>> sim = SimulatedCell::Create(*scenario);
    if (!sim.ok()) {
      return sim.status();
    }
    cell.emplace(CellModel{(*sim)->rig(), (*sim)->camera(), (*sim)->nominal_waypoints(),
                           SimPayloadMass(config, *scenario)});
    if (!config.trajectory.empty()) {
      StatusOr<JointTable> task = ReadJointTable(config.trajectory, cell->rig.robot.num_joints());
      if (!task.ok()) {
        return task.status();
      }
      cell->task = task->joints;
    }
    loaded.speed = scenario->timing.speed_override;
    loaded.sim = std::make_unique<SimDriver>(std::move(sim).value());
  } else {
    StatusOr<CellModel> files = FilesCell(config);
    if (!files.ok()) {
      return files.status();
    }
    cell.emplace(std::move(files).value());
    // A real cell: the configured speed override, if any, for the report.
    loaded.speed = config.speed > 0.0 ? config.speed : 1.0;
  }
  RobotDriver* robot = loaded.sim.get();
  CameraDriver* camera = loaded.sim.get();
  StatusOr<std::unique_ptr<Experiment>> experiment =
      Experiment::Open(std::move(session), std::move(*cell), robot, camera);
  if (!experiment.ok()) {
    return experiment.status();
  }
  loaded.experiment = std::move(experiment).value();
  return loaded;
}

// The cell of a session for its report, without a simulator: the nominal rig
// and camera, and the payload's mass.
StatusOr<CellModel> ReportCell(const ExperimentConfig& config) {
  if (config.driver != "sim") {
    return FilesCell(config);
  }
  StatusOr<Scenario> scenario = ScenarioOf(config);
  if (!scenario.ok()) {
    return scenario.status();
  }
  StatusOr<Rig> rig = LoadRig(scenario->rig_file);
  StatusOr<CameraModel> camera = ReadCameraModel(scenario->camera_file);
  for (const Status& s : {rig.status(), camera.status()}) {
    if (!s.ok()) {
      return s;
    }
  }
  return CellModel{std::move(rig).value(), *camera, {}, SimPayloadMass(config, *scenario)};
}

// Progress lines with the time left, estimated from the mean time per run of
// this invocation (a resumed session counts from the first run it reports).
class ProgressPrinter {
 public:
  ProgressPrinter(std::ostream& err, std::string label, bool quiet)
      : err_(err), label_(std::move(label)), quiet_(quiet), start_(Clock::now()) {}

  void operator()(const Progress& p) {
    if (quiet_) {
      return;
    }
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    if (first_run_ == 0) {
      first_run_ = std::max(p.run, 1);
    }
    std::string left;
    if (p.step == "updated" && p.run >= 1) {
      const double per_run = elapsed / (p.run - first_run_ + 1);
      left = fmt::format(" [{:.0f} s, about {:.0f} s left at most]", elapsed,
                         per_run * std::max(0, p.max_runs - p.run));
    }
    if (p.step == "updated" || p.run == 0 || p.step == "waiting") {
      err_ << fmt::format("{}run {}/{} {}: {}{}\n", label_, p.run, p.max_runs, p.step, p.message,
                          left);
    }
  }

 private:
  std::ostream& err_;
  std::string label_;
  bool quiet_;
  Clock::time_point start_;
  int first_run_ = 0;  // the first run this invocation reported; 0 before any
};

// summary.json and the report page (report/report.h) in `dir`.
Status WriteSummary(const std::string& dir, const Json& summary) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return IoError("cannot create '{}': {}", dir, ec.message());
  }
  if (Status s = WriteFileAtomic(dir + "/summary.json", summary.dump(2) + "\n"); !s.ok()) {
    return s;
  }
  return report::WriteReport(nlohmann::json::parse(summary.dump()), dir);
}

Json SessionConfigJson(const ExperimentConfig& config) {
  return {{"driver", config.driver},
          {"scenario", config.driver == "sim" ? config.scenario : std::string("-")},
          {"law", config.learning ? config.ilc.law : std::string("none")},
          {"error_model", config.error_model},
          {"max_step_rad", config.ilc.safety.max_step},
          {"max_runs", config.stop.max_runs}};
}

Json SummaryOf(const std::string& mode, double wall_time, const Json& config, Json trials) {
  return {{"schema", "vilc-summary/1"},
          {"wall_time_s", wall_time},
          {"mode", mode},
          {"config", config},
          {"trials", std::move(trials)}};
}

// Runs (or resumes) one session to its end and writes its report.
int Drive(Session session, bool quiet, std::ostream& out, std::ostream& err) {
  const auto start = Clock::now();
  const std::string label = fmt::format("[{}] ", LawLabel(session.config()));
  StatusOr<Loaded> loaded = Load(std::move(session));
  if (!loaded.ok()) {
    return Fail(err, loaded.status());
  }
  ProgressPrinter printer(err, label, quiet);
  StatusOr<StepOutcome> outcome = loaded->experiment->RunToEnd(std::ref(printer));
  if (!outcome.ok()) {
    return FailStep(err, outcome.status());
  }
  const Session& s = loaded->experiment->session();
  if (*outcome == StepOutcome::kWaitingData) {
    out << fmt::format("waiting for the recording of run {}: see {}\n",
                       loaded->experiment->next_run(), s.dir());
    return kExitOk;
  }
  StatusOr<Json> trial = TrialSummary(s, loaded->speed, loaded->experiment->cell());
  if (!trial.ok()) {
    return Fail(err, trial.status(), kExitNotSolved);
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const Json summary =
      SummaryOf("session", wall, SessionConfigJson(s.config()), Json::array({*trial}));
  if (Status st = WriteSummary(s.ReportDir(), summary); !st.ok()) {
    return Fail(err, st);
  }
  out << fmt::format("session {} done: {} runs; report in {}\n", s.dir(), (*trial)["runs"].size(),
                     s.ReportDir());
  return kExitOk;
}

// --- vilc run / resume / report ------------------------------------------------

struct RunArgs {
  std::string config;
  std::string out;
  bool quiet = false;
};

int RunRun(const RunArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<ExperimentConfig> config = LoadExperimentConfig(args.config);
  if (!config.ok()) {
    return Fail(err, config.status());
  }
  if (Status s = CheckInputs(*config); !s.ok()) {
    return Fail(err, s);
  }
  StatusOr<Session> session = Session::Create(args.out, *config);
  if (!session.ok()) {
    return Fail(err, session.status());
  }
  return Drive(std::move(session).value(), args.quiet, out, err);
}

struct SessionArgs {
  std::string session;
  std::string out;
  bool quiet = false;
};

int RunResume(const SessionArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<Session> session = Session::Open(args.session);
  if (!session.ok()) {
    return Fail(err, session.status());
  }
  return Drive(std::move(session).value(), args.quiet, out, err);
}

int RunReport(const SessionArgs& args, std::ostream& out, std::ostream& err) {
  // Read only: a report of a session that another process is running.
  StatusOr<Session> session = Session::Open(args.session, SessionAccess::kRead);
  if (!session.ok()) {
    return Fail(err, session.status());
  }
  double speed = session->config().speed > 0.0 ? session->config().speed : 1.0;
  if (session->config().driver == "sim") {
    StatusOr<Scenario> scenario = ScenarioOf(session->config());
    if (!scenario.ok()) {
      return Fail(err, scenario.status());
    }
    speed = scenario->timing.speed_override;
  }
  StatusOr<CellModel> cell = ReportCell(session->config());
  if (!cell.ok()) {
    return Fail(err, cell.status());
  }
  StatusOr<Json> trial = TrialSummary(*session, speed, *cell);
  if (!trial.ok()) {
    return Fail(err, trial.status());
  }
  const std::string dir = args.out.empty() ? session->ReportDir() : args.out;
  if (Status s = WriteSummary(dir, SummaryOf("session", 0.0, SessionConfigJson(session->config()),
                                             Json::array({*trial})));
      !s.ok()) {
    return Fail(err, s);
  }
  out << fmt::format("summary of {} written to {}/summary.json and report.html\n", args.session,
                     dir);
  return kExitOk;
}

// --- vilc session next / update (files driver) ---------------------------------

int RunSessionStep(const SessionArgs& args, bool process_data, std::ostream& out,
                   std::ostream& err) {
  StatusOr<Session> session = Session::Open(args.session);
  if (!session.ok()) {
    return Fail(err, session.status());
  }
  if (session->config().driver != "files") {
    return Fail(err, InvalidArgument("{} runs the '{}' driver: use `vilc resume`", args.session,
                                     session->config().driver));
  }
  StatusOr<Loaded> loaded = Load(std::move(session).value());
  if (!loaded.ok()) {
    return Fail(err, loaded.status());
  }
  ProgressPrinter printer(err, "", args.quiet);
  StatusOr<StepOutcome> outcome = loaded->experiment->RunToEnd(std::ref(printer), process_data);
  if (!outcome.ok()) {
    return FailStep(err, outcome.status());
  }
  const Session& s = loaded->experiment->session();
  if (*outcome == StepOutcome::kDone) {
    out << fmt::format("learning has stopped; `vilc report {}` writes the summary\n", s.dir());
    return kExitOk;
  }
  const std::string dir = s.RunDir(loaded->experiment->next_run());
  out << fmt::format(
      "next: run the robot through {}/commanded.csv (RAPID: commanded.mod); put one image per "
      "waypoint in {}/images/NNNN.png and the joint log in {}/joints.csv "
      "(waypoint,time,q1..qn), then `vilc session update {}`\n",
      dir, dir, dir, s.dir());
  return kExitOk;
}

// --- vilc demo -------------------------------------------------------------------

struct DemoArgs {
  std::string out = "vilc_demo";
  std::string camera;  // empty: the binned camera, or the full one with --full
  bool full = false;
  int runs = 0;         // > 0: the runs of every trial, instead of the experiment's
  bool resume = false;  // continue the demo in `out`, with the options it was started with
  std::vector<std::string> trials;  // non-empty: run only these trials now
  bool quiet = false;
};

struct Trial {
  std::string law;
  double speed = 0.4;
  int runs = 0;
  bool learning = true;
  bool static_mount = false;
  std::string kind = "learning";  // learning | static | drift
  bool drift_prediction = false;  // the law learns the mount's drift too (ilc/drift_prediction.h)
};

// The demo's drift prediction: the whole change of the last run ahead.
constexpr double kDemoDriftGain = 1.0;

ExperimentConfig TrialConfig(const Trial& trial, const std::string& camera) {
  ExperimentConfig config;
  config.driver = "sim";
  config.scenario = "thesis";
  config.camera = camera;
  config.speed = trial.speed;
  config.learning = trial.learning;
  config.static_mount = trial.static_mount;
  config.ilc.law = trial.law;
  if (trial.drift_prediction) {
    config.drift_prediction.gain = kDemoDriftGain;
  }
  // The thesis mount droops by 0.3 rad: near the wrist singularity of the
  // path the wrist joints must move by more than 1 rad to compensate.
  config.ilc.safety.max_step = 0.5;
  config.stop.max_runs = trial.runs;
  // The demo shows the whole way down to the noise floor: no early stop.
  config.stop.position_ate = 1e-9;
  config.stop.rotation_ate = 1e-9;
  return config;
}

// The trial's law as LawLabel names it, also for the trials without learning
// (static_thesis_10).
std::string LawLabel(const Trial& trial) {
  ExperimentConfig config = TrialConfig(trial, "");
  config.learning = true;
  return LawLabel(config);
}

// The name of a trial's session directory and record: KIND_LAW_SPEED.
std::string TrialName(const Trial& trial) {
  return fmt::format("{}_{}_{:02.0f}", trial.kind, LawLabel(trial), 100.0 * trial.speed);
}

std::vector<Trial> DemoTrials(bool full, const std::string& best, int runs) {
  std::vector<Trial> trials;
  if (!full) {
    trials.push_back({"thesis", 0.4, 35});
    trials.push_back({best, 0.4, 15});
    // The same law with the creep of the mount predicted one run ahead.
    trials.push_back({best, 0.4, 15, true, false, "learning", true});
  } else {
    for (double speed : {0.1, 0.2, 0.3, 0.4}) {
      trials.push_back({"thesis", speed, 100});
      trials.push_back({best, speed, 100});
      // Thesis Table 4.5: the reference mount in every run, no learning.
      trials.push_back({"thesis", speed, 20, false, true, "static"});
    }
    // Thesis Fig. 4.9: the flexible mount without learning, 200 runs at 40 %.
    trials.push_back({"thesis", 0.4, 200, false, false, "drift"});
  }
  if (runs > 0) {
    for (Trial& trial : trials) {
      trial.runs = runs;
    }
  }
  return trials;
}

// OUT/demo.json: the options a demo was started with and the compute time
// spent on it so far, in all and per trial, so that `vilc demo --resume`
// continues it with the same trials and reports the time of all its
// invocations together.
struct DemoState {
  bool full = false;
  std::string camera;  // empty: the shipped camera of the mode
  int runs = 0;
  double compute_time_s = 0.0;
  int invocations = 0;
  std::map<std::string, double> trial_time_s;
};

std::string DemoStatePath(const std::string& out) { return out + "/demo.json"; }

// The camera file of a demo: the one it was given, or the shipped thesis
// camera binned 4x4 (512x272, a demo within minutes) or at 2048x1088 (--full).
std::string DemoCamera(const DemoState& state) {
  if (!state.camera.empty()) {
    return state.camera;
  }
  return ShippedConfigDir() +
         (state.full ? "/cameras/photonfocus.yaml" : "/cameras/photonfocus_binned4.yaml");
}

Status WriteDemoState(const std::string& out, const DemoState& state) {
  const Json json = {{"schema", "vilc-demo/1"},
                     {"mode", state.full ? "full" : "default"},
                     {"camera", state.camera},
                     {"runs", state.runs},
                     {"compute_time_s", state.compute_time_s},
                     {"invocations", state.invocations},
                     {"trial_time_s", state.trial_time_s}};
  return WriteFileAtomic(DemoStatePath(out), json.dump(2) + "\n");
}

StatusOr<DemoState> ReadDemoState(const std::string& out) {
  const std::string path = DemoStatePath(out);
  if (!fs::exists(path)) {
    return NotFound("'{}' holds no demo to resume: it has no demo.json", out);
  }
  StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  try {
    const Json json = Json::parse(*text);
    DemoState state;
    state.full = json.at("mode").get<std::string>() == "full";
    state.camera = json.at("camera").get<std::string>();
    state.runs = json.at("runs").get<int>();
    state.compute_time_s = json.at("compute_time_s").get<double>();
    state.invocations = json.at("invocations").get<int>();
    if (json.contains("trial_time_s")) {
      state.trial_time_s = json.at("trial_time_s").get<std::map<std::string, double>>();
    }
    return state;
  } catch (const nlohmann::json::exception& e) {
    return ParseError("{}: {}", path, e.what());
  }
}

// The demo's options: from the arguments for a new demo, from demo.json for
// --resume (which then takes no other options).
StatusOr<DemoState> StartDemo(const DemoArgs& args) {
  if (args.resume) {
    if (args.full || !args.camera.empty() || args.runs != 0) {
      return InvalidArgument(
          "--resume continues the demo in '{}' with the options it was started with: give no "
          "--full, --camera or --runs",
          args.out);
    }
    return ReadDemoState(args.out);
  }
  if (fs::exists(args.out) && !fs::is_empty(args.out)) {
    return InvalidArgument("'{}' exists and is not empty (--resume continues a demo there)",
                           args.out);
  }
  if (args.runs < 0) {
    return InvalidArgument("--runs must be > 0, got {}", args.runs);
  }
  DemoState state;
  state.full = args.full;
  state.runs = args.runs;
  state.camera = args.camera.empty() ? std::string() : fs::absolute(args.camera).string();
  return state;
}

// --trials must name trials of the demo.
Status CheckTrialSelection(const std::vector<Trial>& trials,
                           const std::vector<std::string>& selected) {
  std::vector<std::string> names;
  names.reserve(trials.size());
  for (const Trial& trial : trials) {
    names.push_back(TrialName(trial));
  }
  for (const std::string& name : selected) {
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      return InvalidArgument("--trials: this demo has no trial '{}' (its trials: {})", name,
                             fmt::join(names, ", "));
    }
  }
  return Status::Ok();
}

// The session of a trial: new, or the one an interrupted demo left, which
// must have been made for this trial.
StatusOr<Session> TrialSession(const std::string& dir, const ExperimentConfig& config) {
  if (!fs::exists(dir + "/session.yaml")) {
    if (Status s = CheckInputs(config); !s.ok()) {
      return s;
    }
    return Session::Create(dir, config);
  }
  // Read first: a session of another experiment is left as it is.
  StatusOr<Session> found = Session::Open(dir, SessionAccess::kRead);
  if (!found.ok()) {
    return found.status();
  }
  // A session names its copies of the files (session/session_inputs.h): compare what it was given.
  if (FormatExperimentConfig(ConfigAsGiven(found->config())) != FormatExperimentConfig(config)) {
    return InvalidArgument("{} is not a session of this demo: its session.yaml differs", dir);
  }
  return Session::Open(dir);
}

// OUT/trials/NAME.json: a finished trial's summary with what identifies it
// and its compute time. The records are the demo's result: a demo whose
// trials ran in several places (each `--trials ...` into its own OUT) is
// assembled by copying their records and demo.json into one OUT and
// `vilc demo --resume` there.
std::string TrialRecordPath(const std::string& out, const Trial& trial) {
  return fmt::format("{}/trials/{}.json", out, TrialName(trial));
}

Json TrialIdentity(const Trial& trial, const std::string& camera) {
  return {{"name", TrialName(trial)},
          {"kind", trial.kind},
          {"law", LawLabel(trial)},
          {"speed", trial.speed},
          {"max_runs", trial.runs},
          {"learning", trial.learning},
          {"static_mount", trial.static_mount},
          {"camera", fs::path(camera).filename().string()}};
}

// The record of a finished trial, or nullopt if it has not finished.
StatusOr<std::optional<Json>> ReadTrialRecord(const std::string& out, const Trial& trial,
                                              const std::string& camera) {
  const std::string path = TrialRecordPath(out, trial);
  if (!fs::exists(path)) {
    return std::optional<Json>();
  }
  StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  Json record;
  try {
    record = Json::parse(*text);
    if (record.at("schema") != "vilc-demo-trial/1" || !record.at("summary").is_object() ||
        !record.at("compute_time_s").is_number()) {
      return ParseError("{}: not a vilc-demo-trial/1 record", path);
    }
  } catch (const nlohmann::json::exception& e) {
    return ParseError("{}: {}", path, e.what());
  }
  if (record.at("trial") != TrialIdentity(trial, camera)) {
    return InvalidArgument("{} is a trial of another demo: it was made for {}, this demo's is {}",
                           path, record.at("trial").dump(), TrialIdentity(trial, camera).dump());
  }
  return std::optional<Json>(std::move(record));
}

// Writes the record of a finished trial; the record.
StatusOr<Json> WriteTrialRecord(const std::string& out, const Trial& trial,
                                const std::string& camera, double compute_time_s, Json summary) {
  std::error_code ec;
  fs::create_directories(out + "/trials", ec);
  if (ec) {
    return IoError("cannot create '{}/trials': {}", out, ec.message());
  }
  Json record = {{"schema", "vilc-demo-trial/1"},
                 {"trial", TrialIdentity(trial, camera)},
                 {"compute_time_s", compute_time_s},
                 {"summary", std::move(summary)}};
  if (Status s = WriteFileAtomic(TrialRecordPath(out, trial), record.dump(1) + "\n"); !s.ok()) {
    return s;
  }
  return record;
}

// Table 4.5 (static) or Fig. 4.9 (drift) from a trial without learning.
Json StaticEntry(const Json& trial) {
  std::vector<double> ep, er, tp, tr;
  for (const auto& r : trial["runs"]) {
    ep.push_back(r["ate_estimated"]["position_m"].get<double>());
    er.push_back(r["ate_estimated"]["rotation_rad"].get<double>());
    if (r.contains("ate_true")) {
      tp.push_back(r["ate_true"]["position_m"].get<double>());
      tr.push_back(r["ate_true"]["rotation_rad"].get<double>());
    }
  }
  const auto entry = [](const std::vector<double>& p, const std::vector<double>& r) {
    const auto [pm, ps] = MeanAndStd(p);
    const auto [rm, rs] = MeanAndStd(r);
    return Json{
        {"position_m", pm}, {"position_std_m", ps}, {"rotation_rad", rm}, {"rotation_std_rad", rs}};
  };
  return {{"speed", trial["speed"]},
          {"runs", trial["runs"].size()},
          {"tcp_velocity_mps", trial["tcp_velocity_mps"]},
          {"ate_estimated", entry(ep, er)},
          {"ate_true", entry(tp, tr)}};
}

// Fig. 4.9: the ATE of each run against run 1 (`drift_from_first_run` of a
// trial without learning; docs/report.md).
Json DriftRuns(const Json& summary) {
  Json runs = Json::array();
  for (const auto& r : summary.value("drift_from_first_run", Json::array())) {
    runs.push_back({{"run", r["run"]},
                    {"ate_estimated", r["ate_estimated"]},
                    {"ate_true", r.value("ate_true", Json(nullptr))}});
  }
  return runs;
}

// The finished trials' records, sorted into the summary's parts.
struct DemoResults {
  Json learning = Json::array();
  Json baseline = Json::array();
  Json drift;
  std::map<double, Json> rigid;  // Fig. 4.9's rigid mount: the static trials' drift, by speed
  double compute_time_s = 0.0;   // of the finished trials, wherever they ran
  std::vector<std::string> pending;

  void Add(const Trial& trial, const Json& record) {
    const Json& summary = record.at("summary");
    compute_time_s += record.at("compute_time_s").get<double>();
    if (trial.kind == "static") {
      baseline.push_back(StaticEntry(summary));
      if (Json runs = DriftRuns(summary); !runs.empty()) {
        rigid[trial.speed] = std::move(runs);
      }
    } else if (trial.kind == "drift") {
      // A record without the field predates it: `vilc report` of its
      // session gives the trial with it.
      if (Json runs = DriftRuns(summary); !runs.empty()) {
        drift = {{"speed", trial.speed}, {"runs", std::move(runs)}};
      }
    } else {
      learning.push_back(summary);
    }
  }

  // The drift section, with the static trial at the drift's speed as the
  // rigid mount (the thesis' reference); null without a drift trial.
  Json Drift() const {
    Json out = drift;
    if (!out.is_null()) {
      if (auto it = rigid.find(out["speed"].get<double>()); it != rigid.end()) {
        out["rigid"] = it->second;
      }
    }
    return out;
  }
};

// Runs (or continues) the session of one trial to its end; its summary.
// `on_run` is called after every run's update.
StatusOr<Json> RunTrial(const std::string& dir, const Trial& trial, const std::string& camera,
                        bool quiet, std::ostream& err, const std::function<Status()>& on_run) {
  StatusOr<Session> session = TrialSession(dir, TrialConfig(trial, camera));
  if (!session.ok()) {
    return session.status();
  }
  StatusOr<Loaded> loaded = Load(std::move(session).value());
  if (!loaded.ok()) {
    return loaded.status();
  }
  ProgressPrinter printer(
      err, fmt::format("[{} {} {:.0f} %] ", trial.kind, LawLabel(trial), 100.0 * trial.speed),
      quiet);
  Status saved = Status::Ok();
  const auto progress = [&](const Progress& p) {
    printer(p);
    if (p.step == "updated" && saved.ok()) {
      saved = on_run();
    }
  };
  StatusOr<StepOutcome> outcome = loaded->experiment->RunToEnd(progress);
  if (!outcome.ok()) {
    return outcome.status();
  }
  if (!saved.ok()) {
    return saved;
  }
  return TrialSummary(loaded->experiment->session(), loaded->speed, loaded->experiment->cell());
}

int RunDemo(const DemoArgs& args, std::ostream& out, std::ostream& err) {
  const auto start = Clock::now();
  StatusOr<DemoState> started = StartDemo(args);
  if (!started.ok()) {
    return Fail(err, started.status());
  }
  DemoState state = std::move(started).value();
  const std::string camera = DemoCamera(state);
  const std::string best = "norm-optimal";
  const std::vector<Trial> trials = DemoTrials(state.full, best, state.runs);
  if (Status s = CheckTrialSelection(trials, args.trials); !s.ok()) {
    return Fail(err, s);
  }
  std::error_code ec;
  fs::create_directories(args.out, ec);
  if (ec) {
    return Fail(err, IoError("cannot create '{}': {}", args.out, ec.message()));
  }
  // One invocation at a time in a demo directory (its trials' sessions are
  // locked too).
  StatusOr<DirectoryLock> lock = DirectoryLock::Acquire(args.out);
  if (!lock.ok()) {
    return Fail(err, lock.status());
  }
  const double time_before = state.compute_time_s;
  ++state.invocations;
  // demo.json after every run: a killed demo loses at most one run's time.
  std::string current;  // the running trial
  double trial_time_before = 0.0;
  auto trial_start = Clock::now();
  const auto save_state = [&]() {
    const auto now = Clock::now();
    state.compute_time_s = time_before + std::chrono::duration<double>(now - start).count();
    if (!current.empty()) {
      state.trial_time_s[current] =
          trial_time_before + std::chrono::duration<double>(now - trial_start).count();
    }
    return WriteDemoState(args.out, state);
  };
  if (Status s = save_state(); !s.ok()) {
    return Fail(err, s);
  }
  DemoResults results;
  for (const Trial& trial : trials) {
    const std::string name = TrialName(trial);
    StatusOr<std::optional<Json>> record = ReadTrialRecord(args.out, trial, camera);
    if (!record.ok()) {
      return Fail(err, record.status());
    }
    const bool selected = args.trials.empty() || std::find(args.trials.begin(), args.trials.end(),
                                                           name) != args.trials.end();
    if (!record->has_value() && !selected) {
      results.pending.push_back(name);
      continue;
    }
    if (!record->has_value()) {
      current = name;
      const std::string session_dir = args.out + "/sessions/" + name;
      // A resumed trial adds to its time; one without a session starts anew
      // (e.g. rerun after its record and session were removed).
      trial_time_before = fs::exists(session_dir) ? state.trial_time_s[name] : 0.0;
      trial_start = Clock::now();
      StatusOr<Json> summary = RunTrial(session_dir, trial, camera, args.quiet, err, save_state);
      if (!summary.ok()) {
        return FailStep(err, summary.status());
      }
      if (Status s = save_state(); !s.ok()) {
        return Fail(err, s);
      }
      current.clear();
      StatusOr<Json> written = WriteTrialRecord(args.out, trial, camera, state.trial_time_s[name],
                                                std::move(summary).value());
      if (!written.ok()) {
        return Fail(err, written.status());
      }
      results.Add(trial, *written);
      continue;
    }
    results.Add(trial, **record);
  }
  if (Status s = save_state(); !s.ok()) {
    return Fail(err, s);
  }
  Json laws = Json::array();
  for (const Trial& trial : trials) {
    if (trial.learning && std::find(laws.begin(), laws.end(), LawLabel(trial)) == laws.end()) {
      laws.push_back(LawLabel(trial));
    }
  }
  const Json config = {{"scenario", "thesis"}, {"camera", camera},
                       {"laws", laws},         {"error_model", "flange"},
                       {"max_step_rad", 0.5},  {"mode", state.full ? "full" : "default"}};
  // Wall time: the compute time of the trials, over all invocations and
  // wherever they ran, not the time the demo was stopped.
  Json summary = SummaryOf(state.full ? "full" : "default", results.compute_time_s, config,
                           std::move(results.learning));
  summary["invocations"] = state.invocations;
  if (!results.baseline.empty()) {
    summary["static_baseline"] = results.baseline;
  }
  if (Json drift = results.Drift(); !drift.is_null()) {
    summary["drift"] = std::move(drift);
  }
  if (!results.pending.empty()) {
    summary["pending_trials"] = results.pending;
  }
  if (Status s = WriteSummary(args.out, summary); !s.ok()) {
    return Fail(err, s);
  }
  if (!results.pending.empty()) {
    out << fmt::format(
        "demo: {} of {} trials done ({:.0f} s), {} to run ({}): `vilc demo --out {} --resume`; "
        "{}/summary.json and report.html hold the finished ones\n",
        trials.size() - results.pending.size(), trials.size(), results.compute_time_s,
        results.pending.size(), fmt::join(results.pending, ", "), args.out, args.out);
    return kExitOk;
  }
  out << fmt::format("demo done in {:.0f} s: {}/summary.json, {}/report.html\n",
                     results.compute_time_s, args.out, args.out);
  return kExitOk;
}

}  // namespace

StatusOr<Scenario> ScenarioOf(const ExperimentConfig& config) {
  StatusOr<Scenario> scenario = LoadScenarioByName(config.scenario);
  if (!scenario.ok()) {
    return scenario.status();
  }
  if (!config.camera.empty()) {
    scenario->camera_file = config.camera;
  }
  if (config.speed > 0.0) {
    scenario->timing.speed_override = config.speed;
  }
  if (config.static_mount) {
    // Thesis Table 4.5: the reference mount in every run, nothing moved.
    scenario->runs = scenario->reference;
    scenario->scene_changes.clear();
  }
  if (!config.creep) {
    // A repeatable disturbance: the flexible mount sags the same in every run.
    scenario->runs.mount.creep = 0.0;
  }
  return scenario;
}

void RegisterSessionCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto run_args = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "Run a learning experiment into a new session");
  run->add_option("--config", run_args->config, "experiment YAML (docs/session.md)")->required();
  run->add_option("--out", run_args->out, "session directory (new)")->required();
  run->add_flag("--quiet", run_args->quiet, "no progress on stderr");
  run->callback([run_args, &out, &err, exit_code] { *exit_code = RunRun(*run_args, out, err); });

  auto resume_args = std::make_shared<SessionArgs>();
  CLI::App* resume = app.add_subcommand("resume", "Continue a session after an interruption");
  resume->add_option("session", resume_args->session, "session directory")->required();
  resume->add_flag("--quiet", resume_args->quiet, "no progress on stderr");
  resume->callback(
      [resume_args, &out, &err, exit_code] { *exit_code = RunResume(*resume_args, out, err); });

  auto report_args = std::make_shared<SessionArgs>();
  CLI::App* report = app.add_subcommand("report", "Write the summary of a session");
  report->add_option("session", report_args->session, "session directory")->required();
  report->add_option("--out", report_args->out, "output directory (default SESSION/report)");
  report->callback(
      [report_args, &out, &err, exit_code] { *exit_code = RunReport(*report_args, out, err); });

  CLI::App* session = app.add_subcommand("session", "Drive a session of a real cell by files");
  session->require_subcommand(1);
  auto next_args = std::make_shared<SessionArgs>();
  CLI::App* next = session->add_subcommand("next", "Write the command of the next run");
  next->add_option("session", next_args->session, "session directory")->required();
  next->add_flag("--quiet", next_args->quiet, "no progress on stderr");
  next->callback([next_args, &out, &err, exit_code] {
    *exit_code = RunSessionStep(*next_args, false, out, err);
  });
  auto update_args = std::make_shared<SessionArgs>();
  CLI::App* update =
      session->add_subcommand("update", "Estimate the recorded run and write the next command");
  update->add_option("session", update_args->session, "session directory")->required();
  update->add_flag("--quiet", update_args->quiet, "no progress on stderr");
  update->callback([update_args, &out, &err, exit_code] {
    *exit_code = RunSessionStep(*update_args, true, out, err);
  });

  auto demo_args = std::make_shared<DemoArgs>();
  CLI::App* demo = app.add_subcommand("demo", "The thesis experiment in simulation");
  demo->add_option("--out", demo_args->out, "output directory (new, or the one to --resume)")
      ->capture_default_str();
  demo->add_flag("--full", demo_args->full,
                 "the whole thesis experiment (4 speeds x 100 runs, 2048x1088)");
  demo->add_option("--camera", demo_args->camera,
                   "camera file (default: the thesis camera binned 4x4, or at 2048x1088 with "
                   "--full)")
      ->check(CLI::ExistingFile);
  demo->add_option("--runs", demo_args->runs,
                   "runs of every trial (default: 35 for the thesis law, 15 for the others; with "
                   "--full 100, 20 static, 200 drift)");
  demo->add_flag("--resume", demo_args->resume,
                 "continue the interrupted demo in --out with the options it was started with");
  demo->add_option("--trials", demo_args->trials,
                   "run only these trials now, by name (KIND_LAW_SPEED, e.g. learning_thesis_10, "
                   "static_thesis_40, drift_thesis_40); the others stay pending")
      ->delimiter(',');
  demo->add_flag("--quiet", demo_args->quiet, "no progress on stderr");
  demo->callback(
      [demo_args, &out, &err, exit_code] { *exit_code = RunDemo(*demo_args, out, err); });
}

}  // namespace vilc
