#pragma once

// The simulated robot cell of a Scenario: commanded joint waypoints in, what
// a real run records out (one image per waypoint, the joint values the
// controller reports, timestamps), plus the true camera poses, which only
// metrics may read (docs/sim.md).
//
// Run 0 is the reference run (the scenario's `reference` truth); runs 1, 2,
// ... use the `runs` truth, the per-run gain change and the scene changes.
// Everything is a deterministic function of (scenario, commanded, run).

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vilc/camera/camera_model.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/robot_truth.h"
#include "vilc/sim/scenario.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/trajectory.h"

namespace vilc {

struct RunRequest {
  bool images = true;        // render the camera images
  bool truth_depth = false;  // also return the metric depth at each trigger instant
};

struct SimulatedRun {
  int run = 0;
  double duration = 0.0;                     // execution time of the trajectory, s
  std::vector<SimulatedWaypoint> waypoints;  // time, measured joints, true camera pose
  std::vector<cv::Mat> images;               // CV_8UC1, one per waypoint (if requested)
  std::vector<cv::Mat> depths;               // CV_32FC1 metres, 0 = nothing (if requested)
  double gain = 1.0;                         // the run's exposure x gain factor
  std::vector<int> blur_samples;             // sub-frames per image (1 = no blur)
  std::vector<std::string> warnings;         // "waypoint 3: ..."
};

class SimulatedCell {
 public:
  // Loads the scene, camera and rig of the scenario and builds the truth
  // models. With `render`, the renderer that Execute() needs for images is
  // created on first use (texture generation takes seconds), so invalid
  // commands fail fast.
  static StatusOr<std::unique_ptr<SimulatedCell>> Create(const Scenario& scenario,
                                                         bool render = true,
                                                         const RendererOptions& options = {});

  const Scenario& scenario() const { return scenario_; }
  const Rig& rig() const { return *rig_; }
  const CameraModel& camera() const { return camera_; }
  const Scene& scene() const { return scene_; }
  // The renderer, created on first use; fails when created without rendering.
  StatusOr<const Renderer*> GetRenderer() const;
  const RobotTruth& truth(int run) const { return run == 0 ? *reference_truth_ : *runs_truth_; }
  // The commanded waypoints of the thesis path (23, one arm branch).
  const std::vector<JointVector>& nominal_waypoints() const { return nominal_; }
  // The nominal camera pose at each nominal waypoint: FK(q) * flange_from_camera.
  std::vector<Pose> NominalCameraPoses() const;

  // The time-parameterized trajectory through `commanded`, which must hold at
  // least 2 finite waypoints of the robot's joint count inside the joint
  // limits (a real controller refuses anything else, and so does this one).
  StatusOr<JointTrajectory> Plan(const std::vector<JointVector>& commanded) const;

  // Executes run `run` >= 0. Fails (naming the waypoint) if the commanded
  // waypoints are invalid or a view cannot be rendered (camera inside an
  // object, nothing in view).
  StatusOr<SimulatedRun> Execute(const std::vector<JointVector>& commanded, int run,
                                 const RunRequest& request = {}) const;

  // The run's gain factor (1 for the reference run).
  double GainFor(int run) const;

 private:
  SimulatedCell() = default;
  Status RenderWaypoint(const Renderer& renderer, const JointTrajectory& trajectory, int run,
                        int index, const RunRequest& request, SimulatedRun* out) const;
  int BlurSamples(const Pose& start, const Pose& end, const cv::Mat& depth) const;

  Scenario scenario_;
  Scene scene_;
  CameraModel camera_;
  std::optional<Rig> rig_;
  std::optional<RobotTruth> reference_truth_;
  std::optional<RobotTruth> runs_truth_;
  std::vector<JointVector> nominal_;
  bool render_ = false;
  RendererOptions renderer_options_;
  mutable std::mutex renderer_mutex_;
  mutable std::unique_ptr<Renderer> renderer_;
  std::vector<ObjectMove> moves_;  // the scene changes of runs >= 1
};

// What the scenario does to the camera without learning, from the truth alone
// (no images), at the nominal commanded waypoints: the figures the presets are
// tuned to (docs/sim.md).
struct ScenarioErrors {
  TrajectoryError initial;  // run 1 against the reference run 0 (eqs. 2.39, 2.40)
  struct Point {
    int run = 0;
    double ate_position = 0.0;  // m
    double ate_rotation = 0.0;  // rad
  };
  std::vector<Point> drift;  // run j against run 1, j = 1..runs (thesis Fig. 4.9)
};
StatusOr<ScenarioErrors> MeasureScenarioErrors(const SimulatedCell& cell, int runs);

// Seed of the pixel noise of image `waypoint` of run `run` (a SplitMix64 hash).
uint64_t ImageNoiseSeed(uint64_t scenario_seed, int run, int waypoint);

}  // namespace vilc
