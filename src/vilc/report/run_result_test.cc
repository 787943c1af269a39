#include "vilc/report/run_result.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

namespace vilc::report {
namespace {

using ::testing::HasSubstr;

RunResult Example() {
  RunResult r;
  r.run = 3;
  r.ate_estimated = {1.25e-3, 2.5e-3};
  r.dynamic_ate_estimated = AtePair{2e-3, 3e-3};
  r.joint_error_mean_estimated = std::vector<double>{1e-4, -2e-4, 3e-4, 0.0, 5e-5, -6e-5};
  r.waypoint_messages = {{4, "odometry fell back"}, {11, "the arm configuration changed"}};
  r.waypoint_status = {{"ok", 21}, {"odometry_fallback", 1}, {"configuration_changed", 1}};
  r.ate_true = AtePair{1.0e-3, 2.0e-3};
  r.tcp_velocity_mean_mps = 0.21;
  r.tcp_velocity_std_mps = 0.03;
  r.execution_time_s = 9.75;
  r.failed_waypoints = 0;
  r.fallbacks = 1;
  r.clamps = 2;
  r.rolled_back = true;
  r.error_rms_rad = 4.5e-3;
  return r;
}

// What ToJson writes, RunResultFromJson reads back exactly, and the file's
// keys are the documented ones in their order (docs/session.md).
TEST(RunResult, ReadsBackWhatItWrites) {
  const RunResult r = Example();
  const nlohmann::ordered_json json = r.ToJson();
  std::vector<std::string> keys;
  for (const auto& item : json.items()) {
    keys.push_back(item.key());
  }
  EXPECT_THAT(keys, ::testing::ElementsAre("run", "ate_estimated", "dynamic_ate_estimated",
                                           "joint_error_mean_estimated", "waypoint_messages",
                                           "waypoint_status", "ate_true", "tcp_velocity_mps",
                                           "execution_time_s", "failed_waypoints", "fallbacks",
                                           "clamps", "rolled_back", "error_rms_rad"));
  EXPECT_EQ(json["waypoint_messages"]["11"], "the arm configuration changed");
  StatusOr<RunResult> back = RunResultFromJson(json, "r.json");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->ToJson().dump(), json.dump());
  EXPECT_EQ(back->ate_estimated.position_m, 1.25e-3);
  EXPECT_EQ(back->waypoint_status[1].first, "odometry_fallback");
  EXPECT_FALSE(back->dynamic_ate_true.has_value());
  EXPECT_FALSE(back->joint_error_mean_true.has_value());
  EXPECT_TRUE(back->rolled_back);
}

TEST(RunResult, NoUsableJointErrorIsWrittenAsNull) {
  RunResult r = Example();
  r.joint_error_mean_estimated.reset();
  const nlohmann::ordered_json json = r.ToJson();
  EXPECT_TRUE(json["joint_error_mean_estimated"].is_null());
  EXPECT_FALSE(RunResultFromJson(json, "r.json")->joint_error_mean_estimated.has_value());
}

TEST(RunResult, AMissingOrBadFieldIsAnErrorNamingTheFile) {
  nlohmann::ordered_json json = Example().ToJson();
  json.erase("clamps");
  StatusOr<RunResult> missing = RunResultFromJson(json, "iter_0003/result.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.status().message(), HasSubstr("iter_0003/result.json"));
  EXPECT_THAT(missing.status().message(), HasSubstr("clamps"));
  json = Example().ToJson();
  json["execution_time_s"] = "fast";
  EXPECT_FALSE(RunResultFromJson(json, "r.json").ok());
  json = Example().ToJson();
  json["ate_estimated"]["position_m"] = std::numeric_limits<double>::infinity();
  StatusOr<RunResult> infinite = RunResultFromJson(json, "r.json");
  ASSERT_FALSE(infinite.ok());
  EXPECT_THAT(infinite.status().message(),
              HasSubstr("r.json: not a run result: ate_estimated.position_m: not a finite number"));
}

// Values outside their range, nulls and library-level type errors name the
// file, the field's path, the value and the range (not nlohmann's
// "[json.exception.type_error.302] type must be number, but is null").
TEST(RunResult, ValuesOutsideTheirRangeAreErrorsNamingTheField) {
  const std::vector<std::pair<void (*)(nlohmann::ordered_json*), std::string>> cases = {
      {[](nlohmann::ordered_json* j) { (*j)["execution_time_s"] = -999998.9; },
       "execution_time_s: must be in [0, 604800] s, got -999998.9"},
      {[](nlohmann::ordered_json* j) { (*j)["error_rms_rad"] = nullptr; },
       "error_rms_rad: expected a number, got null"},
      {[](nlohmann::ordered_json* j) { (*j)["ate_estimated"]["rotation_rad"] = -0.5; },
       "ate_estimated.rotation_rad: must be in [0, 3.2] rad, got -0.5"},
      {[](nlohmann::ordered_json* j) { (*j)["ate_true"]["position_m"] = 1e308; },
       "ate_true.position_m: must be in [0, 1000] m, got 1e+308"},
      {[](nlohmann::ordered_json* j) { (*j)["tcp_velocity_mps"]["std"] = -1; },
       "tcp_velocity_mps.std: must be in [0, 1000] m/s, got -1"},
      {[](nlohmann::ordered_json* j) { (*j)["run"] = 0; },
       "run: must be a whole number in [1, 10000], got 0"},
      {[](nlohmann::ordered_json* j) { (*j)["clamps"] = 4294967296LL; },
       "clamps: must be a whole number in [0, 1000000000], got 4294967296"},
      {[](nlohmann::ordered_json* j) { (*j)["fallbacks"] = 1.5; },
       "fallbacks: must be a whole number in [0, 1000000000], got 1.5"},
      {[](nlohmann::ordered_json* j) { (*j)["waypoint_status"]["ok"] = -2; },
       "waypoint_status.ok: must be a whole number in [0, 1000000000], got -2"},
      {[](nlohmann::ordered_json* j) { (*j)["waypoint_messages"]["x1"] = "m"; },
       "waypoint_messages.x1: expected a waypoint number with a message"},
      {[](nlohmann::ordered_json* j) { (*j)["joint_error_mean_estimated"][2] = "a"; },
       "joint_error_mean_estimated[2]: expected a finite number, got \"a\""},
      {[](nlohmann::ordered_json* j) { (*j)["rolled_back"] = 1; },
       "rolled_back: expected a boolean, got number"},
  };
  for (const auto& [spoil, expected] : cases) {
    nlohmann::ordered_json json = Example().ToJson();
    spoil(&json);
    const StatusOr<RunResult> result = RunResultFromJson(json, "iter_0003/result.json");
    ASSERT_FALSE(result.ok()) << expected;
    EXPECT_EQ(result.status().code(), StatusCode::kParseError);
    EXPECT_EQ(result.status().message(), "iter_0003/result.json: not a run result: " + expected);
  }
  // A dynamic ATE is a difference of errors: negative is in range.
  nlohmann::ordered_json json = Example().ToJson();
  json["dynamic_ate_estimated"]["position_m"] = -1e-4;
  EXPECT_TRUE(RunResultFromJson(json, "r.json").ok());
}

}  // namespace
}  // namespace vilc::report
