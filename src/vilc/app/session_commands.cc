#include "vilc/app/session_commands.h"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "vilc/app/cli.h"
#include "vilc/drivers/cell.h"
#include "vilc/drivers/ros_node.h"
#include "vilc/experiment/demo.h"
#include "vilc/experiment/progress.h"
#include "vilc/experiment/session_runner.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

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

// The exit code of a session that failed in `outcome.failed_in`.
int FailSession(std::ostream& err, const SessionOutcome& outcome) {
  switch (outcome.failed_in) {
    case SessionPhase::kSteps:
      return FailStep(err, outcome.status);
    case SessionPhase::kSummary:
      return Fail(err, outcome.status, kExitNotSolved);
    case SessionPhase::kOpen:
    case SessionPhase::kWrite:
      break;
  }
  return Fail(err, outcome.status);
}

// Runs (or resumes) one session to its end and writes its report;
// `unmake` is called when the session's cell or experiment cannot be opened.
int Drive(Session session, bool quiet, std::ostream& out, std::ostream& err,
          const std::function<void()>& unmake = {}) {
  ProgressPrinter printer(err, fmt::format("[{}] ", LawLabel(session.config())), quiet);
  const SessionOutcome outcome = RunSession(std::move(session), std::ref(printer));
  if (!outcome.ok()) {
    if (outcome.failed_in == SessionPhase::kOpen && unmake) {
      unmake();
    }
    return FailSession(err, outcome);
  }
  if (outcome.outcome == StepOutcome::kWaitingData) {
    out << fmt::format("waiting for the recording of run {}: see {}\n", outcome.next_run,
                       outcome.session_dir);
    return kExitOk;
  }
  out << fmt::format("session {} done: {} runs; report in {}\n", outcome.session_dir, outcome.runs,
                     outcome.report_dir);
  return kExitOk;
}

struct RunArgs {
  std::string config;
  std::string out;
  bool quiet = false;
  bool dry_run = false;
};

// `vilc run --dry-run`: the robot driver writes the program of the
// reference run (the task's command) and its checks into `out`, without connecting;
// the directory appears whole, also when a check fails.
int RunDryRun(const ExperimentConfig& config, const RunArgs& args, std::ostream& out,
              std::ostream& err) {
  StatusOr<Cell> cell = OpenCell(config);
  if (!cell.ok()) {
    return Fail(err, cell.status());
  }
  StatusOr<StagedDirectory> staged = StagedDirectory::Create(args.out);
  if (!staged.ok()) {
    return Fail(err, staged.status());
  }
  const RunPlan plan{0, cell->model.task, staged->path()};
  const Status checked = cell->robot->DryRun(plan);
  if (checked.code() == StatusCode::kFailedPrecondition) {
    return Fail(err, checked);
  }
  if (Status s = staged->Commit(); !s.ok()) {
    return Fail(err, s);
  }
  if (!checked.ok()) {
    err << fmt::format("error: the command of the reference run is refused: {} (see {})\n",
                       checked.message(), args.out);
    return kExitNotSolved;
  }
  out << fmt::format(
      "dry run of the {} robot driver: the program of the reference run and its checks are in {}\n",
      cell->robot->name(), args.out);
  return kExitOk;
}

// A session whose cell cannot be opened (e.g. a task outside the joint
// limits, no ROS master) has run nothing: it is removed, so that the
// corrected retry can make it (the directory itself stays if it existed).
void UnmakeSession(const std::string& dir, bool existed) {
  std::error_code ec;
  if (existed) {
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      std::filesystem::remove_all(entry.path(), ec);
    }
  } else {
    std::filesystem::remove_all(dir, ec);
  }
}

int RunRun(const RunArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<ExperimentConfig> config = LoadExperimentConfig(args.config);
  if (!config.ok()) {
    return Fail(err, config.status());
  }
  if (args.dry_run) {
    return RunDryRun(*config, args, out, err);
  }
  const bool existed = std::filesystem::exists(args.out);
  StatusOr<Session> session = CreateSession(args.out, *config);
  if (!session.ok()) {
    return Fail(err, session.status());
  }
  const auto unmake = [&args, existed] { UnmakeSession(args.out, existed); };
  return Drive(std::move(session).value(), args.quiet, out, err, unmake);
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
  const SessionOutcome outcome = ReportSession(*session, args.out);
  if (!outcome.ok()) {
    return Fail(err, outcome.status);
  }
  out << fmt::format("summary of {} written to {}/summary.json and report.html\n", args.session,
                     outcome.report_dir);
  return kExitOk;
}

int RunSessionStep(const SessionArgs& args, bool process_data, std::ostream& out,
                   std::ostream& err) {
  StatusOr<Session> session = Session::Open(args.session);
  if (!session.ok()) {
    return Fail(err, session.status());
  }
  ProgressPrinter printer(err, "", args.quiet);
  const SessionOutcome outcome =
      StepSession(std::move(session).value(), process_data, std::ref(printer));
  if (!outcome.ok()) {
    return FailSession(err, outcome);
  }
  if (outcome.outcome == StepOutcome::kDone) {
    out << fmt::format("learning has stopped; `vilc report {}` writes the summary\n",
                       outcome.session_dir);
    return kExitOk;
  }
  const std::string& dir = outcome.next_run_dir;
  out << fmt::format(
      "next: run the robot through {}/commanded.csv (RAPID: commanded.mod); put one image per "
      "waypoint in {}/images/NNNN.png and the joint log in {}/joints.csv "
      "(waypoint,time,q1..qn), then `vilc session update {}`\n",
      dir, dir, dir, outcome.session_dir);
  return kExitOk;
}

int RunDemoCommand(const DemoOptions& options, std::ostream& out, std::ostream& err) {
  const DemoOutcome outcome = RunDemo(options, err);
  if (!outcome.ok()) {
    return outcome.step_failed ? FailStep(err, outcome.status) : Fail(err, outcome.status);
  }
  out << outcome.message << "\n";
  return kExitOk;
}

struct RosArgs {
  std::string config;   // a new session of this configuration in `session`
  std::string session;  // else: the session to continue
  bool paused = false;
  bool quiet = false;
};

// `vilc ros`: the session as a ROS node. SIGINT and SIGTERM (blocked here,
// before the node's threads start, and taken by a thread of their own) end
// it after the step under way; SIGUSR1 releases that thread at the end.
int RunRos(const RosArgs& args, std::ostream& out, std::ostream& err) {
  const auto open = [&args]() -> StatusOr<Session> {
    if (args.config.empty()) {
      return Session::Open(args.session);
    }
    StatusOr<ExperimentConfig> config = LoadExperimentConfig(args.config);
    if (!config.ok()) {
      return config.status();
    }
    return CreateSession(args.session, *config);
  };
  const bool existed = std::filesystem::exists(args.session);
  StatusOr<Session> session = open();
  if (!session.ok()) {
    return Fail(err, session.status());
  }
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::atomic<bool> interrupt{false};
  std::thread waiter([&stop_signals, &interrupt] {
    int signal = 0;
    sigwait(&stop_signals, &signal);
    interrupt = signal != SIGUSR1;
  });
  ProgressPrinter printer(err, fmt::format("[{}] ", LawLabel(session->config())), args.quiet);
  RosSessionOptions options;
  options.autostart = !args.paused;
  const SessionOutcome outcome =
      RunRosSession(std::move(session).value(), options, std::ref(printer), &interrupt);
  if (!interrupt) {
    pthread_kill(waiter.native_handle(), SIGUSR1);  // taken by its sigwait
  }
  waiter.join();
  pthread_sigmask(SIG_UNBLOCK, &stop_signals, nullptr);
  if (!outcome.ok()) {
    if (outcome.failed_in == SessionPhase::kOpen && !args.config.empty()) {
      UnmakeSession(args.session, existed);
    }
    return FailSession(err, outcome);
  }
  if (outcome.outcome != StepOutcome::kDone) {
    out << fmt::format("stopped before run {}; `vilc ros --session {}` continues\n",
                       outcome.next_run, outcome.session_dir);
    return kExitOk;
  }
  out << fmt::format("session {} done: {} runs; report in {}\n", outcome.session_dir, outcome.runs,
                     outcome.report_dir);
  return kExitOk;
}

void RegisterRosCommand(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto args = std::make_shared<RosArgs>();
  CLI::App* ros = app.add_subcommand(
      "ros", "Run a learning session as a ROS 1 node (topics, services: docs/ros.md)");
  ros->add_option("--config", args->config, "experiment YAML: a new session in --session");
  ros->add_option("--session", args->session, "session directory (new with --config, else resumed)")
      ->required();
  ros->add_flag("--paused", args->paused, "wait for the ~start or ~step service");
  ros->add_flag("--quiet", args->quiet, "no progress on stderr");
  ros->callback([args, &out, &err, exit_code] { *exit_code = RunRos(*args, out, err); });
}

void RegisterRunCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto run_args = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand("run", "Run a learning experiment into a new session");
  run->add_option("--config", run_args->config, "experiment YAML (docs/session.md)")->required();
  run->add_option("--out", run_args->out, "session directory (new)")->required();
  run->add_flag("--quiet", run_args->quiet, "no progress on stderr");
  run->add_flag("--dry-run", run_args->dry_run,
                "write the robot program of the reference run and its checks into --out, without "
                "connecting (abb, ur)");
  run->callback([run_args, &out, &err, exit_code] { *exit_code = RunRun(*run_args, out, err); });
  RegisterRosCommand(app, out, err, exit_code);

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
}

void RegisterFileSessionCommands(CLI::App& app, std::ostream& out, std::ostream& err,
                                 int* exit_code) {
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
}

void RegisterDemoCommand(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  auto demo_args = std::make_shared<DemoOptions>();
  CLI::App* demo = app.add_subcommand("demo", "The thesis experiment in simulation");
  demo->add_option("--out", demo_args->out, "output directory (new, or the one to --resume)")
      ->capture_default_str();
  demo->add_flag("--full", demo_args->full,
                 "the whole thesis experiment (4 speeds x 100 runs, 2048x1088)");
  demo->add_option("--camera", demo_args->camera,
                   "camera file (default: the thesis camera binned 4x4, or at 2048x1088 with "
                   "--full)")
      ->check(CLI::ExistingFile);
  demo->add_option("--plan", demo_args->plan,
                   "the demo's trials (default: the shipped configs/demo/plan.yaml)")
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
      [demo_args, &out, &err, exit_code] { *exit_code = RunDemoCommand(*demo_args, out, err); });
}

}  // namespace

void RegisterSessionCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  RegisterRunCommands(app, out, err, exit_code);
  RegisterFileSessionCommands(app, out, err, exit_code);
  RegisterDemoCommand(app, out, err, exit_code);
}

}  // namespace vilc
