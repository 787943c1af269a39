#include "vilc/experiment/session_runner.h"

#include <chrono>
#include <filesystem>
#include <utility>

#include <fmt/format.h>

#include "vilc/experiment/trial_summary.h"
#include "vilc/report/report.h"
#include "vilc/util/file_io.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

Json SessionConfigJson(const ExperimentConfig& config) {
  return {{"driver", config.DriverLabel()},
          {"scenario", config.Simulated() ? config.scenario : std::string("-")},
          {"law", config.learning ? LearningLawName(config.ilc.law) : "none"},
          {"error_model", JointErrorModelName(config.error_model)},
          {"max_step_rad", config.ilc.safety.max_step},
          {"max_runs", config.stop.max_runs}};
}

// The opened experiment driven until it is done or waits for a recording.
SessionOutcome Drive(OpenedExperiment& opened, bool process_data,
                     const std::function<void(const Progress&)>& progress) {
  SessionOutcome result;
  StatusOr<StepOutcome> outcome = opened.experiment->RunToEnd(progress, process_data);
  if (!outcome.ok()) {
    return SessionOutcome::Failed(SessionPhase::kSteps, outcome.status());
  }
  result.outcome = *outcome;
  result.session_dir = opened.experiment->session().dir();
  result.next_run = opened.experiment->next_run();
  result.next_run_dir = opened.experiment->session().RunDir(result.next_run);
  return result;
}

}  // namespace

SessionOutcome SessionOutcome::Failed(SessionPhase phase, Status status) {
  SessionOutcome outcome;
  outcome.status = std::move(status);
  outcome.failed_in = phase;
  return outcome;
}

StatusOr<OpenedExperiment> OpenExperiment(Session session) {
  StatusOr<Cell> cell = OpenCell(session.config());
  if (!cell.ok()) {
    return cell.status();
  }
  StatusOr<std::unique_ptr<Experiment>> experiment =
      Experiment::Open(std::move(session), cell->model, cell->robot.get(), cell->camera.get());
  if (!experiment.ok()) {
    return experiment.status();
  }
  return OpenedExperiment{std::move(cell).value(), std::move(experiment).value()};
}

StatusOr<Session> CreateSession(const std::string& dir, const ExperimentConfig& config) {
  if (Status s = CheckCellInputs(config); !s.ok()) {
    return s;
  }
  return Session::Create(dir, config);
}

Status WriteSummary(const std::string& dir, const report::DemoSummary& summary) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return IoError("cannot create '{}': {}", dir, ec.message());
  }
  const Json json = summary.ToJson();
  if (Status s = CheckJsonFinite(json, dir + "/summary.json"); !s.ok()) {
    return s;
  }
  if (Status s = WriteFileAtomic(dir + "/summary.json", json.dump(2) + "\n"); !s.ok()) {
    return s;
  }
  return report::WriteReport(nlohmann::json::parse(json.dump()), dir);
}

report::DemoSummary SummaryOf(const std::string& mode, double wall_time, const Json& config,
                              std::vector<report::TrialRecord> trials) {
  report::DemoSummary summary;
  summary.wall_time_s = wall_time;
  summary.mode = mode;
  summary.config = config;
  summary.trials = std::move(trials);
  return summary;
}

SessionOutcome RunSession(Session session, const std::function<void(const Progress&)>& progress) {
  const auto start = Clock::now();
  StatusOr<OpenedExperiment> opened = OpenExperiment(std::move(session));
  if (!opened.ok()) {
    return SessionOutcome::Failed(SessionPhase::kOpen, opened.status());
  }
  SessionOutcome result = Drive(*opened, true, progress);
  if (!result.ok() || result.outcome == StepOutcome::kWaitingData) {
    return result;
  }
  const Session& s = opened->experiment->session();
  StatusOr<report::TrialRecord> trial =
      TrialSummary(s, opened->cell.speed, opened->experiment->cell());
  if (!trial.ok()) {
    return SessionOutcome::Failed(SessionPhase::kSummary, trial.status());
  }
  result.runs = static_cast<int>(trial->runs.size());
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const report::DemoSummary summary =
      SummaryOf("session", wall, SessionConfigJson(s.config()), {std::move(trial).value()});
  if (Status st = WriteSummary(s.ReportDir(), summary); !st.ok()) {
    return SessionOutcome::Failed(SessionPhase::kWrite, st);
  }
  result.report_dir = s.ReportDir();
  return result;
}

SessionOutcome StepSession(Session session, bool process_data,
                           const std::function<void(const Progress&)>& progress) {
  if (session.config().Simulated()) {
    return SessionOutcome::Failed(SessionPhase::kOpen,
                                  InvalidArgument("{} runs the '{}' driver: use `vilc resume`",
                                                  session.dir(), session.config().DriverLabel()));
  }
  StatusOr<OpenedExperiment> opened = OpenExperiment(std::move(session));
  if (!opened.ok()) {
    return SessionOutcome::Failed(SessionPhase::kOpen, opened.status());
  }
  return Drive(*opened, process_data, progress);
}

SessionOutcome ReportSession(const Session& session, const std::string& dir) {
  StatusOr<double> speed = SpeedOf(session.config());
  if (!speed.ok()) {
    return SessionOutcome::Failed(SessionPhase::kOpen, speed.status());
  }
  StatusOr<CellModel> cell = ReadCellModel(session.config());
  if (!cell.ok()) {
    return SessionOutcome::Failed(SessionPhase::kOpen, cell.status());
  }
  StatusOr<report::TrialRecord> trial = TrialSummary(session, *speed, *cell);
  if (!trial.ok()) {
    return SessionOutcome::Failed(SessionPhase::kSummary, trial.status());
  }
  SessionOutcome result;
  result.session_dir = session.dir();
  result.report_dir = dir.empty() ? session.ReportDir() : dir;
  result.runs = static_cast<int>(trial->runs.size());
  if (Status s = WriteSummary(result.report_dir,
                              SummaryOf("session", 0.0, SessionConfigJson(session.config()),
                                        {std::move(trial).value()}));
      !s.ok()) {
    return SessionOutcome::Failed(SessionPhase::kWrite, s);
  }
  return result;
}

}  // namespace vilc
