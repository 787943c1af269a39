#include "vilc/report/trial_record.h"

#include "vilc/report/record_fields.h"

namespace vilc::report {
namespace fields {
namespace {

Json DynamicAteToJson(const DynamicAte& dynamic) {
  Json json = SpreadAteToJson(dynamic.ate);
  if (dynamic.tcp_acceleration_mps2) {
    json["tcp_acceleration_mps2"] = *dynamic.tcp_acceleration_mps2;
  }
  if (dynamic.inertia_n) {
    json["inertia_n"] = *dynamic.inertia_n;
  }
  return json;
}

Json ExecutionTimesToJson(const ExecutionTimes& times) {
  return {{"initial", OptionalToJson(times.initial)},
          {"run_1", OptionalToJson(times.run_1)},
          {"run_50", OptionalToJson(times.run_50)},
          {"run_100", OptionalToJson(times.run_100)}};
}

Json CountsToJson(const TrialCounts& counts) {
  Json statuses = Json::object();
  for (const auto& [name, n] : counts.waypoint_status) {
    statuses[name] = n;
  }
  return {{"clamps", counts.clamps},
          {"rollbacks", counts.rollbacks},
          {"fallbacks", counts.fallbacks},
          {"failed_waypoints", counts.failed_waypoints},
          {"waypoint_status", statuses}};
}

std::optional<double> OptionalNumber(const Json& object, const std::string& path,
                                     const std::string& key) {
  return object.contains(key) ? std::optional<double>(Number(object, path, key)) : std::nullopt;
}

DynamicAte ReadDynamicAte(const Json& object, const std::string& path) {
  const std::string at = Join(path, "dynamic_ate");
  const Json& value = Object(Field(object, path, "dynamic_ate"), at);
  return {OptionalNumber(value, at, "tcp_acceleration_mps2"),
          OptionalNumber(value, at, "inertia_n"), ReadAteStatsAt(value, at)};
}

ExecutionTimes ReadExecutionTimes(const Json& object, const std::string& path) {
  const std::string at = Join(path, "execution_time_s");
  const Json& value = Object(Field(object, path, "execution_time_s"), at);
  return {NullableNumber(value, at, "initial"), NullableNumber(value, at, "run_1"),
          NullableNumber(value, at, "run_50"), NullableNumber(value, at, "run_100")};
}

TrialCounts ReadCounts(const Json& object, const std::string& path) {
  const std::string at = Join(path, "counts");
  const Json& value = Object(Field(object, path, "counts"), at);
  TrialCounts counts{Integer(value, at, "clamps"),
                     Integer(value, at, "rollbacks"),
                     Integer(value, at, "fallbacks"),
                     Integer(value, at, "failed_waypoints"),
                     {}};
  const std::string statuses_at = Join(at, "waypoint_status");
  const Json& statuses = Object(Field(value, at, "waypoint_status"), statuses_at);
  for (const auto& [name, n] : statuses.items()) {
    counts.waypoint_status.emplace_back(name, Integer(statuses, statuses_at, name));
  }
  return counts;
}

std::vector<RunResult> ReadRuns(const Json& object, const std::string& path) {
  const Json& runs = Array(object, path, "runs");
  const std::string at = Join(path, "runs");
  if (runs.empty()) {
    throw FieldError(fmt::format("{}: empty", at));
  }
  std::vector<RunResult> results;
  for (size_t i = 0; i < runs.size(); ++i) {
    StatusOr<RunResult> run = RunResultFromJson(runs[i], At(at, i));
    if (!run.ok()) {
      throw FieldError(run.status().message());
    }
    results.push_back(std::move(run).value());
  }
  return results;
}

}  // namespace

Json DriftEntryToJson(const DriftEntry& entry, bool null_truth) {
  Json json = {{"run", entry.run}, {"ate_estimated", AtePairToJson(entry.ate_estimated)}};
  if (entry.ate_true) {
    json["ate_true"] = AtePairToJson(*entry.ate_true);
  } else if (null_truth) {
    json["ate_true"] = nullptr;
  }
  return json;
}

std::vector<DriftEntry> ReadDriftEntries(const Json& object, const std::string& path,
                                         const std::string& key) {
  const Json& entries = Array(object, path, key);
  const std::string at = Join(path, key);
  std::vector<DriftEntry> out;
  for (size_t i = 0; i < entries.size(); ++i) {
    const std::string entry_at = At(at, i);
    const Json& entry = Object(entries[i], entry_at);
    out.push_back({Integer(entry, entry_at, "run"), ReadAtePair(entry, entry_at, "ate_estimated"),
                   Has(entry, "ate_true")
                       ? std::optional<AtePair>(ReadAtePair(entry, entry_at, "ate_true"))
                       : std::nullopt});
  }
  return out;
}

TrialRecord ReadTrialRecordAt(const Json& json, const std::string& path) {
  Object(json, path);
  TrialRecord t;
  t.name = String(json, path, "name");
  t.law = String(json, path, "law");
  t.speed = Number(json, path, "speed");
  t.session = String(json, path, "session");
  t.tcp_velocity_mps = ReadMeanStd(json, path, "tcp_velocity_mps");
  t.initial_ate = ReadAtePair(json, path, "initial_ate");
  t.initial_execution_time_s = Number(json, path, "initial_execution_time_s");
  t.runs = ReadRuns(json, path);
  t.converged_run = ReadConvergedRun(json, path, "converged_run");
  t.final_ate_estimated = ReadAteStatsAt(
      Object(Field(json, path, "final_ate_estimated"), Join(path, "final_ate_estimated")),
      Join(path, "final_ate_estimated"));
  if (json.contains("converged_run_true")) {
    t.converged_run_true = ReadConvergedRun(json, path, "converged_run_true");
  }
  if (json.contains("final_ate_true")) {
    const std::string at = Join(path, "final_ate_true");
    t.final_ate_true = ReadAteStatsAt(Object(Field(json, path, "final_ate_true"), at), at);
  }
  if (json.contains("dynamic_ate")) {
    t.dynamic_ate = ReadDynamicAte(json, path);
  }
  t.execution_time_s = ReadExecutionTimes(json, path);
  t.counts = ReadCounts(json, path);
  if (json.contains("drift_from_first_run")) {
    t.drift_from_first_run = ReadDriftEntries(json, path, "drift_from_first_run");
  }
  return t;
}

}  // namespace fields

nlohmann::ordered_json TrialRecord::ToJson() const {
  using fields::Json;
  Json json;
  json["name"] = name;
  json["law"] = law;
  json["speed"] = speed;
  json["session"] = session;
  json["tcp_velocity_mps"] = fields::MeanStdToJson(tcp_velocity_mps);
  json["initial_ate"] = fields::AtePairToJson(initial_ate);
  json["initial_execution_time_s"] = initial_execution_time_s;
  Json run_list = Json::array();
  for (const RunResult& r : runs) {
    run_list.push_back(r.ToJson());
  }
  json["runs"] = std::move(run_list);
  json["converged_run"] = fields::ConvergedRunToJson(converged_run);
  json["final_ate_estimated"] = fields::FinalAteToJson(final_ate_estimated);
  if (converged_run_true) {
    json["converged_run_true"] = fields::ConvergedRunToJson(*converged_run_true);
  }
  if (final_ate_true) {
    json["final_ate_true"] = fields::FinalAteToJson(*final_ate_true);
  }
  if (dynamic_ate) {
    json["dynamic_ate"] = fields::DynamicAteToJson(*dynamic_ate);
  }
  json["execution_time_s"] = fields::ExecutionTimesToJson(execution_time_s);
  json["counts"] = fields::CountsToJson(counts);
  if (drift_from_first_run) {
    Json drift = Json::array();
    for (const DriftEntry& entry : *drift_from_first_run) {
      drift.push_back(fields::DriftEntryToJson(entry, false));
    }
    json["drift_from_first_run"] = std::move(drift);
  }
  return json;
}

StatusOr<TrialRecord> TrialRecordFromJson(const nlohmann::ordered_json& json,
                                          const std::string& source) {
  return fields::ParseRecord(source, [&json] { return fields::ReadTrialRecordAt(json, ""); });
}

}  // namespace vilc::report
