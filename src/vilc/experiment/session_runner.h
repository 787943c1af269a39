#pragma once

// A session driven to its end, and its summary (docs/session.md): what
// `vilc run`, `vilc resume`, `vilc session next|update` and `vilc report`
// do, without the command line.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vilc/drivers/cell.h"
#include "vilc/experiment/experiment.h"
#include "vilc/report/demo_summary.h"
#include "vilc/session/session.h"

namespace vilc {

// The experiment of a session with the cell its configuration names.
struct OpenedExperiment {
  Cell cell;  // the drivers; must outlive `experiment`
  std::unique_ptr<Experiment> experiment;
};

// Opens the cell (drivers/cell.h) of the session's configuration and the
// experiment over the session.
StatusOr<OpenedExperiment> OpenExperiment(Session session);

// A new session in `dir` for `config`: its inputs are checked first, so a
// bad camera, rig, trajectory or scenario file makes no session.
StatusOr<Session> CreateSession(const std::string& dir, const ExperimentConfig& config);

// Where driving a session failed: opening the cell (or the session's
// configuration), a step of the loop, its summary, or writing the report.
enum class SessionPhase { kOpen, kSteps, kSummary, kWrite };

// How driving a session ended.
struct SessionOutcome {
  Status status;  // ok, or what failed in `failed_in`
  SessionPhase failed_in = SessionPhase::kOpen;
  StepOutcome outcome = StepOutcome::kDone;
  int next_run = 0;          // the run the next step belongs to (awaited with kWaitingData)
  std::string next_run_dir;  // its directory
  std::string session_dir;   // the session
  std::string report_dir;    // where the summary was written
  int runs = 0;              // completed runs in the summary

  bool ok() const { return status.ok(); }
  static SessionOutcome Failed(SessionPhase phase, Status status);
};

// Runs (or resumes) the session to its end and writes SESSION/report/
// (summary.json and the report page). Progress goes to `progress`. A files
// driver's missing recording ends it with kWaitingData.
SessionOutcome RunSession(Session session, const std::function<void(const Progress&)>& progress);

// `vilc session next|update`: the steps of a files-driven session up to the
// next recording it awaits; `process_data` false stops before reading one.
SessionOutcome StepSession(Session session, bool process_data,
                           const std::function<void(const Progress&)>& progress);

// The session's summary.json and report page into `dir` (default
// SESSION/report), read only: the session may be running elsewhere.
SessionOutcome ReportSession(const Session& session, const std::string& dir);

// summary.json (report::kSummarySchema, docs/report.md) and the report page
// (report/report.h) in `dir`.
Status WriteSummary(const std::string& dir, const report::DemoSummary& summary);

// A summary of `trials` (docs/report.md).
report::DemoSummary SummaryOf(const std::string& mode, double wall_time,
                              const nlohmann::ordered_json& config,
                              std::vector<report::TrialRecord> trials);

}  // namespace vilc
