#include "vilc/experiment/demo.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "vilc/experiment/progress.h"
#include "vilc/experiment/run_metrics.h"
#include "vilc/experiment/session_runner.h"
#include "vilc/experiment/trial_summary.h"
#include "vilc/geometry/pose_yaml.h"
#include "vilc/report/demo_summary.h"
#include "vilc/report/record_fields.h"
#include "vilc/util/config_dir.h"
#include "vilc/util/file_io.h"
#include "vilc/util/range_check.h"
#include "vilc/util/yaml_load.h"

namespace vilc {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// --- the plan ------------------------------------------------------------------

namespace {

const std::set<std::string> kTrialKinds = {"learning", "static", "drift"};
// The largest step per run a plan may allow (rad): the safety projection's
// bound on how far one run moves a waypoint.
constexpr double kMaxDemoStep = 1.0;

StatusOr<DemoTrial> ReadTrial(const YAML::Node& node, const std::string& where) {
  if (!node.IsMap()) {
    return ParseError("{}: a trial must be a map {{law, speed, runs, ...}}", where);
  }
  if (Status s = CheckYamlKeys(node, {"kind", "law", "speed", "runs", "drift_prediction"}, where);
      !s.ok()) {
    return s;
  }
  DemoTrial trial;
  std::string law = LearningLawName(trial.law);
  for (const Status& s :
       {ReadYamlValue(node, "kind", where, &trial.kind), ReadYamlValue(node, "law", where, &law),
        ReadYamlValue(node, "speed", where, &trial.speed),
        ReadYamlValue(node, "runs", where, &trial.runs),
        ReadYamlValue(node, "drift_prediction", where, &trial.drift_prediction)}) {
    if (!s.ok()) {
      return s;
    }
  }
  StatusOr<LearningLawKind> parsed = ParseLearningLaw(law);
  if (!parsed.ok()) {
    return ParseError("{}: {}", where, parsed.status().message());
  }
  trial.law = *parsed;
  return trial;
}

StatusOr<DemoMode> ReadMode(const YAML::Node& modes, const std::string& name,
                            const std::string& source, const fs::path& base) {
  const std::string where = fmt::format("{}: modes.{}", source, name);
  const YAML::Node node = modes[name];
  if (!node || !node.IsMap()) {
    return ParseError("{}: is missing (a map with camera and trials)", where);
  }
  if (Status s = CheckYamlKeys(node, {"camera", "trials"}, where); !s.ok()) {
    return s;
  }
  DemoMode mode;
  if (Status s = ReadYamlValue(node, "camera", where, &mode.camera); !s.ok()) {
    return s;
  }
  if (!mode.camera.empty()) {
    mode.camera = (base / mode.camera).lexically_normal().string();
  }
  const YAML::Node trials = node["trials"];
  if (!trials || !trials.IsSequence()) {
    return ParseError("{}: 'trials' must be a list", where);
  }
  for (size_t i = 0; i < trials.size(); ++i) {
    StatusOr<DemoTrial> trial = ReadTrial(trials[i], fmt::format("{}.trials[{}]", where, i));
    if (!trial.ok()) {
      return trial.status();
    }
    mode.trials.push_back(*trial);
  }
  return mode;
}

Status ReadPlanSettings(const YAML::Node& root, const std::string& source, DemoPlan* plan) {
  const YAML::Node stop = root["stop"];
  if (stop && !stop.IsMap()) {
    return ParseError("{}: 'stop' must be a map", source);
  }
  if (stop) {
    if (Status s = CheckYamlKeys(stop, {"position_ate", "rotation_ate"}, source + ": stop");
        !s.ok()) {
      return s;
    }
  }
  for (const Status& s :
       {ReadYamlValue(root, "scenario", source, &plan->scenario),
        ReadYamlValue(root, "max_step", source, &plan->max_step),
        ReadYamlValue(root, "drift_gain", source, &plan->drift_gain),
        stop ? ReadYamlValue(stop, "position_ate", source + ": stop", &plan->stop_position_ate)
             : Status::Ok(),
        stop ? ReadYamlValue(stop, "rotation_ate", source + ": stop", &plan->stop_rotation_ate)
             : Status::Ok()}) {
    if (!s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

Status ValidateTrial(const DemoTrial& trial, const std::string& where) {
  if (kTrialKinds.count(trial.kind) == 0) {
    return InvalidArgument("{}: kind '{}' is unknown (learning | static | drift)", where,
                           trial.kind);
  }
  if (!(trial.speed > 0.0 && trial.speed <= 1.0)) {
    return InvalidArgument("{}: speed {} is outside (0, 1]", where, trial.speed);
  }
  if (trial.runs < 1) {
    return InvalidArgument("{}: runs must be >= 1, got {}", where, trial.runs);
  }
  if (trial.drift_prediction && !trial.learning()) {
    return InvalidArgument("{}: drift_prediction needs a learning trial", where);
  }
  return Status::Ok();
}

}  // namespace

Status DemoPlan::Validate() const {
  if (scenario.empty()) {
    return InvalidArgument("scenario must be given");
  }
  if (!(max_step > 0.0 && max_step <= kMaxDemoStep)) {
    return InvalidArgument("max_step {} rad is outside (0, {}]", max_step, kMaxDemoStep);
  }
  if (!(stop_position_ate > 0.0 && stop_rotation_ate > 0.0)) {
    return InvalidArgument("stop: position_ate and rotation_ate must be > 0");
  }
  if (!(drift_gain >= 0.0 && drift_gain <= 1.0)) {
    return InvalidArgument("drift_gain {} is outside [0, 1]", drift_gain);
  }
  for (const auto& [name, mode] :
       {std::pair<const char*, const DemoMode*>{"default", &default_mode}, {"full", &full_mode}}) {
    if (mode->trials.empty()) {
      return InvalidArgument("modes.{} has no trials", name);
    }
    for (size_t i = 0; i < mode->trials.size(); ++i) {
      if (Status s = ValidateTrial(mode->trials[i], fmt::format("modes.{}.trials[{}]", name, i));
          !s.ok()) {
        return s;
      }
    }
  }
  return Status::Ok();
}

StatusOr<DemoPlan> LoadDemoPlan(const std::string& path) {
  StatusOr<YAML::Node> loaded = LoadYamlFile(path);
  if (!loaded.ok()) {
    return loaded.status();
  }
  YAML::Node root = *loaded;
  if (!root.IsMap()) {
    return ParseError("{}: a demo plan must be a YAML map", path);
  }
  if (Status s = CheckYamlKeys(root, {"scenario", "max_step", "stop", "drift_gain", "modes"}, path);
      !s.ok()) {
    return s;
  }
  DemoPlan plan;
  if (Status s = ReadPlanSettings(root, path, &plan); !s.ok()) {
    return s;
  }
  if (!root["modes"] || !root["modes"].IsMap()) {
    return ParseError("{}: 'modes' must be a map with 'default' and 'full'", path);
  }
  const fs::path base = fs::absolute(path).parent_path();
  StatusOr<DemoMode> default_mode = ReadMode(root["modes"], "default", path, base);
  StatusOr<DemoMode> full_mode = ReadMode(root["modes"], "full", path, base);
  for (const Status& s : {default_mode.status(), full_mode.status()}) {
    if (!s.ok()) {
      return s;
    }
  }
  plan.default_mode = std::move(default_mode).value();
  plan.full_mode = std::move(full_mode).value();
  if (Status s = plan.Validate(); !s.ok()) {
    return Status(s.code(), fmt::format("{}: {}", path, s.message()));
  }
  return plan;
}

std::string ShippedDemoPlanPath() { return ShippedConfigDir() + "/demo/plan.yaml"; }

// --- the trials ------------------------------------------------------------------

namespace {

// The session configuration of a trial of `plan`.
ExperimentConfig TrialConfig(const DemoTrial& trial, const std::string& camera,
                             const DemoPlan& plan) {
  ExperimentConfig config;
  config.robot.driver = "sim";
  config.camera_driver.driver = "sim";
  config.scenario = plan.scenario;
  config.camera = camera;
  config.speed = trial.speed;
  config.learning = trial.learning();
  config.static_mount = trial.static_mount();
  config.ilc.law = trial.law;
  if (trial.drift_prediction) {
    config.drift_prediction.gain = plan.drift_gain;
  }
  config.ilc.safety.max_step = plan.max_step;
  config.stop.max_runs = trial.runs;
  config.stop.position_ate = plan.stop_position_ate;
  config.stop.rotation_ate = plan.stop_rotation_ate;
  return config;
}

// The trial's law as LawLabel names it, also for the trials without learning
// (static_thesis_10).
std::string LawLabel(const DemoTrial& trial) {
  ExperimentConfig config = TrialConfig(trial, "", DemoPlan{});
  config.learning = true;
  return LawLabel(config);
}

// The name of a trial's session directory and record: KIND_LAW_SPEED.
std::string TrialName(const DemoTrial& trial) {
  return fmt::format("{}_{}_{:02.0f}", trial.kind, LawLabel(trial), 100.0 * trial.speed);
}

// The trials of the mode, with `runs` > 0 replacing every trial's runs.
std::vector<DemoTrial> DemoTrials(const DemoPlan& plan, bool full, int runs) {
  std::vector<DemoTrial> trials = full ? plan.full_mode.trials : plan.default_mode.trials;
  if (runs > 0) {
    for (DemoTrial& trial : trials) {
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
constexpr const char* kDemoStateSchema = "vilc-demo/1";

// The camera file of a demo: the one it was given, or the mode's of the plan.
std::string DemoCamera(const DemoState& state, const DemoPlan& plan) {
  if (!state.camera.empty()) {
    return state.camera;
  }
  return state.full ? plan.full_mode.camera : plan.default_mode.camera;
}

Status WriteDemoState(const std::string& out, const DemoState& state) {
  const Json json = {{"schema", kDemoStateSchema},
                     {"mode", state.full ? "full" : "default"},
                     {"camera", state.camera},
                     {"runs", state.runs},
                     {"compute_time_s", state.compute_time_s},
                     {"invocations", state.invocations},
                     {"trial_time_s", state.trial_time_s}};
  return WriteJson(DemoStatePath(out), json);
}

// Ranges of demo.json: --runs (0 = the plan's) within the stop criteria's,
// a compute time of less than a year, invocations counted from 0.
constexpr ValueRange kDemoRunsRange = ClosedRange(0.0, 1e4, "runs");
constexpr ValueRange kComputeTimeRange = ClosedRange(0.0, 3.2e7, "s");
constexpr ValueRange kInvocationsRange = ClosedRange(0.0, 1e9);

// A number of demo.json in `range`; a whole one when `whole`.
double DemoNumber(const Json& json, const std::string& path, const std::string& key,
                  const ValueRange& range, bool whole) {
  const double value =
      whole ? report::fields::Integer(json, path, key) : report::fields::Number(json, path, key);
  if (!range.Contains(value)) {
    throw report::fields::FieldError(fmt::format(
        "{}: must be in {}, got {}", report::fields::Join(path, key), range.ToString(), value));
  }
  return value;
}

DemoState ParseDemoState(const Json& json) {
  namespace fields = report::fields;
  fields::Object(json, "");
  DemoState state;
  const std::string mode = fields::String(json, "", "mode");
  if (mode != "full" && mode != "default") {
    throw fields::FieldError(
        fmt::format("mode: expected \"default\" or \"full\", got \"{}\"", mode));
  }
  state.full = mode == "full";
  state.camera = fields::String(json, "", "camera");
  state.runs = static_cast<int>(DemoNumber(json, "", "runs", kDemoRunsRange, true));
  state.compute_time_s = DemoNumber(json, "", "compute_time_s", kComputeTimeRange, false);
  state.invocations =
      static_cast<int>(DemoNumber(json, "", "invocations", kInvocationsRange, true));
  if (json.contains("trial_time_s")) {
    const Json& times = fields::Object(json.at("trial_time_s"), "trial_time_s");
    for (const auto& [name, time] : times.items()) {
      state.trial_time_s[name] = DemoNumber(times, "trial_time_s", name, kComputeTimeRange, false);
    }
  }
  return state;
}

StatusOr<DemoState> ReadDemoState(const std::string& out) {
  const std::string path = DemoStatePath(out);
  if (!fs::exists(path)) {
    return NotFound("'{}' holds no demo to resume: it has no demo.json", out);
  }
  StatusOr<Json> json = ReadJson(path);
  if (!json.ok()) {
    return json.status();
  }
  return report::fields::ParseRecord(path, [&json] { return ParseDemoState(*json); });
}

// The demo's options: from the arguments for a new demo, from demo.json for
// --resume (which then takes no other options).
StatusOr<DemoState> StartDemo(const DemoOptions& args) {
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
Status CheckTrialSelection(const std::vector<DemoTrial>& trials,
                           const std::vector<std::string>& selected) {
  std::vector<std::string> names;
  names.reserve(trials.size());
  for (const DemoTrial& trial : trials) {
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
    return CreateSession(dir, config);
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
std::string TrialRecordPath(const std::string& out, const DemoTrial& trial) {
  return fmt::format("{}/trials/{}.json", out, TrialName(trial));
}

report::DemoTrialIdentity TrialIdentity(const DemoTrial& trial, const std::string& camera) {
  report::DemoTrialIdentity identity;
  identity.name = TrialName(trial);
  identity.kind = trial.kind;
  identity.law = LawLabel(trial);
  identity.speed = trial.speed;
  identity.max_runs = trial.runs;
  identity.learning = trial.learning();
  identity.static_mount = trial.static_mount();
  identity.camera = fs::path(camera).filename().string();
  return identity;
}

// The record of a finished trial, or nullopt if it has not finished. Its
// identity is checked before its summary is read.
StatusOr<std::optional<report::DemoTrialRecord>> ReadTrialRecord(const std::string& out,
                                                                 const DemoTrial& trial,
                                                                 const std::string& camera) {
  const std::string path = TrialRecordPath(out, trial);
  if (!fs::exists(path)) {
    return std::optional<report::DemoTrialRecord>();
  }
  StatusOr<Json> json = ReadJson(path);
  if (!json.ok()) {
    return json.status();
  }
  StatusOr<report::DemoTrialIdentity> identity = report::DemoTrialIdentityFromJson(*json, path);
  if (!identity.ok()) {
    return identity.status();
  }
  if (const report::DemoTrialIdentity expected = TrialIdentity(trial, camera);
      *identity != expected) {
    return InvalidArgument("{} is a trial of another demo: it was made for {}, this demo's is {}",
                           path, json->at("trial").dump(), expected.ToJson().dump());
  }
  StatusOr<report::DemoTrialRecord> record = report::DemoTrialRecordFromJson(*json, path);
  if (!record.ok()) {
    return record.status();
  }
  return std::optional<report::DemoTrialRecord>(std::move(record).value());
}

// Writes the record of a finished trial.
Status WriteTrialRecord(const std::string& out, const DemoTrial& trial,
                        const report::DemoTrialRecord& record) {
  std::error_code ec;
  fs::create_directories(out + "/trials", ec);
  if (ec) {
    return IoError("cannot create '{}/trials': {}", out, ec.message());
  }
  return WriteJson(TrialRecordPath(out, trial), record.ToJson(), 1);
}

// Table 4.5 (static) or Fig. 4.9 (drift) from a trial without learning.
report::StaticBaseline StaticEntry(const report::TrialRecord& trial) {
  std::vector<double> ep, er, tp, tr;
  for (const report::RunResult& r : trial.runs) {
    ep.push_back(r.ate_estimated.position_m);
    er.push_back(r.ate_estimated.rotation_rad);
    if (r.ate_true) {
      tp.push_back(r.ate_true->position_m);
      tr.push_back(r.ate_true->rotation_rad);
    }
  }
  const auto entry = [](const std::vector<double>& p, const std::vector<double>& r) {
    const auto [pm, ps] = MeanAndStd(p);
    const auto [rm, rs] = MeanAndStd(r);
    return report::AteStats{pm, rm, ps, rs};
  };
  return {trial.speed, static_cast<int>(trial.runs.size()), trial.tcp_velocity_mps, entry(ep, er),
          entry(tp, tr)};
}

// The finished trials' records, sorted into the summary's parts.
struct DemoResults {
  std::vector<report::TrialRecord> learning;
  std::vector<report::StaticBaseline> baseline;
  std::optional<report::DriftSection> drift;
  // Fig. 4.9's rigid mount: the static trials' drift, by speed
  std::map<double, std::vector<report::DriftEntry>> rigid;
  double compute_time_s = 0.0;  // of the finished trials, wherever they ran
  std::vector<std::string> pending;

  void Add(const DemoTrial& trial, const report::DemoTrialRecord& record) {
    const report::TrialRecord& summary = record.summary;
    compute_time_s += record.compute_time_s;
    // Fig. 4.9: the ATE of each run against run 1 (`drift_from_first_run` of a
    // trial without learning; docs/report.md). A record without the field
    // predates it: `vilc report` of its session gives the trial with it.
    const std::vector<report::DriftEntry> runs =
        summary.drift_from_first_run.value_or(std::vector<report::DriftEntry>());
    if (trial.kind == "static") {
      baseline.push_back(StaticEntry(summary));
      if (!runs.empty()) {
        rigid[trial.speed] = runs;
      }
    } else if (trial.kind == "drift") {
      if (!runs.empty()) {
        drift = report::DriftSection{trial.speed, runs, std::nullopt};
      }
    } else {
      learning.push_back(summary);
    }
  }

  // The drift section, with the static trial at the drift's speed as the
  // rigid mount (the thesis' reference); nullopt without a drift trial.
  std::optional<report::DriftSection> Drift() const {
    std::optional<report::DriftSection> out = drift;
    if (out) {
      if (auto it = rigid.find(out->speed); it != rigid.end()) {
        out->rigid = it->second;
      }
    }
    return out;
  }
};

// Runs (or continues) the session of one trial to its end; its summary.
// `on_run` is called after every run's update.
StatusOr<report::TrialRecord> RunTrial(const std::string& dir, const DemoTrial& trial,
                                       const std::string& camera, const DemoPlan& plan, bool quiet,
                                       std::ostream& err, const std::function<Status()>& on_run) {
  StatusOr<Session> session = TrialSession(dir, TrialConfig(trial, camera, plan));
  if (!session.ok()) {
    return session.status();
  }
  StatusOr<OpenedExperiment> opened = OpenExperiment(std::move(session).value());
  if (!opened.ok()) {
    return opened.status();
  }
  ProgressPrinter printer(
      err, fmt::format("[{} {} {:.0f} %] ", trial.kind, LawLabel(trial), 100.0 * trial.speed),
      quiet);
  Status saved = Status::Ok();
  const auto progress = [&](const Progress& p) {
    printer(p);
    if (p.step == ProgressStep::kUpdated && saved.ok()) {
      saved = on_run();
    }
  };
  StatusOr<StepOutcome> outcome = opened->experiment->RunToEnd(progress);
  if (!outcome.ok()) {
    return outcome.status();
  }
  if (!saved.ok()) {
    return saved;
  }
  return TrialSummary(opened->experiment->session(), opened->cell.speed,
                      opened->experiment->cell());
}
// The compute time of a demo over its invocations, in all and per trial:
// demo.json is saved after every run, so a killed demo loses at most one
// run's time.
class DemoClock {
 public:
  DemoClock(std::string out, DemoState* state)
      : out_(std::move(out)), state_(state), time_before_(state->compute_time_s) {}

  // A trial starts; `time_before` is what earlier invocations spent on it.
  void StartTrial(const std::string& name, double time_before) {
    current_ = name;
    trial_time_before_ = time_before;
    trial_start_ = Clock::now();
  }
  void EndTrial() { current_.clear(); }

  Status Save() {
    const auto now = Clock::now();
    state_->compute_time_s = time_before_ + std::chrono::duration<double>(now - start_).count();
    if (!current_.empty()) {
      state_->trial_time_s[current_] =
          trial_time_before_ + std::chrono::duration<double>(now - trial_start_).count();
    }
    return WriteDemoState(out_, *state_);
  }

 private:
  std::string out_;
  DemoState* state_;
  double time_before_;
  Clock::time_point start_ = Clock::now();
  std::string current_;  // the running trial
  double trial_time_before_ = 0.0;
  Clock::time_point trial_start_ = Clock::now();
};

DemoOutcome Failed(Status status, bool step_failed = false) {
  DemoOutcome outcome;
  outcome.status = std::move(status);
  outcome.step_failed = step_failed;
  return outcome;
}

// Runs one trial that has no record yet and writes its record.
DemoOutcome RunPendingTrial(const DemoOptions& options, const DemoPlan& plan,
                            const DemoTrial& trial, const std::string& camera, DemoClock* clock,
                            DemoState* state, std::ostream& progress, DemoResults* results) {
  const std::string name = TrialName(trial);
  const std::string session_dir = options.out + "/sessions/" + name;
  // A resumed trial adds to its time; one without a session starts anew
  // (e.g. rerun after its record and session were removed).
  clock->StartTrial(name, fs::exists(session_dir) ? state->trial_time_s[name] : 0.0);
  StatusOr<report::TrialRecord> summary = RunTrial(session_dir, trial, camera, plan, options.quiet,
                                                   progress, [clock]() { return clock->Save(); });
  if (!summary.ok()) {
    return Failed(summary.status(), true);
  }
  if (Status s = clock->Save(); !s.ok()) {
    return Failed(s);
  }
  clock->EndTrial();
  const report::DemoTrialRecord record{TrialIdentity(trial, camera), state->trial_time_s[name],
                                       std::move(summary).value()};
  if (Status s = WriteTrialRecord(options.out, trial, record); !s.ok()) {
    return Failed(s);
  }
  results->Add(trial, record);
  return {};
}

// The trials in order: a finished one from its record, a selected one run
// now, the others left pending.
DemoOutcome RunTrials(const DemoOptions& options, const DemoPlan& plan,
                      const std::vector<DemoTrial>& trials, const std::string& camera,
                      DemoClock* clock, DemoState* state, std::ostream& progress,
                      DemoResults* results) {
  for (const DemoTrial& trial : trials) {
    const std::string name = TrialName(trial);
    StatusOr<std::optional<report::DemoTrialRecord>> record =
        ReadTrialRecord(options.out, trial, camera);
    if (!record.ok()) {
      return Failed(record.status());
    }
    if (record->has_value()) {
      results->Add(trial, **record);
      continue;
    }
    const std::vector<std::string>& selected = options.trials;
    if (!selected.empty() && std::find(selected.begin(), selected.end(), name) == selected.end()) {
      results->pending.push_back(name);
      continue;
    }
    if (DemoOutcome ran =
            RunPendingTrial(options, plan, trial, camera, clock, state, progress, results);
        !ran.ok()) {
      return ran;
    }
  }
  return {};
}

// summary.json of the demo from its trials' records.
report::DemoSummary DemoSummaryOf(const DemoPlan& plan, const DemoState& state,
                                  const std::string& camera, const std::vector<DemoTrial>& trials,
                                  DemoResults results) {
  Json laws = Json::array();
  for (const DemoTrial& trial : trials) {
    if (trial.learning() && std::find(laws.begin(), laws.end(), LawLabel(trial)) == laws.end()) {
      laws.push_back(LawLabel(trial));
    }
  }
  const std::string mode = state.full ? "full" : "default";
  const Json config = {{"scenario", plan.scenario},
                       {"camera", camera},
                       {"laws", laws},
                       {"error_model", "flange"},
                       {"max_step_rad", plan.max_step},
                       {"mode", mode}};
  // Wall time: the compute time of the trials, over all invocations and
  // wherever they ran, not the time the demo was stopped.
  report::DemoSummary summary =
      SummaryOf(mode, results.compute_time_s, config, std::move(results.learning));
  summary.invocations = state.invocations;
  summary.static_baseline = std::move(results.baseline);
  summary.drift = results.Drift();
  summary.pending_trials = std::move(results.pending);
  return summary;
}

// The closing line of a demo.
std::string DemoMessage(const DemoOptions& options, const std::vector<DemoTrial>& trials,
                        const DemoResults& results) {
  if (!results.pending.empty()) {
    return fmt::format(
        "demo: {} of {} trials done ({:.0f} s), {} to run ({}): `vilc demo --out {} --resume`; "
        "{}/summary.json and report.html hold the finished ones",
        trials.size() - results.pending.size(), trials.size(), results.compute_time_s,
        results.pending.size(), fmt::join(results.pending, ", "), options.out, options.out);
  }
  return fmt::format("demo done in {:.0f} s: {}/summary.json, {}/report.html",
                     results.compute_time_s, options.out, options.out);
}

}  // namespace

DemoOutcome RunDemo(const DemoOptions& options, std::ostream& progress) {
  StatusOr<DemoPlan> plan =
      LoadDemoPlan(options.plan.empty() ? ShippedDemoPlanPath() : options.plan);
  if (!plan.ok()) {
    return Failed(plan.status());
  }
  StatusOr<DemoState> started = StartDemo(options);
  if (!started.ok()) {
    return Failed(started.status());
  }
  DemoState state = std::move(started).value();
  const std::string camera = DemoCamera(state, *plan);
  const std::vector<DemoTrial> trials = DemoTrials(*plan, state.full, state.runs);
  if (Status s = CheckTrialSelection(trials, options.trials); !s.ok()) {
    return Failed(s);
  }
  std::error_code ec;
  fs::create_directories(options.out, ec);
  if (ec) {
    return Failed(IoError("cannot create '{}': {}", options.out, ec.message()));
  }
  // One invocation at a time in a demo directory (its trials' sessions are
  // locked too).
  StatusOr<DirectoryLock> lock = DirectoryLock::Acquire(options.out);
  if (!lock.ok()) {
    return Failed(lock.status());
  }
  ++state.invocations;
  DemoClock clock(options.out, &state);
  if (Status s = clock.Save(); !s.ok()) {
    return Failed(s);
  }
  DemoResults results;
  if (DemoOutcome ran =
          RunTrials(options, *plan, trials, camera, &clock, &state, progress, &results);
      !ran.ok()) {
    return ran;
  }
  if (Status s = clock.Save(); !s.ok()) {
    return Failed(s);
  }
  DemoOutcome outcome;
  outcome.trials = static_cast<int>(trials.size());
  outcome.pending = results.pending;
  outcome.compute_time_s = results.compute_time_s;
  outcome.message = DemoMessage(options, trials, results);
  if (Status s = WriteSummary(options.out,
                              DemoSummaryOf(*plan, state, camera, trials, std::move(results)));
      !s.ok()) {
    return Failed(s);
  }
  return outcome;
}

}  // namespace vilc
