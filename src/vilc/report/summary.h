#pragma once

// The experiment summary (`OUT/summary.json`, schema "vilc-summary/1",
// docs/report.md) read into plain structs. ParseSummary validates every field
// the report uses: a missing or malformed field gives a Status that names it
// by its path ("trials[0].runs[3].ate_true.position_m").
//
// All lengths in m, angles in rad, times in s, as in the file; the report
// converts to mm / mrad for display.

#include <array>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "vilc/report/run_result.h"
#include "vilc/util/status.h"

namespace vilc::report {

inline constexpr const char* kSummarySchema = "vilc-summary/1";

// The ATE pair of a run (run_result.h).
using Ate = AtePair;

// An ATE with its spread (mean and std over a set of runs).
struct AteStats {
  double position_m = 0.0;
  double rotation_rad = 0.0;
  double position_std_m = 0.0;
  double rotation_std_rad = 0.0;

  bool operator==(const AteStats&) const = default;
};

struct MeanStd {
  double mean = 0.0;
  double std = 0.0;

  bool operator==(const MeanStd&) const = default;
};

// First run of the +-5 window below 3 mm / 4 mrad (thesis Table 4.6); nullopt if never reached.
struct ConvergedRun {
  std::optional<int> position;
  std::optional<int> rotation;

  bool operator==(const ConvergedRun&) const = default;
};

struct Run {
  int run = 0;
  Ate ate_estimated;
  std::optional<Ate> ate_true;  // absent for a real cell (no truth)
  std::optional<Ate> dynamic_ate_estimated;
  std::optional<Ate> dynamic_ate_true;
  std::optional<double> execution_time_s;
  std::optional<std::array<double, 6>> joint_error_mean_estimated;  // rad, e = q_hat - q_gt
  std::optional<std::array<double, 6>> joint_error_mean_true;
};

// Table 4.7 over a trial's runs.
struct DynamicAte {
  std::optional<double> tcp_acceleration_mps2;
  std::optional<double> inertia_n;
  AteStats ate;

  bool operator==(const DynamicAte&) const = default;
};

// Table 4.8; run_50 / run_100 are nullopt when the trial is shorter.
struct ExecutionTimes {
  std::optional<double> initial;
  std::optional<double> run_1;
  std::optional<double> run_50;
  std::optional<double> run_100;

  bool operator==(const ExecutionTimes&) const = default;
};

struct Counts {
  int clamps = 0;
  int rollbacks = 0;
  int fallbacks = 0;
  int failed_waypoints = 0;
  // Waypoints of all runs whose joint error was not "ok", by status name.
  std::map<std::string, int> waypoint_status;
};

struct Trial {
  std::string name;
  std::string law;
  double speed = 0.0;
  std::optional<MeanStd> tcp_velocity_mps;
  Ate initial_ate;
  std::optional<double> initial_execution_time_s;
  std::vector<Run> runs;
  ConvergedRun converged_run;                      // on the estimated ATE, like the thesis
  std::optional<ConvergedRun> converged_run_true;  // on the true ATE
  AteStats final_ate_estimated;
  std::optional<AteStats> final_ate_true;  // absent for a real cell
  std::optional<DynamicAte> dynamic_ate;
  std::optional<ExecutionTimes> execution_time_s;
  std::optional<Counts> counts;
};

// Table 4.5: the reference mount in every run, no learning.
struct StaticBaseline {
  double speed = 0.0;
  std::optional<int> runs;
  std::optional<MeanStd> tcp_velocity_mps;
  AteStats ate_estimated;
  AteStats ate_true;

  bool operator==(const StaticBaseline&) const = default;
};

struct DriftRun {
  int run = 0;
  Ate ate_estimated;
  Ate ate_true;
};

// Fig. 4.9: no learning, run j against run 1.
struct Drift {
  std::optional<double> speed;
  std::vector<DriftRun> runs;   // flexible mount
  std::vector<DriftRun> rigid;  // reference mount; empty if absent
};

struct Summary {
  std::string schema;
  double wall_time_s = 0.0;
  std::string mode;
  // The free-form config object flattened into (dotted key, value) rows: strings as they are,
  // other values as compact JSON ("camera.width" -> "512", "laws" -> "[\"thesis\"]").
  std::vector<std::pair<std::string, std::string>> config;
  std::vector<Trial> trials;
  std::vector<StaticBaseline> static_baseline;  // empty if absent
  std::optional<Drift> drift;
  std::vector<std::string> pending_trials;  // of a demo not yet finished
};

// Validates and converts. Required: schema (= kSummarySchema), wall_time_s,
// mode, config (object), trials (non-empty unless static_baseline or drift
// is given); per trial law, speed, initial_ate,
// runs (non-empty, each with run and ate_estimated; ate_true when the truth is known),
// converged_run, final_ate_estimated (final_ate_true with the truth). Everything else is
// optional but checked when present (pending_trials: names of a demo's trials
// still to run). Numbers must be finite.
StatusOr<Summary> ParseSummary(const nlohmann::json& summary);

}  // namespace vilc::report
