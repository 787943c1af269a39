#include "vilc/drivers/ros_node.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/drivers/ros_link.h"
#include "vilc/drivers/ros_messages.h"
#include "vilc/experiment/run_metrics.h"
#include "vilc/report/run_result.h"
#include "vilc/util/file_io.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

// How often a paused node looks at the interrupt flag.
constexpr auto kPausePoll = std::chrono::milliseconds(50);

// What the services ask for.
enum class Mode { kRunning, kPaused, kStepping, kStopping };

const char* ModeName(Mode mode) {
  switch (mode) {
    case Mode::kRunning:
      return "running";
    case Mode::kPaused:
      return "paused";
    case Mode::kStepping:
      return "stepping";
    case Mode::kStopping:
      return "stopping";
  }
  return "?";
}

// The mode, set by the services (spinner threads) and read by the loop.
class Control {
 public:
  explicit Control(Mode mode) : mode_(mode) {}

  ros_io::TriggerAnswer Set(Mode mode) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (mode_ == Mode::kStopping) {
      return {false, "the node is stopping"};
    }
    mode_ = mode;
    changed_.notify_all();
    return {true, ModeName(mode)};
  }
  Mode mode() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return mode_;
  }
  void Pause() { Set(Mode::kPaused); }

  // Waits while paused; the mode to go on in (kStopping when interrupted).
  Mode WaitToRun(const std::atomic<bool>* interrupt) {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      if (interrupt != nullptr && interrupt->load()) {
        mode_ = Mode::kStopping;
      }
      if (mode_ != Mode::kPaused) {
        return mode_;
      }
      changed_.wait_for(lock, kPausePoll);
    }
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  Mode mode_;
};

// The node's topics and services.
class RosNode {
 public:
  RosNode(std::shared_ptr<ros_io::Link> link, Control* control, int max_runs)
      : link_(std::move(link)), max_runs_(max_runs) {
    state_ = link_->Advertise(ros_io::MessageKind::kText, "~state", 10, true);
    deviation_ = link_->Advertise(ros_io::MessageKind::kPose, "~deviation", 100, false);
    tf_ = link_->Advertise(ros_io::MessageKind::kTf, "/tf", 100, false);
    const std::pair<const char*, Mode> services[] = {{"~start", Mode::kRunning},
                                                     {"~pause", Mode::kPaused},
                                                     {"~step", Mode::kStepping},
                                                     {"~stop", Mode::kStopping}};
    for (const auto& [name, mode] : services) {
      services_.push_back(
          link_->AdvertiseTrigger(name, [control, m = mode] { return control->Set(m); }));
    }
  }

  // Every topic and service advertised (ROS refuses none of the names).
  bool ok() const {
    return state_ && deviation_ && tf_ &&
           std::all_of(services_.begin(), services_.end(),
                       [](const auto& s) { return s != nullptr; });
  }

  void PublishState(int run, const std::string& step, Mode mode, const std::string& message) {
    nlohmann::ordered_json state = {{"run", run},
                                    {"max_runs", max_runs_},
                                    {"step", step},
                                    {"mode", ModeName(mode)},
                                    {"ate_position_m", ate_position_},
                                    {"ate_rotation_rad", ate_rotation_},
                                    {"message", message}};
    // JSON has no NaN. The ATE comes from RunResultFromJson, which admits
    // finite numbers only; should one not be, the state leaves the ATE out
    // and "error" says why.
    StatusOr<std::string> text = DumpFinite(state, "the state");
    if (!text.ok()) {
      state.erase("ate_position_m");
      state.erase("ate_rotation_rad");
      state["error"] = text.status().message();
      text = state.dump();
    }
    state_->Publish(*text);
  }

  // The run's estimated deviations (~deviation, /tf) and its ATE (state).
  void PublishRun(const Session& session, int run, int waypoints) {
    StatusOr<std::vector<CameraDeviation>> deviations = session.ReadDeviations(run, waypoints);
    const int64_t stamp = HostNowNs();
    for (size_t k = 0; deviations.ok() && k < deviations->size(); ++k) {
      rosbag_io::PoseMessage m;
      m.stamp_ns = stamp;
      m.frame_id = fmt::format("vilc_reference_{}", k);
      m.child_frame_id = fmt::format("vilc_camera_{}", k);
      m.pose = RosPoseValues((*deviations)[k].current_from_reference);
      deviation_->Publish(m);
      tf_->Publish(m);
    }
    StatusOr<nlohmann::ordered_json> json = ReadJson(session.RunDir(run) + "/result.json");
    if (json.ok()) {
      StatusOr<report::RunResult> result = report::RunResultFromJson(*json, "result.json");
      if (result.ok()) {
        const report::AtePair& ate = result->ate_true ? *result->ate_true : result->ate_estimated;
        ate_position_ = ate.position_m;
        ate_rotation_ = ate.rotation_rad;
      }
    }
  }

 private:
  std::shared_ptr<ros_io::Link> link_;
  int max_runs_ = 0;
  std::unique_ptr<ros_io::Publisher> state_;
  std::unique_ptr<ros_io::Publisher> deviation_;
  std::unique_ptr<ros_io::Publisher> tf_;
  std::vector<std::unique_ptr<ros_io::Service>> services_;
  double ate_position_ = 0.0;
  double ate_rotation_ = 0.0;
};

// SESSION/ros_timing.csv: every waypoint's timing (atomic). The rows of the
// runs this process has taken replace those of the same runs in the file
// (a run executed again, or taken before a resume keeps its rows).
Status WriteTimings(const Session& session, const RosCameraDriver& camera) {
  const std::string path = session.dir() + "/ros_timing.csv";
  const std::vector<RosWaypointTiming> timings = camera.Timings();
  std::set<int> runs;
  for (const RosWaypointTiming& t : timings) {
    runs.insert(t.run);
  }
  std::string csv = "run,waypoint,reached_ns,frame_stamp_ns,frame_received_ns\n";
  std::ifstream in(path);
  std::string line;
  for (std::getline(in, line); std::getline(in, line);) {
    if (runs.count(std::atoi(line.c_str())) == 0) {
      csv += line + "\n";
    }
  }
  for (const RosWaypointTiming& t : timings) {
    csv += fmt::format("{},{},{},{},{}\n", t.run, t.waypoint, t.reached_ns, t.frame_stamp_ns,
                       t.frame_received_ns);
  }
  return WriteFileAtomic(path, csv);
}

// The node options: those of the ros robot driver, else of the ros camera
// driver (the drivers and the node are one ROS node), else `options.node`.
// The settings are read again here; the drivers have already checked them.
RosNodeOptions NodeOptionsOf(const Session& session, const RosSessionOptions& options) {
  const ExperimentConfig& config = session.config();
  if (config.robot.driver == "ros") {
    if (StatusOr<RosRobotOptions> robot = RosRobotOptionsFromSettings(config.robot); robot.ok()) {
      return robot->node;
    }
  }
  if (config.camera_driver.driver == "ros") {
    if (StatusOr<RosCameraOptions> camera = RosCameraOptionsFromSettings(config.camera_driver);
        camera.ok()) {
      return camera->node;
    }
  }
  return options.node;
}

// The steps until learning stops or the node is stopped.
SessionOutcome Loop(OpenedExperiment& opened, RosNode& node, Control& control,
                    const std::function<void(const Progress&)>& progress,
                    const std::atomic<bool>* interrupt) {
  Experiment& e = *opened.experiment;
  const auto* camera = dynamic_cast<const RosCameraDriver*>(opened.cell.camera.get());
  const int waypoints = static_cast<int>(opened.cell.model.task.size());
  SessionOutcome result;
  result.session_dir = e.session().dir();
  while (true) {
    // The cell on topics takes the run of the next trajectory from the state.
    StatusOr<int> upcoming = e.UpcomingRun();
    if (!upcoming.ok()) {
      return SessionOutcome::Failed(SessionPhase::kSteps, upcoming.status());
    }
    const int run = *upcoming;
    node.PublishState(run, "waiting", control.mode(), "");
    const Mode mode = control.WaitToRun(interrupt);
    if (mode == Mode::kStopping) {
      node.PublishState(run, "stopped", mode, "stopped; the session can be resumed");
      result.outcome = StepOutcome::kProgress;
      break;
    }
    node.PublishState(run, "stepping", mode, "");
    StatusOr<StepOutcome> step = e.Step();
    if (!step.ok()) {
      node.PublishState(run, "failed", mode, step.status().message());
      return SessionOutcome::Failed(SessionPhase::kSteps, step.status());
    }
    if (*step == StepOutcome::kDone) {
      node.PublishState(run, "done", mode, "learning has stopped");
      result.outcome = StepOutcome::kDone;
      break;
    }
    const Progress& p = e.last_progress();
    if (progress) {
      progress(p);
    }
    if (p.step == ProgressStep::kUpdated || (p.run == 0 && p.step == ProgressStep::kMapped)) {
      node.PublishRun(e.session(), p.run, waypoints);
      if (camera != nullptr) {
        if (Status s = WriteTimings(e.session(), *camera); !s.ok()) {
          return SessionOutcome::Failed(SessionPhase::kWrite, s);
        }
      }
      if (control.mode() == Mode::kStepping) {
        control.Pause();
      }
    }
    node.PublishState(p.run, ProgressStepName(p.step), control.mode(), p.message);
  }
  result.next_run = e.next_run();
  result.next_run_dir = e.session().RunDir(result.next_run);
  return result;
}

}  // namespace

SessionOutcome RunRosSession(Session session, const RosSessionOptions& options,
                             const std::function<void(const Progress&)>& progress,
                             const std::atomic<bool>* interrupt) {
  const RosNodeOptions node_options = NodeOptionsOf(session, options);
  StatusOr<std::shared_ptr<ros_io::Link>> link = ConnectRos(node_options);
  if (!link.ok()) {
    return SessionOutcome::Failed(SessionPhase::kOpen, link.status());
  }
  const int max_runs = session.config().stop.max_runs;
  StatusOr<OpenedExperiment> opened = OpenExperiment(std::move(session));
  if (!opened.ok()) {
    return SessionOutcome::Failed(SessionPhase::kOpen, opened.status());
  }
  Control control(options.autostart ? Mode::kRunning : Mode::kPaused);
  RosNode node(*link, &control, max_runs);
  if (!node.ok()) {
    return SessionOutcome::Failed(
        SessionPhase::kOpen,
        InvalidArgument("ROS refused the node's topics: {}", (*link)->LastError()));
  }
  SessionOutcome result = Loop(*opened, node, control, progress, interrupt);
  if (!result.ok() || result.outcome != StepOutcome::kDone) {
    return result;
  }
  SessionOutcome report = ReportSession(opened->experiment->session(), "");
  if (!report.ok()) {
    return report;
  }
  result.report_dir = report.report_dir;
  result.runs = report.runs;
  return result;
}

}  // namespace vilc
