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
  EXPECT_THAT(infinite.status().message(), HasSubstr("'position_m' is not finite"));
}

}  // namespace
}  // namespace vilc::report
