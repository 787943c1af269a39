#include "vilc/report/demo_summary.h"

#include "vilc/report/record_fields.h"

namespace vilc::report {
namespace fields {
namespace {

Json StaticBaselineToJson(const StaticBaseline& row) {
  return {{"speed", row.speed},
          {"runs", row.runs ? Json(*row.runs) : Json(nullptr)},
          {"tcp_velocity_mps",
           row.tcp_velocity_mps ? MeanStdToJson(*row.tcp_velocity_mps) : Json(nullptr)},
          {"ate_estimated", SpreadAteToJson(row.ate_estimated)},
          {"ate_true", SpreadAteToJson(row.ate_true)}};
}

Json DriftEntriesToJson(const std::vector<DriftEntry>& entries) {
  Json json = Json::array();
  for (const DriftEntry& entry : entries) {
    json.push_back(DriftEntryToJson(entry, true));
  }
  return json;
}

StaticBaseline ReadStaticBaseline(const Json& value, const std::string& at) {
  Object(value, at);
  StaticBaseline row;
  row.speed = Number(value, at, "speed");
  row.runs = NullableInteger(value, at, "runs");
  if (Has(value, "tcp_velocity_mps")) {
    row.tcp_velocity_mps = ReadMeanStd(value, at, "tcp_velocity_mps");
  }
  for (const auto& [key, ate] :
       {std::pair<const char*, AteStats*>{"ate_estimated", &row.ate_estimated},
        {"ate_true", &row.ate_true}}) {
    *ate = ReadAteStatsAt(Object(Field(value, at, key), Join(at, key)), Join(at, key));
  }
  return row;
}

DriftSection ReadDrift(const Json& json) {
  const Json& drift = Object(Field(json, "", "drift"), "drift");
  DriftSection out;
  out.speed = Number(drift, "drift", "speed");
  out.runs = ReadDriftEntries(drift, "drift", "runs");
  if (drift.contains("rigid")) {
    out.rigid = ReadDriftEntries(drift, "drift", "rigid");
  }
  return out;
}

DemoSummary ReadDemoSummary(const Json& json) {
  Object(json, "");
  Schema(json, kSummarySchema);
  DemoSummary s;
  s.wall_time_s = Number(json, "", "wall_time_s");
  s.mode = String(json, "", "mode");
  s.config = Object(Field(json, "", "config"), "config");
  const Json& trials = Array(json, "", "trials");
  for (size_t i = 0; i < trials.size(); ++i) {
    s.trials.push_back(ReadTrialRecordAt(trials[i], At("trials", i)));
  }
  if (json.contains("invocations")) {
    s.invocations = Integer(json, "", "invocations");
  }
  if (json.contains("static_baseline")) {
    const Json& rows = Array(json, "", "static_baseline");
    for (size_t i = 0; i < rows.size(); ++i) {
      s.static_baseline.push_back(ReadStaticBaseline(rows[i], At("static_baseline", i)));
    }
  }
  if (json.contains("drift")) {
    s.drift = ReadDrift(json);
  }
  if (json.contains("pending_trials")) {
    const Json& pending = Array(json, "", "pending_trials");
    for (size_t i = 0; i < pending.size(); ++i) {
      if (!pending[i].is_string()) {
        throw FieldError(fmt::format("{}: expected a string, got {}", At("pending_trials", i),
                                     pending[i].type_name()));
      }
      s.pending_trials.push_back(pending[i].get<std::string>());
    }
  }
  return s;
}

DemoTrialIdentity ReadIdentity(const Json& json) {
  Object(json, "");
  Schema(json, kDemoTrialSchema);
  const Json& trial = Object(Field(json, "", "trial"), "trial");
  return {String(trial, "trial", "name"),       String(trial, "trial", "kind"),
          String(trial, "trial", "law"),        Number(trial, "trial", "speed"),
          Integer(trial, "trial", "max_runs"),  Bool(trial, "trial", "learning"),
          Bool(trial, "trial", "static_mount"), String(trial, "trial", "camera")};
}

}  // namespace
}  // namespace fields

nlohmann::ordered_json DemoSummary::ToJson() const {
  using fields::Json;
  Json trial_list = Json::array();
  for (const TrialRecord& trial : trials) {
    trial_list.push_back(trial.ToJson());
  }
  Json json = {{"schema", kSummarySchema},
               {"wall_time_s", wall_time_s},
               {"mode", mode},
               {"config", config},
               {"trials", std::move(trial_list)}};
  if (invocations) {
    json["invocations"] = *invocations;
  }
  if (!static_baseline.empty()) {
    Json rows = Json::array();
    for (const StaticBaseline& row : static_baseline) {
      rows.push_back(fields::StaticBaselineToJson(row));
    }
    json["static_baseline"] = std::move(rows);
  }
  if (drift) {
    json["drift"] = {{"speed", drift->speed}, {"runs", fields::DriftEntriesToJson(drift->runs)}};
    if (drift->rigid) {
      json["drift"]["rigid"] = fields::DriftEntriesToJson(*drift->rigid);
    }
  }
  if (!pending_trials.empty()) {
    json["pending_trials"] = pending_trials;
  }
  return json;
}

StatusOr<DemoSummary> DemoSummaryFromJson(const nlohmann::ordered_json& json,
                                          const std::string& source) {
  return fields::ParseRecord(source, [&json] { return fields::ReadDemoSummary(json); });
}

nlohmann::ordered_json DemoTrialIdentity::ToJson() const {
  return {{"name", name},
          {"kind", kind},
          {"law", law},
          {"speed", speed},
          {"max_runs", max_runs},
          {"learning", learning},
          {"static_mount", static_mount},
          {"camera", camera}};
}

nlohmann::ordered_json DemoTrialRecord::ToJson() const {
  return {{"schema", kDemoTrialSchema},
          {"trial", trial.ToJson()},
          {"compute_time_s", compute_time_s},
          {"summary", summary.ToJson()}};
}

StatusOr<DemoTrialIdentity> DemoTrialIdentityFromJson(const nlohmann::ordered_json& json,
                                                      const std::string& source) {
  return fields::ParseRecord(source, [&json] { return fields::ReadIdentity(json); });
}

StatusOr<DemoTrialRecord> DemoTrialRecordFromJson(const nlohmann::ordered_json& json,
                                                  const std::string& source) {
  return fields::ParseRecord(source, [&json] {
    DemoTrialRecord record;
    record.trial = fields::ReadIdentity(json);
    record.compute_time_s = fields::Number(json, "", "compute_time_s");
    record.summary = fields::ReadTrialRecordAt(fields::Field(json, "", "summary"), "summary");
    return record;
  });
}

}  // namespace vilc::report
