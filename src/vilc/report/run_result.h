#pragma once

// One run's record, SESSION/iter_NNNN/result.json (docs/session.md,
// "result.json and summary.json"), as a typed struct: the experiment writes
// it with ToJson(), and everything that reads a run's result back (the trial
// summary, the report) reads it with RunResultFromJson(). Lengths in m,
// angles in rad, times in s.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "vilc/util/status.h"

namespace vilc::report {

struct AtePair {
  double position_m = 0.0;
  double rotation_rad = 0.0;

  bool operator==(const AtePair&) const = default;
};

struct RunResult {
  int run = 0;
  AtePair ate_estimated;  // against the reference run, the estimated waypoints
  std::optional<AtePair> dynamic_ate_estimated;
  // Mean joint error e = q_hat - q_gt over the usable waypoints; nullopt when
  // none was usable (written as null).
  std::optional<std::vector<double>> joint_error_mean_estimated;
  // Waypoints whose joint error was not ok: index and message.
  std::vector<std::pair<int, std::string>> waypoint_messages;
  // Waypoints per joint-error status, in the order the statuses first occur.
  std::vector<std::pair<std::string, int>> waypoint_status;
  // Simulation truth; absent for a real cell.
  std::optional<AtePair> ate_true;
  std::optional<AtePair> dynamic_ate_true;
  std::optional<std::vector<double>> joint_error_mean_true;
  double tcp_velocity_mean_mps = 0.0;
  double tcp_velocity_std_mps = 0.0;
  double execution_time_s = 0.0;
  int failed_waypoints = 0;
  int fallbacks = 0;
  int clamps = 0;
  bool rolled_back = false;
  double error_rms_rad = 0.0;

  nlohmann::ordered_json ToJson() const;
  bool operator==(const RunResult&) const = default;
};

// Reads a result.json; `source` names it in errors, with the field's path.
StatusOr<RunResult> RunResultFromJson(const nlohmann::ordered_json& json,
                                      const std::string& source);

}  // namespace vilc::report
