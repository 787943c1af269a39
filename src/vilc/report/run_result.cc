#include "vilc/report/run_result.h"

#include <cmath>

#include <fmt/format.h>

#include "vilc/report/record_fields.h"
#include "vilc/util/range_check.h"

namespace vilc::report {
namespace {

using Json = nlohmann::ordered_json;

Json AteToJson(const AtePair& ate) {
  return {{"position_m", ate.position_m}, {"rotation_rad", ate.rotation_rad}};
}

Json JointsToJson(const std::optional<std::vector<double>>& joints) {
  return joints ? Json(*joints) : Json(nullptr);
}

// Ranges of a run's record (docs/session.md, "result.json"): a run number
// within the stop criteria's, an ATE of a camera near its task, a run of a
// cell that lasts less than a week and counts of its waypoints.
constexpr ValueRange kRunRange = ClosedRange(1.0, 1e4);
constexpr ValueRange kAtePositionRange = ClosedRange(0.0, 1e3, "m");
constexpr ValueRange kAteRotationRange = ClosedRange(0.0, 3.2, "rad");  // pi and rounding
constexpr ValueRange kVelocityRange = ClosedRange(0.0, 1e3, "m/s");
constexpr ValueRange kExecutionTimeRange = ClosedRange(0.0, 604800.0, "s");
constexpr ValueRange kCountRange = ClosedRange(0.0, 1e9);
constexpr ValueRange kErrorRmsRange = ClosedRange(0.0, 1e3, "rad");

// A number at `key` in `range`; the message names the field's path.
double RunRanged(const Json& object, const std::string& path, const std::string& key,
                 const ValueRange& range) {
  const double value = fields::Number(object, path, key);
  if (!range.Contains(value)) {
    throw fields::FieldError(
        fmt::format("{}: must be in {}, got {}", fields::Join(path, key), range.ToString(), value));
  }
  return value;
}

// A whole number at `key` in `range`.
int RunCount(const Json& object, const std::string& path, const std::string& key,
             const ValueRange& range) {
  const Json& value = fields::Field(object, path, key);
  // The range is within int's, so get<int>() below keeps the value.
  if (!value.is_number_integer() || !range.Contains(value.get<double>())) {
    throw fields::FieldError(fmt::format("{}: must be a whole number in {}, got {}",
                                         fields::Join(path, key), range.ToString(), value.dump()));
  }
  return value.get<int>();
}

// An ATE pair; `signed_difference` for the dynamic ATE, a difference of
// errors that may be negative.
AtePair ReadRunAte(const Json& json, const std::string& key, bool signed_difference = false) {
  const Json& ate = fields::Object(fields::Field(json, "", key), key);
  if (signed_difference) {
    return {fields::Number(ate, key, "position_m"), fields::Number(ate, key, "rotation_rad")};
  }
  return {RunRanged(ate, key, "position_m", kAtePositionRange),
          RunRanged(ate, key, "rotation_rad", kAteRotationRange)};
}

std::optional<AtePair> OptionalRunAte(const Json& json, const std::string& key,
                                      bool signed_difference = false) {
  return json.contains(key) ? std::optional<AtePair>(ReadRunAte(json, key, signed_difference))
                            : std::nullopt;
}

std::optional<std::vector<double>> OptionalRunJoints(const Json& json, const std::string& key) {
  if (!fields::Has(json, key)) {
    return std::nullopt;
  }
  const Json& joints = fields::Array(json, "", key);
  std::vector<double> values;
  for (size_t k = 0; k < joints.size(); ++k) {
    if (!joints[k].is_number() || !std::isfinite(joints[k].get<double>())) {
      throw fields::FieldError(fmt::format("{}: expected a finite number, got {}",
                                           fields::At(key, k), joints[k].dump()));
    }
    values.push_back(joints[k].get<double>());
  }
  return values;
}

// `waypoint_messages`: {"INDEX": "message"}, INDEX a waypoint number.
std::vector<std::pair<int, std::string>> ReadRunMessages(const Json& json) {
  std::vector<std::pair<int, std::string>> messages;
  if (!json.contains("waypoint_messages")) {
    return messages;
  }
  const Json& object = fields::Object(json.at("waypoint_messages"), "waypoint_messages");
  for (const auto& [index, message] : object.items()) {
    const std::string at = fields::Join("waypoint_messages", index);
    const bool number = !index.empty() && index.size() <= 6 &&
                        index.find_first_not_of("0123456789") == std::string::npos;
    if (!number || !message.is_string()) {
      throw fields::FieldError(fmt::format("{}: expected a waypoint number with a message", at));
    }
    messages.emplace_back(std::stoi(index), message.get<std::string>());
  }
  return messages;
}

std::vector<std::pair<std::string, int>> ReadRunStatusCounts(const Json& json) {
  std::vector<std::pair<std::string, int>> counts;
  if (!json.contains("waypoint_status")) {
    return counts;
  }
  const Json& object = fields::Object(json.at("waypoint_status"), "waypoint_status");
  for (const auto& [name, count] : object.items()) {
    counts.emplace_back(name, RunCount(object, "waypoint_status", name, kCountRange));
  }
  return counts;
}

RunResult ParseRunResult(const Json& json) {
  fields::Object(json, "");
  RunResult r;
  r.run = RunCount(json, "", "run", kRunRange);
  r.ate_estimated = ReadRunAte(json, "ate_estimated");
  r.dynamic_ate_estimated = OptionalRunAte(json, "dynamic_ate_estimated", true);
  r.joint_error_mean_estimated = OptionalRunJoints(json, "joint_error_mean_estimated");
  r.waypoint_messages = ReadRunMessages(json);
  r.waypoint_status = ReadRunStatusCounts(json);
  r.ate_true = OptionalRunAte(json, "ate_true");
  r.dynamic_ate_true = OptionalRunAte(json, "dynamic_ate_true", true);
  r.joint_error_mean_true = OptionalRunJoints(json, "joint_error_mean_true");
  const Json& velocity =
      fields::Object(fields::Field(json, "", "tcp_velocity_mps"), "tcp_velocity_mps");
  r.tcp_velocity_mean_mps = RunRanged(velocity, "tcp_velocity_mps", "mean", kVelocityRange);
  r.tcp_velocity_std_mps = RunRanged(velocity, "tcp_velocity_mps", "std", kVelocityRange);
  r.execution_time_s = RunRanged(json, "", "execution_time_s", kExecutionTimeRange);
  r.failed_waypoints = RunCount(json, "", "failed_waypoints", kCountRange);
  r.fallbacks = RunCount(json, "", "fallbacks", kCountRange);
  r.clamps = RunCount(json, "", "clamps", kCountRange);
  r.rolled_back = fields::Bool(json, "", "rolled_back");
  r.error_rms_rad = RunRanged(json, "", "error_rms_rad", kErrorRmsRange);
  return r;
}

}  // namespace

Json RunResult::ToJson() const {
  Json json;
  json["run"] = run;
  json["ate_estimated"] = AteToJson(ate_estimated);
  if (dynamic_ate_estimated) {
    json["dynamic_ate_estimated"] = AteToJson(*dynamic_ate_estimated);
  }
  json["joint_error_mean_estimated"] = JointsToJson(joint_error_mean_estimated);
  for (const auto& [index, message] : waypoint_messages) {
    json["waypoint_messages"][std::to_string(index)] = message;
  }
  Json statuses = Json::object();
  for (const auto& [name, count] : waypoint_status) {
    statuses[name] = count;
  }
  json["waypoint_status"] = statuses;
  if (ate_true) {
    json["ate_true"] = AteToJson(*ate_true);
  }
  if (dynamic_ate_true) {
    json["dynamic_ate_true"] = AteToJson(*dynamic_ate_true);
  }
  if (joint_error_mean_true) {
    json["joint_error_mean_true"] = *joint_error_mean_true;
  }
  json["tcp_velocity_mps"] = {{"mean", tcp_velocity_mean_mps}, {"std", tcp_velocity_std_mps}};
  json["execution_time_s"] = execution_time_s;
  json["failed_waypoints"] = failed_waypoints;
  json["fallbacks"] = fallbacks;
  json["clamps"] = clamps;
  json["rolled_back"] = rolled_back;
  json["error_rms_rad"] = error_rms_rad;
  return json;
}

StatusOr<RunResult> RunResultFromJson(const Json& json, const std::string& source) {
  // "SOURCE: not a run result: PATH: what is wrong".
  return fields::ParseRecord(fmt::format("{}: not a run result", source),
                             [&json] { return ParseRunResult(json); });
}

}  // namespace vilc::report
