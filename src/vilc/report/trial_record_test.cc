#include "vilc/report/trial_record.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

namespace vilc::report {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using Json = nlohmann::ordered_json;

RunResult ExampleRun(int run, double position_m) {
  RunResult r;
  r.run = run;
  r.ate_estimated = {position_m, 2.0 * position_m};
  r.joint_error_mean_estimated = std::vector<double>{1e-4, -2e-4, 3e-4, 0.0, 5e-5, -6e-5};
  r.waypoint_status = {{"ok", 22}, {"ik_failed", 1}};
  r.ate_true = AtePair{0.5 * position_m, position_m};
  r.tcp_velocity_mean_mps = 0.18;
  r.tcp_velocity_std_mps = 0.03;
  r.execution_time_s = 3.25 + 0.01 * run;
  r.error_rms_rad = 1e-3;
  return r;
}

// Every optional part present: a trial without learning with truth, a
// dynamic ATE with a payload and a waypoint status.
TrialRecord ExampleRecord() {
  TrialRecord t;
  t.name = "static_thesis@40%";
  t.law = "static_thesis";
  t.speed = 0.4;
  t.session = "out/sessions/static_thesis_40";
  t.tcp_velocity_mps = {0.18, 0.03};
  t.initial_ate = {2.5e-3, 3.5e-3};
  t.initial_execution_time_s = 3.19;
  t.runs = {ExampleRun(1, 4e-3), ExampleRun(2, 2e-3)};
  t.converged_run = {2, std::nullopt};
  t.final_ate_estimated = {3e-3, 6e-3, 1.4e-3, 2.8e-3};
  t.converged_run_true = ConvergedRun{1, 2};
  t.final_ate_true = AteStats{1.5e-3, 3e-3, 7e-4, 1.4e-3};
  t.dynamic_ate = DynamicAte{1.23, 0.61, {2.1e-3, 3.1e-3, 1.5e-3, 2.2e-3}};
  t.execution_time_s = {3.19, 3.26, std::nullopt, std::nullopt};
  t.counts = {2, 1, 3, 0, {{"ik_failed", 2}, {"configuration_changed", 4}}};
  t.drift_from_first_run =
      std::vector<DriftEntry>{{1, {0.0, 0.0}, AtePair{0.0, 0.0}}, {2, {7e-3, 1e-2}, std::nullopt}};
  return t;
}

std::vector<std::string> RecordKeys(const Json& json) {
  std::vector<std::string> keys;
  for (const auto& item : json.items()) {
    keys.push_back(item.key());
  }
  return keys;
}

// What ToJson writes, TrialRecordFromJson reads back to an equal struct, and
// the keys are those of docs/report.md in the order the file has them.
TEST(TrialRecord, ReadsBackWhatItWrites) {
  const TrialRecord t = ExampleRecord();
  const Json json = t.ToJson();
  EXPECT_THAT(RecordKeys(json),
              ElementsAre("name", "law", "speed", "session", "tcp_velocity_mps", "initial_ate",
                          "initial_execution_time_s", "runs", "converged_run",
                          "final_ate_estimated", "converged_run_true", "final_ate_true",
                          "dynamic_ate", "execution_time_s", "counts", "drift_from_first_run"));
  EXPECT_THAT(RecordKeys(json["final_ate_estimated"]),
              ElementsAre("position_m", "rotation_rad", "position_std_m", "rotation_std_rad"));
  EXPECT_THAT(RecordKeys(json["dynamic_ate"]),
              ElementsAre("position_m", "position_std_m", "rotation_rad", "rotation_std_rad",
                          "tcp_acceleration_mps2", "inertia_n"));
  EXPECT_THAT(RecordKeys(json["counts"]["waypoint_status"]),
              ElementsAre("ik_failed", "configuration_changed"));
  EXPECT_EQ(json["converged_run"].dump(), R"({"position":2,"rotation":null})");
  EXPECT_EQ(json["execution_time_s"].dump(),
            R"({"initial":3.19,"run_1":3.26,"run_50":null,"run_100":null})");
  // A drift entry without the truth leaves ate_true out.
  EXPECT_EQ(json["drift_from_first_run"][1].dump(),
            R"({"run":2,"ate_estimated":{"position_m":0.007,"rotation_rad":0.01}})");
  EXPECT_EQ(json["runs"][1], t.runs[1].ToJson());

  StatusOr<TrialRecord> back = TrialRecordFromJson(json, "t.json");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(*back == t);
  EXPECT_EQ(back->ToJson().dump(), json.dump());
  EXPECT_EQ(back->counts.waypoint_status[1],
            std::make_pair(std::string("configuration_changed"), 4));
  EXPECT_FALSE(back->converged_run.rotation.has_value());
  EXPECT_FALSE((*back->drift_from_first_run)[1].ate_true.has_value());
}

// A trial with learning of a real cell: no truth, no dynamic ATE, no drift.
TEST(TrialRecord, TheOptionalPartsAreLeftOutAndReadBackAbsent) {
  TrialRecord t = ExampleRecord();
  t.converged_run_true.reset();
  t.final_ate_true.reset();
  t.dynamic_ate.reset();
  t.drift_from_first_run.reset();
  const Json json = t.ToJson();
  for (const char* key :
       {"converged_run_true", "final_ate_true", "dynamic_ate", "drift_from_first_run"}) {
    EXPECT_FALSE(json.contains(key)) << key;
  }
  StatusOr<TrialRecord> back = TrialRecordFromJson(json, "t.json");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(*back == t);
}

std::string RecordErrorOf(const Json& json) {
  StatusOr<TrialRecord> read = TrialRecordFromJson(json, "out/trial.json");
  EXPECT_FALSE(read.ok());
  return read.ok() ? std::string() : read.status().message();
}

TEST(TrialRecord, AMissingOrBadFieldIsAnErrorNamingTheFileAndThePath) {
  Json json = ExampleRecord().ToJson();
  json.erase("session");
  EXPECT_EQ(RecordErrorOf(json), "out/trial.json: session: missing");
  json = ExampleRecord().ToJson();
  json["counts"].erase("rollbacks");
  EXPECT_EQ(RecordErrorOf(json), "out/trial.json: counts.rollbacks: missing");
  json = ExampleRecord().ToJson();
  json["final_ate_estimated"]["rotation_std_rad"] = "small";
  EXPECT_EQ(RecordErrorOf(json),
            "out/trial.json: final_ate_estimated.rotation_std_rad: expected a number, got string");
  json = ExampleRecord().ToJson();
  json["dynamic_ate"]["position_m"] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(RecordErrorOf(json), "out/trial.json: dynamic_ate.position_m: not a finite number");
  json = ExampleRecord().ToJson();
  json["converged_run"]["position"] = 2.5;
  EXPECT_EQ(RecordErrorOf(json),
            "out/trial.json: converged_run.position: expected an integer, got 2.5");
  json = ExampleRecord().ToJson();
  json["drift_from_first_run"][1]["ate_estimated"].erase("rotation_rad");
  EXPECT_EQ(RecordErrorOf(json),
            "out/trial.json: drift_from_first_run[1].ate_estimated.rotation_rad: missing");
  json = ExampleRecord().ToJson();
  json["runs"] = Json::array();
  EXPECT_EQ(RecordErrorOf(json), "out/trial.json: runs: empty");
  json = ExampleRecord().ToJson();
  json["runs"][1].erase("clamps");
  const std::string run = RecordErrorOf(json);
  EXPECT_THAT(run, HasSubstr("out/trial.json: runs[1]: not a run result"));
  EXPECT_THAT(run, HasSubstr("clamps"));
  EXPECT_EQ(RecordErrorOf(Json::array()), "out/trial.json: record: expected an object, got array");
}

}  // namespace
}  // namespace vilc::report
