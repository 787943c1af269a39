#include "vilc/sim/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "vilc/robot/options_testing.h"
#include "vilc/sim/sim_testing.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

using testing::kConfigs;

StatusOr<Scenario> Parse(const std::string& body) {
  const std::string header =
      "scene: scenes/thesis_cell.yaml\ncamera: cameras/photonfocus.yaml\n"
      "rig: rigs/irb120_photonfocus.yaml\n";
  return ParseScenario(header + body, "test.yaml", kConfigs);
}

TEST(Scenario, ShippedPresetsLoad) {
  for (const char* name : {"thesis", "cobot"}) {
    StatusOr<Scenario> scenario = LoadScenario(kConfigs + "/scenarios/" + name + ".yaml");
    ASSERT_TRUE(scenario.ok()) << scenario.status().ToString();
    EXPECT_EQ(scenario->name, name);
    EXPECT_DOUBLE_EQ(scenario->timing.speed_override, 0.4);
    EXPECT_EQ(scenario->runs.dh.joint_offset.size(), 6);
    EXPECT_GT(scenario->runs.mount.camera_mass, 0.0);
    EXPECT_TRUE(scenario->runs.mount.dynamic);
  }
}

TEST(Scenario, ParsesEveryKey) {
  StatusOr<Scenario> scenario = Parse(R"(
name: t
seed: 9
trajectory: {speed: 0.2, profile: stop-and-go-trapezoidal}
sensor: {noise_sigma: 1.5, gain_sigma: 0.1, exposure_time: 0.004, blur_samples: 5}
reference:
  dh: {joint_offset: [0, 0, 0, 0, 0, 0.001]}
  trigger: {latency: 0.003, jitter: 0.001}
  encoder_noise: 1e-5
runs:
  joint_elasticity: {stiffness: [1, 2, 3, 4, 5, 6], link_masses: [1, 1, 1, 1, 1, 1]}
  mount:
    offset: {translation: [0, 0, 0.01], rotation_vector: [0, 0.1, 0]}
    camera_mass: 0.4
    lever: 0.07
    linear_stiffness: 900
    rotational_stiffness: 2
    creep: 0.3
    creep_time_constant: 5
    dynamic: true
scene_changes:
  - {object: crate_a, translation: [0, 0.1, 0], rotation_vector: [0, 0, 0.3]}
)");
  ASSERT_TRUE(scenario.ok()) << scenario.status().ToString();
  EXPECT_EQ(scenario->seed, 9U);
  EXPECT_EQ(scenario->reference.seed, 9U);
  EXPECT_EQ(scenario->timing.profile, TimingProfile::kTrapezoidalStopAndGo);
  EXPECT_DOUBLE_EQ(scenario->timing.speed_override, 0.2);
  EXPECT_DOUBLE_EQ(scenario->sensor.gain_sigma, 0.1);
  EXPECT_EQ(scenario->sensor.blur_samples, 5);
  EXPECT_DOUBLE_EQ(scenario->reference.dh.joint_offset[5], 0.001);
  EXPECT_DOUBLE_EQ(scenario->reference.trigger_latency, 0.003);
  EXPECT_DOUBLE_EQ(scenario->runs.joint_stiffness[2], 3.0);
  EXPECT_DOUBLE_EQ(scenario->runs.mount.offset.translation().z(), 0.01);
  EXPECT_DOUBLE_EQ(scenario->runs.mount.creep_time_constant, 5.0);
  EXPECT_EQ(scenario->reference.mount.camera_mass, 0.0);  // defaults where not given
  ASSERT_EQ(scenario->scene_changes.size(), 1U);
  EXPECT_EQ(scenario->scene_changes[0].object, "crate_a");
  EXPECT_DOUBLE_EQ(scenario->scene_changes[0].rotation_vector.z(), 0.3);
}

TEST(Scenario, UnknownKeysAndBadValuesAreErrors) {
  const struct {
    const char* body;
    const char* message;
  } cases[] = {
      {"colour: red\n", "scenario: unknown key 'colour'"},
      {"runs: {mount: {stifness: 3}}\n", "runs.mount: unknown key 'stifness'"},
      {"reference: {dh: {theta: [0]}}\n", "reference.dh: unknown key 'theta'"},
      {"sensor: {noise: 1}\n", "sensor: unknown key 'noise'"},
      {"sensor: {blur_samples: 2.5}\n", "blur_samples must be an integer"},
      {"sensor: {noise_sigma: -1}\n", "noise_sigma >= 0"},
      {"trajectory: {profile: zigzag}\n", "unknown profile 'zigzag'"},
      {"trajectory: {speed: 1.5}\n", "trajectory:"},
      {"runs: {mount: {lever: abc}}\n", "runs.mount.lever must be a finite number"},
      {"runs: {mount: 3}\n", "runs.mount must be a map"},
      {"scene_changes: [{translation: [0, 0, 0]}]\n", "missing 'object'"},
      {"runs: {dh: {a: [0, 0, nan]}}\n", "not a finite number"},
  };
  for (const auto& c : cases) {
    StatusOr<Scenario> scenario = Parse(c.body);
    ASSERT_FALSE(scenario.ok()) << c.body;
    EXPECT_THAT(scenario.status().message(), HasSubstr(c.message)) << c.body;
    EXPECT_THAT(scenario.status().message(), HasSubstr("test.yaml")) << c.body;
  }
  StatusOr<Scenario> missing = ParseScenario("scene: nowhere.yaml\n", "x.yaml", kConfigs);
  EXPECT_THAT(missing.status().message(), HasSubstr("does not exist"));
}

// Acceptance 4 of the simulator: the `thesis` preset's camera error without
// learning, from the truth model alone, is that of the thesis (0.25 m /
// 0.3 rad initially, Fig. 4.9's drift to 0.07 m / 0.1 rad over 200 runs).
TEST(Scenario, ThesisPresetReproducesTheThesisErrors) {
  StatusOr<Scenario> scenario = LoadScenario(kConfigs + "/scenarios/thesis.yaml");
  ASSERT_TRUE(scenario.ok());
  StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(*scenario, false);
  ASSERT_TRUE(cell.ok()) << cell.status().ToString();
  StatusOr<ScenarioErrors> errors = MeasureScenarioErrors(**cell, 200);
  ASSERT_TRUE(errors.ok());
  std::printf("[ thesis ] initial %.4f m / %.4f rad, drift at run 200 %.4f m / %.4f rad\n",
              errors->initial.ate_position, errors->initial.ate_rotation,
              errors->drift.back().ate_position, errors->drift.back().ate_rotation);
  EXPECT_NEAR(errors->initial.ate_position, 0.25, 0.2 * 0.25);
  EXPECT_NEAR(errors->initial.ate_rotation, 0.30, 0.2 * 0.30);
  EXPECT_NEAR(errors->drift.back().ate_position, 0.07, 0.3 * 0.07);
  EXPECT_NEAR(errors->drift.back().ate_rotation, 0.10, 0.3 * 0.10);
  // The drift starts near zero and grows monotonically (logarithmic creep).
  EXPECT_LT(errors->drift.front().ate_rotation, 1e-3);
  for (size_t j = 10; j < errors->drift.size(); j += 10) {
    EXPECT_GT(errors->drift[j].ate_rotation, errors->drift[j - 10].ate_rotation);
  }
}

TEST(Scenario, CobotPresetDeviatesByMillimetres) {
  StatusOr<Scenario> scenario = LoadScenario(kConfigs + "/scenarios/cobot.yaml");
  ASSERT_TRUE(scenario.ok());
  StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(*scenario, false);
  ASSERT_TRUE(cell.ok()) << cell.status().ToString();
  StatusOr<ScenarioErrors> errors = MeasureScenarioErrors(**cell, 20);
  ASSERT_TRUE(errors.ok());
  EXPECT_GT(errors->initial.ate_position, 1e-3);
  EXPECT_LT(errors->initial.ate_position, 10e-3);
  EXPECT_GT(errors->initial.ate_rotation, 1e-3);
  EXPECT_LT(errors->initial.ate_rotation, 10e-3);
}

TEST(SensorEffects, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<SensorEffects>({
      {[](auto& o) { o.noise_sigma = -2.0; }, "need noise_sigma >= 0, got -2"},
      {[](auto& o) { o.gain_sigma = 1.5; }, "need gain_sigma in [0, 1], got 1.5"},
      {[](auto& o) { o.exposure_time = -0.002; }, "need exposure_time in [0, 1] s, got -0.002"},
      {[](auto& o) { o.blur_samples = -1; }, "need blur_samples >= 0, got -1"},
  });
}

TEST(SceneChange, ValidateNamesTheBadField) {
  SceneChange valid;
  valid.object = "crate_a";
  testing::ExpectValidateMessages<SceneChange>(
      {
          {[](auto& c) { c.object.clear(); }, "object must name a scene object"},
          {[](auto& c) { c.rotation_vector.z() = NAN; },
           "translation and rotation_vector of 'crate_a' must be finite"},
      },
      valid);
}

// A bad field is named with its path; parsing and SimulatedCell::Create
// check it too.
TEST(Scenario, ValidateNamesThePathOfTheBadField) {
  testing::ExpectValidateMessages<Scenario>({
      {[](auto& s) { s.timing.speed_override = 2.0; },
       "timing: speed_override 2 must be in (0, 1]"},
      {[](auto& s) { s.sensor.gain_sigma = -0.1; }, "sensor: need gain_sigma in [0, 1], got -0.1"},
      {[](auto& s) { s.reference.dh.d = Eigen::Vector2d(0.0, NAN); },
       "reference.dh: d must be finite"},
      {[](auto& s) { s.runs.mount.linear_stiffness = 0.0; },
       "runs.mount: linear_stiffness must be > 0, got 0"},
      {[](auto& s) { s.runs.encoder_noise = -1e-5; },
       "runs.encoder_noise must be >= 0, got -1e-05"},
      {[](auto& s) { s.scene_changes.resize(2); },
       "scene_changes[0]: object must name a scene object"},
  });
  EXPECT_EQ(Parse("runs: {mount: {creep: -1}}\n").status().message(),
            "test.yaml: runs.mount: creep must be >= 0, got -1");
  StatusOr<Scenario> cobot = LoadScenarioByName("cobot");
  ASSERT_TRUE(cobot.ok()) << cobot.status().ToString();
  cobot->reference.trigger_jitter = -1.0;
  EXPECT_EQ(SimulatedCell::Create(*cobot, false).status().message(),
            "reference.trigger_jitter must be >= 0, got -1");
}

}  // namespace
}  // namespace vilc
