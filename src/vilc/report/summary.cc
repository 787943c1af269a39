#include "vilc/report/summary.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

namespace vilc::report {
namespace {

using SummaryJson = nlohmann::json;

// The first bad field; thrown inside the parser and turned into a Status at its boundary.
class FieldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string Join(const std::string& path, const std::string& key) {
  return path.empty() ? key : fmt::format("{}.{}", path, key);
}

const char* TypeName(const SummaryJson& value) { return value.type_name(); }

const SummaryJson& Require(const SummaryJson& object, const std::string& path,
                           const std::string& key) {
  const auto it = object.find(key);
  if (it == object.end()) {
    throw FieldError(fmt::format("{}: missing", Join(path, key)));
  }
  return *it;
}

const SummaryJson& RequireObject(const SummaryJson& object, const std::string& path,
                                 const std::string& key) {
  const SummaryJson& value = Require(object, path, key);
  if (!value.is_object()) {
    throw FieldError(
        fmt::format("{}: expected an object, got {}", Join(path, key), TypeName(value)));
  }
  return value;
}

const SummaryJson& RequireArray(const SummaryJson& object, const std::string& path,
                                const std::string& key) {
  const SummaryJson& value = Require(object, path, key);
  if (!value.is_array()) {
    throw FieldError(
        fmt::format("{}: expected an array, got {}", Join(path, key), TypeName(value)));
  }
  return value;
}

double AsNumber(const SummaryJson& value, const std::string& path) {
  if (!value.is_number()) {
    throw FieldError(fmt::format("{}: expected a number, got {}", path, TypeName(value)));
  }
  const double number = value.get<double>();
  if (!std::isfinite(number)) {
    throw FieldError(fmt::format("{}: not a finite number ({})", path, number));
  }
  return number;
}

double Number(const SummaryJson& object, const std::string& path, const std::string& key) {
  return AsNumber(Require(object, path, key), Join(path, key));
}

// A length, angle, time or spread: finite and >= 0.
double NonNegative(const SummaryJson& object, const std::string& path, const std::string& key) {
  const double number = Number(object, path, key);
  if (number < 0.0) {
    throw FieldError(fmt::format("{}: must be >= 0, got {}", Join(path, key), number));
  }
  return number;
}

std::optional<double> OptionalNonNegative(const SummaryJson& object, const std::string& path,
                                          const std::string& key) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) {
    return std::nullopt;
  }
  return NonNegative(object, path, key);
}

int AsCount(const SummaryJson& value, const std::string& path, int min) {
  // Compared as doubles: an integer beyond int (or long long) is refused, not cut.
  if (!value.is_number_integer() || !(value.get<double>() >= min) ||
      !(value.get<double>() <= std::numeric_limits<int>::max())) {
    throw FieldError(fmt::format("{}: expected an integer >= {}, got {}", path, min, value.dump()));
  }
  return value.get<int>();
}

int Count(const SummaryJson& object, const std::string& path, const std::string& key, int min) {
  return AsCount(Require(object, path, key), Join(path, key), min);
}

std::string String(const SummaryJson& object, const std::string& path, const std::string& key) {
  const SummaryJson& value = Require(object, path, key);
  if (!value.is_string()) {
    throw FieldError(
        fmt::format("{}: expected a string, got {}", Join(path, key), TypeName(value)));
  }
  return value.get<std::string>();
}

Ate ReadAte(const SummaryJson& object, const std::string& path, const std::string& key) {
  const SummaryJson& value = RequireObject(object, path, key);
  const std::string at = Join(path, key);
  return {NonNegative(value, at, "position_m"), NonNegative(value, at, "rotation_rad")};
}

std::optional<Ate> ReadOptionalAte(const SummaryJson& object, const std::string& path,
                                   const std::string& key) {
  if (!object.contains(key) || object[key].is_null()) {
    return std::nullopt;
  }
  return ReadAte(object, path, key);
}

AteStats ReadAteStats(const SummaryJson& value, const std::string& at) {
  return {NonNegative(value, at, "position_m"), NonNegative(value, at, "rotation_rad"),
          NonNegative(value, at, "position_std_m"), NonNegative(value, at, "rotation_std_rad")};
}

AteStats ReadAteStats(const SummaryJson& object, const std::string& path, const std::string& key) {
  return ReadAteStats(RequireObject(object, path, key), Join(path, key));
}

std::optional<MeanStd> ReadOptionalMeanStd(const SummaryJson& object, const std::string& path,
                                           const std::string& key) {
  if (!object.contains(key) || object[key].is_null()) {
    return std::nullopt;
  }
  const SummaryJson& value = RequireObject(object, path, key);
  const std::string at = Join(path, key);
  return MeanStd{NonNegative(value, at, "mean"), NonNegative(value, at, "std")};
}

std::optional<int> NullableRun(const SummaryJson& object, const std::string& path,
                               const std::string& key) {
  const SummaryJson& value = Require(object, path, key);
  if (value.is_null()) {
    return std::nullopt;
  }
  return AsCount(value, Join(path, key), 1);
}

ConvergedRun ReadConverged(const SummaryJson& object, const std::string& path,
                           const std::string& key) {
  const SummaryJson& value = RequireObject(object, path, key);
  const std::string at = Join(path, key);
  return {NullableRun(value, at, "position"), NullableRun(value, at, "rotation")};
}

std::optional<std::array<double, 6>> ReadJoints(const SummaryJson& object, const std::string& path,
                                                const std::string& key) {
  if (!object.contains(key) || object[key].is_null()) {
    return std::nullopt;
  }
  const SummaryJson& value = RequireArray(object, path, key);
  const std::string at = Join(path, key);
  if (value.size() != 6) {
    throw FieldError(fmt::format("{}: expected 6 joint values, got {}", at, value.size()));
  }
  std::array<double, 6> joints{};
  for (size_t i = 0; i < 6; ++i) {
    joints[i] = AsNumber(value[i], fmt::format("{}[{}]", at, i));
  }
  return joints;
}

Run ReadRun(const SummaryJson& value, const std::string& at) {
  if (!value.is_object()) {
    throw FieldError(fmt::format("{}: expected an object, got {}", at, TypeName(value)));
  }
  Run run;
  run.run = Count(value, at, "run", 1);
  run.ate_estimated = ReadAte(value, at, "ate_estimated");
  run.ate_true = ReadOptionalAte(value, at, "ate_true");
  run.dynamic_ate_estimated = ReadOptionalAte(value, at, "dynamic_ate_estimated");
  run.dynamic_ate_true = ReadOptionalAte(value, at, "dynamic_ate_true");
  run.execution_time_s = OptionalNonNegative(value, at, "execution_time_s");
  run.joint_error_mean_estimated = ReadJoints(value, at, "joint_error_mean_estimated");
  run.joint_error_mean_true = ReadJoints(value, at, "joint_error_mean_true");
  return run;
}

// Runs must be numbered in increasing order (the plots and the +-5 window rely on it).
template <typename R>
void CheckOrder(const std::vector<R>& runs, const std::string& at) {
  for (size_t i = 1; i < runs.size(); ++i) {
    if (runs[i].run <= runs[i - 1].run) {
      throw FieldError(fmt::format("{}[{}].run: {} does not follow run {}", at, i, runs[i].run,
                                   runs[i - 1].run));
    }
  }
}

double Speed(const SummaryJson& object, const std::string& path) {
  const double speed = Number(object, path, "speed");
  if (speed <= 0.0 || speed > 1.0) {
    throw FieldError(fmt::format("{}: must be in (0, 1], got {}", Join(path, "speed"), speed));
  }
  return speed;
}

Trial ReadTrial(const SummaryJson& value, const std::string& at) {
  if (!value.is_object()) {
    throw FieldError(fmt::format("{}: expected an object, got {}", at, TypeName(value)));
  }
  Trial trial;
  trial.law = String(value, at, "law");
  trial.speed = Speed(value, at);
  trial.name = value.contains("name") ? String(value, at, "name")
                                      : fmt::format("{}@{:.0f}%", trial.law, 100 * trial.speed);
  trial.tcp_velocity_mps = ReadOptionalMeanStd(value, at, "tcp_velocity_mps");
  trial.initial_ate = ReadAte(value, at, "initial_ate");
  trial.initial_execution_time_s = OptionalNonNegative(value, at, "initial_execution_time_s");
  const SummaryJson& runs = RequireArray(value, at, "runs");
  const std::string runs_at = Join(at, "runs");
  if (runs.empty()) {
    throw FieldError(fmt::format("{}: empty", runs_at));
  }
  for (size_t i = 0; i < runs.size(); ++i) {
    trial.runs.push_back(ReadRun(runs[i], fmt::format("{}[{}]", runs_at, i)));
  }
  CheckOrder(trial.runs, runs_at);
  trial.converged_run = ReadConverged(value, at, "converged_run");
  if (value.contains("converged_run_true")) {
    trial.converged_run_true = ReadConverged(value, at, "converged_run_true");
  }
  trial.final_ate_estimated = ReadAteStats(value, at, "final_ate_estimated");
  if (value.contains("final_ate_true") && !value["final_ate_true"].is_null()) {
    trial.final_ate_true = ReadAteStats(value, at, "final_ate_true");
  }
  if (value.contains("dynamic_ate") && !value["dynamic_ate"].is_null()) {
    const SummaryJson& dynamic = RequireObject(value, at, "dynamic_ate");
    const std::string dyn_at = Join(at, "dynamic_ate");
    trial.dynamic_ate = DynamicAte{OptionalNonNegative(dynamic, dyn_at, "tcp_acceleration_mps2"),
                                   OptionalNonNegative(dynamic, dyn_at, "inertia_n"),
                                   ReadAteStats(dynamic, dyn_at)};
  }
  if (value.contains("execution_time_s")) {
    const SummaryJson& times = RequireObject(value, at, "execution_time_s");
    const std::string times_at = Join(at, "execution_time_s");
    trial.execution_time_s = ExecutionTimes{OptionalNonNegative(times, times_at, "initial"),
                                            OptionalNonNegative(times, times_at, "run_1"),
                                            OptionalNonNegative(times, times_at, "run_50"),
                                            OptionalNonNegative(times, times_at, "run_100")};
  }
  if (value.contains("counts")) {
    const SummaryJson& counts = RequireObject(value, at, "counts");
    const std::string counts_at = Join(at, "counts");
    auto count = [&](const char* key) {
      return counts.contains(key) ? Count(counts, counts_at, key, 0) : 0;
    };
    trial.counts = Counts{
        count("clamps"), count("rollbacks"), count("fallbacks"), count("failed_waypoints"), {}};
    if (counts.contains("waypoint_status")) {
      const SummaryJson& statuses = RequireObject(counts, counts_at, "waypoint_status");
      const std::string statuses_at = Join(counts_at, "waypoint_status");
      for (const auto& [name, n] : statuses.items()) {
        trial.counts->waypoint_status[name] = Count(statuses, statuses_at, name, 0);
      }
    }
  }
  return trial;
}

std::vector<DriftRun> ReadDriftRuns(const SummaryJson& object, const std::string& path,
                                    const std::string& key) {
  const SummaryJson& runs = RequireArray(object, path, key);
  const std::string at = Join(path, key);
  std::vector<DriftRun> out;
  for (size_t i = 0; i < runs.size(); ++i) {
    const std::string run_at = fmt::format("{}[{}]", at, i);
    if (!runs[i].is_object()) {
      throw FieldError(fmt::format("{}: expected an object, got {}", run_at, TypeName(runs[i])));
    }
    out.push_back({Count(runs[i], run_at, "run", 1), ReadAte(runs[i], run_at, "ate_estimated"),
                   ReadAte(runs[i], run_at, "ate_true")});
  }
  CheckOrder(out, at);
  return out;
}

void FlattenConfig(const SummaryJson& value, const std::string& key,
                   std::vector<std::pair<std::string, std::string>>* rows) {
  if (value.is_object() && !value.empty()) {
    for (const auto& [child_key, child] : value.items()) {
      FlattenConfig(child, key.empty() ? child_key : fmt::format("{}.{}", key, child_key), rows);
    }
    return;
  }
  if (!key.empty()) {  // an empty top-level config has no rows
    rows->emplace_back(key, value.is_string() ? value.get<std::string>() : value.dump());
  }
}

Summary Read(const SummaryJson& value) {
  if (!value.is_object()) {
    throw FieldError(fmt::format("summary: expected an object, got {}", TypeName(value)));
  }
  Summary summary;
  summary.schema = String(value, "", "schema");
  if (summary.schema != kSummarySchema) {
    throw FieldError(
        fmt::format("schema: expected \"{}\", got \"{}\"", kSummarySchema, summary.schema));
  }
  summary.wall_time_s = NonNegative(value, "", "wall_time_s");
  summary.mode = String(value, "", "mode");
  FlattenConfig(RequireObject(value, "", "config"), "", &summary.config);
  const SummaryJson& trials = RequireArray(value, "", "trials");
  for (size_t i = 0; i < trials.size(); ++i) {
    summary.trials.push_back(ReadTrial(trials[i], fmt::format("trials[{}]", i)));
  }
  if (value.contains("static_baseline") && !value["static_baseline"].is_null()) {
    const SummaryJson& rows = RequireArray(value, "", "static_baseline");
    for (size_t i = 0; i < rows.size(); ++i) {
      const std::string at = fmt::format("static_baseline[{}]", i);
      if (!rows[i].is_object()) {
        throw FieldError(fmt::format("{}: expected an object, got {}", at, TypeName(rows[i])));
      }
      StaticBaseline row;
      row.speed = Speed(rows[i], at);
      if (rows[i].contains("runs")) {
        row.runs = Count(rows[i], at, "runs", 1);
      }
      row.tcp_velocity_mps = ReadOptionalMeanStd(rows[i], at, "tcp_velocity_mps");
      row.ate_estimated = ReadAteStats(rows[i], at, "ate_estimated");
      row.ate_true = ReadAteStats(rows[i], at, "ate_true");
      summary.static_baseline.push_back(row);
    }
  }
  if (value.contains("drift") && !value["drift"].is_null()) {
    const SummaryJson& drift = RequireObject(value, "", "drift");
    Drift out;
    if (drift.contains("speed")) {
      out.speed = Speed(drift, "drift");
    }
    out.runs = ReadDriftRuns(drift, "drift", "runs");
    if (drift.contains("rigid") && !drift["rigid"].is_null()) {
      out.rigid = ReadDriftRuns(drift, "drift", "rigid");
    }
    summary.drift = std::move(out);
  }
  if (value.contains("pending_trials") && !value["pending_trials"].is_null()) {
    const SummaryJson& pending = RequireArray(value, "", "pending_trials");
    for (size_t i = 0; i < pending.size(); ++i) {
      if (!pending[i].is_string()) {
        throw FieldError(
            fmt::format("pending_trials[{}]: expected a string, got {}", i, TypeName(pending[i])));
      }
      summary.pending_trials.push_back(pending[i].get<std::string>());
    }
  }
  // A demo with trials still to run may have finished only trials without
  // learning; a summary with nothing at all is an error.
  if (summary.trials.empty() && summary.static_baseline.empty() && !summary.drift) {
    throw FieldError("trials: empty");
  }
  return summary;
}

}  // namespace

StatusOr<Summary> ParseSummary(const nlohmann::json& summary) {
  try {
    return Read(summary);
  } catch (const FieldError& error) {
    return InvalidArgument("summary.json: {}", error.what());
  } catch (const nlohmann::json::exception& error) {  // e.g. an integer out of int range
    return InvalidArgument("summary.json: {}", error.what());
  }
}

}  // namespace vilc::report
