#include "vilc/sim/run_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "vilc/geometry/pose_io.h"
#include "vilc/robot/joint_table.h"
#include "vilc/sim/sim_testing.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

TEST(RunFiles, ScenarioOverrides) {
  const Scenario thesis = ResolveScenario({}).value();
  EXPECT_EQ(thesis.name, "thesis");
  const Scenario changed =
      ResolveScenario({.scenario = "thesis", .camera = "other.yaml", .speed = 0.5}).value();
  EXPECT_EQ(changed.camera_file, "other.yaml");
  EXPECT_DOUBLE_EQ(changed.timing.speed_override, 0.5);
  EXPECT_EQ(changed.seed, thesis.seed);
  EXPECT_THAT(
      ResolveScenario({.scenario = "thesis", .camera = "", .speed = 3.0}).status().message(),
      HasSubstr("--speed: "));
  EXPECT_FALSE(ResolveScenario({.scenario = "no-such-scenario", .camera = "", .speed = 0.0}).ok());
}

// A run without images: the directory holds the measured joints with their
// times, the commands and the true camera poses of the simulation.
TEST(RunFiles, WritesTheRunDirectory) {
  const testing::TempDir dir;
  const std::string camera = dir.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  SimRunRequest request{.scenario = {.scenario = "thesis", .camera = camera, .speed = 0.0},
                        .commanded = "",
                        .run = 2,
                        .out = dir / "run2",
                        .truth_depth = false};
  StatusOr<SimRunSetup> setup = PrepareSimRun(request);
  ASSERT_TRUE(setup.ok()) << setup.status().ToString();
  EXPECT_EQ(setup->commanded, setup->cell->nominal_waypoints());
  const SimulatedRun run = setup->cell->Execute(setup->commanded, 2, {.images = false}).value();
  ASSERT_TRUE(WriteRunDirectory(*setup, run).ok());
  const JointTable joints = ReadJointTable(dir / "run2/joints.csv").value();
  ASSERT_EQ(joints.joints.size(), run.waypoints.size());
  EXPECT_LT((joints.joints[5] - run.waypoints[5].measured_joints).norm(), 1e-12);
  EXPECT_NEAR(joints.times[5], run.waypoints[5].time, 1e-9);
  EXPECT_EQ(ReadJointTable(dir / "run2/commanded.csv").value().joints.size(),
            setup->commanded.size());
  const std::vector<StampedPose> truth =
      ReadTumTrajectory(dir / "run2/truth/camera_poses.tum").value();
  EXPECT_LT(Distance(truth[7].pose, run.waypoints[7].world_from_camera).position, 1e-9);
  EXPECT_TRUE(std::filesystem::is_directory(dir / "run2/images"));
  EXPECT_FALSE(std::filesystem::exists(dir / "run2/truth/depth"));
  const YAML::Node yaml = YAML::LoadFile(dir / "run2/run.yaml");
  EXPECT_EQ(yaml["run"].as<int>(), 2);
  EXPECT_EQ(yaml["waypoints"].as<size_t>(), setup->commanded.size());
  EXPECT_DOUBLE_EQ(yaml["duration_s"].as<double>(), run.duration);
  const StatusOr<std::string> line = SimulatedRunJson(*setup, run);
  ASSERT_TRUE(line.ok()) << line.status().ToString();
  const nlohmann::json json = nlohmann::json::parse(*line);
  EXPECT_EQ(json["out"], dir / "run2");
  EXPECT_EQ(json["waypoints"], run.waypoints.size());
  EXPECT_THAT(SimulatedRunText(*setup, run), HasSubstr("run 2 of scenario 'thesis': "));
  // The directory exists now: a second run there is refused before any work.
  EXPECT_THAT(PrepareSimRun(request).status().message(), HasSubstr("already exists"));
}

// JSON has no NaN: a run whose figures are not numbers is an error naming
// the field, never null.
TEST(RunFiles, ARunJsonWithANonFiniteFigureIsAnError) {
  const testing::TempDir dir;
  const std::string camera = dir.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  StatusOr<SimRunSetup> setup =
      PrepareSimRun({.scenario = {.scenario = "thesis", .camera = camera, .speed = 0.0},
                     .commanded = "",
                     .run = 1,
                     .out = dir / "run1",
                     .truth_depth = false});
  ASSERT_TRUE(setup.ok()) << setup.status().ToString();
  SimulatedRun run;
  run.run = 1;
  run.duration = 2.5;
  ASSERT_TRUE(SimulatedRunJson(*setup, run).ok());
  run.gain = std::numeric_limits<double>::infinity();
  const StatusOr<std::string> json = SimulatedRunJson(*setup, run);
  EXPECT_EQ(json.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(json.status().message(),
            "the run: gain is not a finite number: the result is not usable");
}

TEST(RunFiles, RejectsCommandsOfTheWrongWidth) {
  const testing::TempDir dir;
  SimRunRequest request;
  request.commanded = dir.Write("bad.csv", "waypoint,q1\n0,1\n");
  request.out = dir / "run";
  EXPECT_FALSE(PrepareSimRun(request).ok());
}

TEST(RunFiles, ScenarioErrorsAsJsonAndText) {
  Scenario scenario;
  scenario.name = "cell";
  scenario.timing.speed_override = 0.4;
  ScenarioErrors errors;
  errors.initial.ate_position = 0.25;
  errors.initial.ate_rotation = 0.3;
  errors.drift = {{1, 0.0, 0.0}, {2, 0.001, 0.002}};
  EXPECT_EQ(
      ScenarioErrorsJson(scenario, errors).value(),
      R"({"scenario":"cell","speed":0.4,"initial_ate":{"position_m":0.25,"rotation_rad":0.3},)"
      R"("drift_end":{"position_m":0.001,"rotation_rad":0.002},"drift":[{"run":1,"ate":)"
      R"({"position_m":0.0,"rotation_rad":0.0}},{"run":2,"ate":{"position_m":0.001,)"
      R"("rotation_rad":0.002}}]})");
  EXPECT_EQ(ScenarioErrorsText(scenario, errors),
            "scenario 'cell' at 40 % speed\n"
            "initial ATE (run 1 vs reference): 0.2500 m / 0.3000 rad\n"
            "drift without learning (run 2 vs run 1): 0.0010 m / 0.0020 rad\n");
  errors.drift[0].ate_rotation = std::nan("");
  const StatusOr<std::string> nan = ScenarioErrorsJson(scenario, errors);
  EXPECT_EQ(nan.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(nan.status().message(),
            "the scenario's errors: drift[0].ate.rotation_rad is not a finite number: the result "
            "is not usable");
}

}  // namespace
}  // namespace vilc
