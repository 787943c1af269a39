#pragma once

// One trial of summary.json (docs/report.md, `trials[]`) as a typed struct:
// what the trial summary (experiment/trial_summary.h) computes from a
// session's runs, written with ToJson() into summary.json and into a demo's
// trial record (demo_summary.h), and read back with TrialRecordFromJson().
// Lengths in m, angles in rad, times in s.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "vilc/report/run_result.h"
#include "vilc/report/summary.h"
#include "vilc/util/status.h"

namespace vilc::report {

// Thesis Fig. 4.9: the ATE of run `run` against the first run of a trial
// without learning, estimated and, with the truth, true.
struct DriftEntry {
  int run = 0;
  AtePair ate_estimated;
  std::optional<AtePair> ate_true;

  bool operator==(const DriftEntry&) const = default;
};

// The counts over all runs of a trial.
struct TrialCounts {
  int clamps = 0;
  int rollbacks = 0;
  int fallbacks = 0;
  int failed_waypoints = 0;
  // Waypoints whose joint error was not "ok", by status, in the order the
  // statuses first occur.
  std::vector<std::pair<std::string, int>> waypoint_status;

  bool operator==(const TrialCounts&) const = default;
};

struct TrialRecord {
  std::string name;  // LAW@SPEED%
  std::string law;
  double speed = 0.0;
  std::string session;       // the session directory
  MeanStd tcp_velocity_mps;  // of the first run
  AtePair initial_ate;       // the first run's, true when known
  double initial_execution_time_s = 0.0;
  std::vector<RunResult> runs;  // never empty
  ConvergedRun converged_run;   // Table 4.6, on the estimated ATE
  AteStats final_ate_estimated;
  std::optional<ConvergedRun> converged_run_true;  // with the truth
  std::optional<AteStats> final_ate_true;
  std::optional<DynamicAte> dynamic_ate;  // Table 4.7; absent without a dynamic ATE
  ExecutionTimes execution_time_s;        // Table 4.8; run_50 / run_100 null when shorter
  TrialCounts counts;
  std::optional<std::vector<DriftEntry>> drift_from_first_run;  // a trial without learning

  nlohmann::ordered_json ToJson() const;
  bool operator==(const TrialRecord&) const = default;
};

// Reads a trial; `source` names the file in errors, with the field's path.
StatusOr<TrialRecord> TrialRecordFromJson(const nlohmann::ordered_json& json,
                                          const std::string& source);

namespace fields {
// The trial at `path` of a larger record; throws FieldError.
TrialRecord ReadTrialRecordAt(const nlohmann::ordered_json& json, const std::string& path);
// {run, ate_estimated[, ate_true]}; a missing truth is written as null when
// `null_truth`, else left out.
nlohmann::ordered_json DriftEntryToJson(const DriftEntry& entry, bool null_truth);
std::vector<DriftEntry> ReadDriftEntries(const nlohmann::ordered_json& object,
                                         const std::string& path, const std::string& key);
}  // namespace fields

}  // namespace vilc::report
