#include "vilc/report/run_result.h"

#include <cmath>

#include <fmt/format.h>

namespace vilc::report {
namespace {

using Json = nlohmann::ordered_json;

Json AteToJson(const AtePair& ate) {
  return {{"position_m", ate.position_m}, {"rotation_rad", ate.rotation_rad}};
}

Json JointsToJson(const std::optional<std::vector<double>>& joints) {
  return joints ? Json(*joints) : Json(nullptr);
}

// A finite number at `key`; json's own exceptions name neither file nor key.
double Finite(const Json& object, const std::string& key) {
  const double value = object.at(key).get<double>();
  if (!std::isfinite(value)) {
    throw std::invalid_argument(fmt::format("'{}' is not finite", key));
  }
  return value;
}

AtePair AteFromJson(const Json& json) {
  return {Finite(json, "position_m"), Finite(json, "rotation_rad")};
}

std::optional<AtePair> OptionalAte(const Json& json, const std::string& key) {
  return json.contains(key) ? std::optional<AtePair>(AteFromJson(json.at(key))) : std::nullopt;
}

std::optional<std::vector<double>> OptionalJoints(const Json& json, const std::string& key) {
  if (!json.contains(key) || json.at(key).is_null()) {
    return std::nullopt;
  }
  return json.at(key).get<std::vector<double>>();
}

RunResult ParseRunResult(const Json& json) {
  RunResult r;
  r.run = json.at("run").get<int>();
  r.ate_estimated = AteFromJson(json.at("ate_estimated"));
  r.dynamic_ate_estimated = OptionalAte(json, "dynamic_ate_estimated");
  r.joint_error_mean_estimated = OptionalJoints(json, "joint_error_mean_estimated");
  // Named: a range-for over items() of a temporary would outlive it.
  const Json messages = json.value("waypoint_messages", Json::object());
  for (const auto& [index, message] : messages.items()) {
    r.waypoint_messages.emplace_back(std::stoi(index), message.get<std::string>());
  }
  const Json statuses = json.value("waypoint_status", Json::object());
  for (const auto& [name, count] : statuses.items()) {
    r.waypoint_status.emplace_back(name, count.get<int>());
  }
  r.ate_true = OptionalAte(json, "ate_true");
  r.dynamic_ate_true = OptionalAte(json, "dynamic_ate_true");
  r.joint_error_mean_true = OptionalJoints(json, "joint_error_mean_true");
  r.tcp_velocity_mean_mps = Finite(json.at("tcp_velocity_mps"), "mean");
  r.tcp_velocity_std_mps = Finite(json.at("tcp_velocity_mps"), "std");
  r.execution_time_s = Finite(json, "execution_time_s");
  r.failed_waypoints = json.at("failed_waypoints").get<int>();
  r.fallbacks = json.at("fallbacks").get<int>();
  r.clamps = json.at("clamps").get<int>();
  r.rolled_back = json.at("rolled_back").get<bool>();
  r.error_rms_rad = Finite(json, "error_rms_rad");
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
  try {
    return ParseRunResult(json);
  } catch (const nlohmann::json::exception& e) {
    return ParseError("{}: not a run result: {}", source, e.what());
  } catch (const std::exception& e) {
    return ParseError("{}: not a run result: {}", source, e.what());
  }
}

}  // namespace vilc::report
