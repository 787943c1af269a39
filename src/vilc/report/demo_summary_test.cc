#include "vilc/report/demo_summary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace vilc::report {
namespace {

using ::testing::ElementsAre;
using Json = nlohmann::ordered_json;

TrialRecord ExampleTrial(const std::string& law) {
  TrialRecord t;
  t.name = law + "@40%";
  t.law = law;
  t.speed = 0.4;
  t.session = "out/sessions/learning_" + law + "_40";
  t.tcp_velocity_mps = {0.18, 0.03};
  t.initial_ate = {2.5e-3, 3.5e-3};
  t.initial_execution_time_s = 3.19;
  RunResult run;
  run.run = 1;
  run.ate_estimated = {4e-3, 5e-3};
  run.waypoint_status = {{"ok", 23}};
  run.execution_time_s = 3.2;
  t.runs = {run};
  t.converged_run = {std::nullopt, std::nullopt};
  t.final_ate_estimated = {4e-3, 5e-3, 0.0, 0.0};
  t.execution_time_s = {3.19, 3.2, std::nullopt, std::nullopt};
  return t;
}

std::vector<DriftEntry> DriftRuns(double scale) {
  return {{1, {0.0, 0.0}, AtePair{0.0, 0.0}}, {2, {7e-3 * scale, 1e-2 * scale}, std::nullopt}};
}

// A demo with every section: static baseline, drift with its rigid mount,
// pending trials.
DemoSummary ExampleSummary() {
  DemoSummary s;
  s.wall_time_s = 812.5;
  s.mode = "default";
  s.config = {{"scenario", "thesis"}, {"laws", {"thesis", "norm-optimal"}}, {"max_step_rad", 0.5}};
  s.trials = {ExampleTrial("thesis"), ExampleTrial("norm-optimal")};
  s.invocations = 3;
  s.static_baseline = {
      {0.4, 20, MeanStd{0.18, 0.03}, {5.3e-4, 1e-3, 4e-5, 1.2e-4}, {2.1e-5, 4e-5, 3e-6, 1e-5}}};
  s.drift = DriftSection{0.4, DriftRuns(1.0), DriftRuns(0.1)};
  s.pending_trials = {"static_thesis_40"};
  return s;
}

std::vector<std::string> SummaryKeys(const Json& json) {
  std::vector<std::string> keys;
  for (const auto& item : json.items()) {
    keys.push_back(item.key());
  }
  return keys;
}

TEST(DemoSummary, ReadsBackWhatItWrites) {
  const DemoSummary s = ExampleSummary();
  const Json json = s.ToJson();
  EXPECT_THAT(SummaryKeys(json),
              ElementsAre("schema", "wall_time_s", "mode", "config", "trials", "invocations",
                          "static_baseline", "drift", "pending_trials"));
  EXPECT_EQ(json["schema"], "vilc-summary/1");
  EXPECT_THAT(SummaryKeys(json["static_baseline"][0]),
              ElementsAre("speed", "runs", "tcp_velocity_mps", "ate_estimated", "ate_true"));
  EXPECT_THAT(SummaryKeys(json["static_baseline"][0]["ate_true"]),
              ElementsAre("position_m", "position_std_m", "rotation_rad", "rotation_std_rad"));
  EXPECT_THAT(SummaryKeys(json["drift"]), ElementsAre("speed", "runs", "rigid"));
  // In the summary's drift a missing truth is null (in a trial it is left out).
  EXPECT_EQ(
      json["drift"]["runs"][1].dump(),
      R"({"run":2,"ate_estimated":{"position_m":0.007,"rotation_rad":0.01},"ate_true":null})");
  EXPECT_EQ(json["trials"][1], s.trials[1].ToJson());
  StatusOr<DemoSummary> back = DemoSummaryFromJson(json, "summary.json");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(*back == s);
  EXPECT_EQ(back->ToJson().dump(), json.dump());
}

// A session's summary: one trial and nothing else.
TEST(DemoSummary, ASessionSummaryHasOnlyItsTrials) {
  DemoSummary s = ExampleSummary();
  s.mode = "session";
  s.invocations.reset();
  s.static_baseline.clear();
  s.drift.reset();
  s.pending_trials.clear();
  s.trials.resize(1);
  const Json json = s.ToJson();
  EXPECT_THAT(SummaryKeys(json), ElementsAre("schema", "wall_time_s", "mode", "config", "trials"));
  StatusOr<DemoSummary> back = DemoSummaryFromJson(json, "summary.json");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(*back == s);
}

std::string SummaryErrorOf(const Json& json) {
  StatusOr<DemoSummary> read = DemoSummaryFromJson(json, "out/summary.json");
  EXPECT_FALSE(read.ok());
  return read.ok() ? std::string() : read.status().message();
}

TEST(DemoSummary, AWrongSchemaOrBadFieldIsAnErrorNamingThePath) {
  Json json = ExampleSummary().ToJson();
  json["schema"] = "vilc-summary/2";
  EXPECT_EQ(SummaryErrorOf(json),
            "out/summary.json: schema: expected \"vilc-summary/1\", got \"vilc-summary/2\"");
  json = ExampleSummary().ToJson();
  json.erase("wall_time_s");
  EXPECT_EQ(SummaryErrorOf(json), "out/summary.json: wall_time_s: missing");
  json = ExampleSummary().ToJson();
  json["trials"][1]["runs"][0]["ate_estimated"] = 3;
  EXPECT_THAT(SummaryErrorOf(json), ::testing::StartsWith("out/summary.json: trials[1].runs[0]: "));
  json = ExampleSummary().ToJson();
  json["trials"][1].erase("counts");
  EXPECT_EQ(SummaryErrorOf(json), "out/summary.json: trials[1].counts: missing");
  json = ExampleSummary().ToJson();
  json["static_baseline"][0]["ate_true"] = "none";
  EXPECT_EQ(SummaryErrorOf(json),
            "out/summary.json: static_baseline[0].ate_true: expected an object, got string");
  json = ExampleSummary().ToJson();
  json["drift"]["rigid"][0]["run"] = "one";
  EXPECT_EQ(SummaryErrorOf(json),
            "out/summary.json: drift.rigid[0].run: expected an integer, got \"one\"");
  json = ExampleSummary().ToJson();
  json["pending_trials"][0] = 7;
  EXPECT_EQ(SummaryErrorOf(json),
            "out/summary.json: pending_trials[0]: expected a string, got number");
}

DemoTrialRecord ExampleDemoTrialRecord() {
  return {{"learning_thesis_40", "learning", "thesis", 0.4, 35, true, false, "small.yaml"},
          12.5,
          ExampleTrial("thesis")};
}

TEST(DemoTrialRecord, ReadsBackWhatItWrites) {
  const DemoTrialRecord record = ExampleDemoTrialRecord();
  const Json json = record.ToJson();
  EXPECT_THAT(SummaryKeys(json), ElementsAre("schema", "trial", "compute_time_s", "summary"));
  EXPECT_EQ(json["trial"].dump(),
            R"({"name":"learning_thesis_40","kind":"learning","law":"thesis","speed":0.4,)"
            R"("max_runs":35,"learning":true,"static_mount":false,"camera":"small.yaml"})");
  EXPECT_EQ(json["schema"], "vilc-demo-trial/1");
  StatusOr<DemoTrialRecord> back = DemoTrialRecordFromJson(json, "t.json");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(*back == record);
  EXPECT_EQ(back->ToJson().dump(), json.dump());
}

// The identity reads without the summary: a record of another demo is
// recognised as such even when its summary is not one.
TEST(DemoTrialRecord, TheIdentityReadsWithoutTheSummary) {
  Json json = ExampleDemoTrialRecord().ToJson();
  json["summary"] = Json::object();
  StatusOr<DemoTrialIdentity> identity = DemoTrialIdentityFromJson(json, "t.json");
  ASSERT_TRUE(identity.ok()) << identity.status().ToString();
  EXPECT_TRUE(*identity == ExampleDemoTrialRecord().trial);
  StatusOr<DemoTrialRecord> record = DemoTrialRecordFromJson(json, "t.json");
  ASSERT_FALSE(record.ok());
  EXPECT_EQ(record.status().message(), "t.json: summary.name: missing");
}

TEST(DemoTrialRecord, AWrongSchemaOrBadFieldIsAnErrorNamingThePath) {
  Json json = ExampleDemoTrialRecord().ToJson();
  json["schema"] = "vilc-demo/1";
  StatusOr<DemoTrialRecord> schema = DemoTrialRecordFromJson(json, "t.json");
  ASSERT_FALSE(schema.ok());
  EXPECT_EQ(schema.status().message(),
            "t.json: schema: expected \"vilc-demo-trial/1\", got \"vilc-demo/1\"");
  json = ExampleDemoTrialRecord().ToJson();
  json["trial"]["learning"] = 1;
  StatusOr<DemoTrialIdentity> flag = DemoTrialIdentityFromJson(json, "t.json");
  ASSERT_FALSE(flag.ok());
  EXPECT_EQ(flag.status().message(), "t.json: trial.learning: expected a boolean, got number");
  json = ExampleDemoTrialRecord().ToJson();
  json.erase("compute_time_s");
  StatusOr<DemoTrialRecord> time = DemoTrialRecordFromJson(json, "t.json");
  ASSERT_FALSE(time.ok());
  EXPECT_EQ(time.status().message(), "t.json: compute_time_s: missing");
}

}  // namespace
}  // namespace vilc::report
