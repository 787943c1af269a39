#pragma once

// A simulation scenario: which cell, which robot truth for the reference run
// and for the later runs, which sensor effects, and how the waypoints are
// timed. Scenario files live in configs/scenarios/ (docs/sim.md documents the
// shipped `thesis` and `cobot` presets and what each parameter was tuned to):
//
//   name: thesis
//   scene: ../scenes/thesis_cell.yaml      # paths relative to this file
//   camera: ../cameras/photonfocus.yaml
//   rig: ../rigs/irb120_photonfocus.yaml
//   seed: 1
//   trajectory: {speed: 0.4, profile: fly-by}   # or stop-and-go, stop-and-go-trapezoidal
//   sensor: {noise_sigma: 2.0, gain_sigma: 0.03, exposure_time: 0.002, blur_samples: 0}
//   reference:                             # run 0 (RobotTruthOptions)
//     dh: {joint_offset: [6], a: [6], d: [6]}
//     joint_elasticity: {stiffness: [6], link_masses: [6]}
//     mount: {offset: {translation: [3], rotation_vector: [3]}, camera_mass: 0.5, lever: 0.05,
//             linear_stiffness: 850, rotational_stiffness: 1.4, creep: 0.2,
//             creep_time_constant: 10, dynamic: true}
//     trigger: {latency: 0.002, jitter: 0.0005}
//     encoder_noise: 1e-5
//   runs: {...}                            # runs 1, 2, ...: the same keys
//   scene_changes:                         # applied in runs 1, 2, ...
//     - {object: crate_a, translation: [0.02, 0, 0], rotation_vector: [0, 0, 0.1]}
//
// Every key is optional except the file paths; unknown keys are errors.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/sim/robot_truth.h"
#include "vilc/sim/trajectory.h"
#include "vilc/util/status.h"

namespace vilc {

struct SensorEffects {
  double noise_sigma = 0.0;  // Gaussian pixel noise, grey levels
  // Exposure/gain change between runs: run j >= 1 has gain 1 + gain_sigma * N(0, 1)
  // (the reference run has gain 1), clamped to [0.25, 4].
  double gain_sigma = 0.0;
  // Motion blur: the image integrates the scene over [t - T/2, t + T/2]
  // around the trigger instant t (0 = no blur).
  double exposure_time = 0.0;  // s
  // Sub-frames averaged for the blur; 0 = enough for 0.5 px steps of image motion.
  int blur_samples = 0;

  Status Validate() const;
};

struct SceneChange {
  std::string object;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();      // m, world frame
  Eigen::Vector3d rotation_vector = Eigen::Vector3d::Zero();  // rad, about the object's origin
  // A named object and a finite motion (the scene is checked by SimulatedCell).
  Status Validate() const;
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source;  // the file it was read from
  std::string scene_file;
  std::string camera_file;
  std::string rig_file;
  uint64_t seed = 1;
  TimingOptions timing;
  RobotTruthOptions reference;  // run 0
  RobotTruthOptions runs;       // runs >= 1
  SensorEffects sensor;
  std::vector<SceneChange> scene_changes;  // runs >= 1

  const RobotTruthOptions& TruthFor(int run) const { return run == 0 ? reference : runs; }
  // Every part but the files, a bad field named with its path
  // ("runs.mount: ...", "scene_changes[1]: ...").
  Status Validate() const;
};

// `source` names the text in errors; `base_dir` resolves the file paths.
StatusOr<Scenario> ParseScenario(const std::string& text, const std::string& source,
                                 const std::string& base_dir);
StatusOr<Scenario> LoadScenario(const std::string& path);

// A shipped scenario preset by name (configs/scenarios/NAME.yaml: thesis,
// cobot) or a scenario file.
StatusOr<Scenario> LoadScenarioByName(const std::string& name_or_path);

// Profile names in scenario files: "fly-by", "stop-and-go", "stop-and-go-trapezoidal".
StatusOr<TimingProfile> ParseTimingProfile(const std::string& name);
const char* TimingProfileName(TimingProfile profile);

}  // namespace vilc
