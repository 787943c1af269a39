#pragma once

// The configuration of one learning experiment (`vilc run --config FILE`),
// stored resolved in SESSION/session.yaml (docs/session.md):
//
//   robot: {driver: sim}         # sim (the simulated cell) | files (a real cell, file exchange)
//                                # | abb | ur (a controller: drivers/abb_driver.h, ur_driver.h)
//   camera: {driver: sim, file: cam.yaml}  # the camera driver and the camera model file;
//                                # aravis: a GenICam camera, {driver: aravis, device: ID,
//                                #   trigger: software|hardware|free, ...}
//                                (drivers/aravis_camera.h) # `camera: cam.yaml` gives the file
//                                alone (driver as the robot's)
//   driver: sim                  # older form: the same driver for robot and camera
//   scenario: thesis             # sim: preset name or scenario file
//                                # camera file: sim: overrides the scenario's; files: required
//   rig: rig.yaml                # files: robot and hand-eye (sim: the scenario's)
//   trajectory: commanded.csv    # the task's waypoints (files: required; sim: the thesis path)
//   speed: 0.4                   # sim: speed override in (0, 1]; 0 = the scenario's
//   payload_mass: 0.5            # kg, camera and mount on the flange, for the inertia of
//                                #   thesis Table 4.7; 0 = unknown (sim: the scenario's camera)
//   static_mount: false          # sim: later runs keep the reference mount (thesis Table 4.5)
//   creep: true                  # sim: false: the flexible mount does not creep (same sag
//                                #   every run)
//   learning: true               # false: every run repeats the first command (thesis Fig. 4.9)
//   law: thesis                  # thesis | norm-optimal | adaptive | predictive
//   error_model: flange          # thesis (M37-M40) | flange (ilc/joint_error.h)
//   gains: {kp: 0.2, kd: 0.002, alpha: 0.75}           # thesis law (Table 4.4)
//   norm_optimal: {change_weight: 0.25, correction_weight: 0.0}
//   predictive: {rate_noise_std: 2.0e-4, measurement_std: 5.0e-4, initial_rate_std: 0.005}  # rad
//   drift_prediction: {gain: 0.0, run_smoothing: 0.5, waypoint_sigma: 2.0}  # off
//   q_filter: {sigma: 1.0, radius: 0}                  # off unless given (M50, waypoints)
//   safety: {max_step: 0.05, limit_margin: 0.01}       # rad per run; rad
//   stop: {position_ate: 0.003, rotation_ate: 0.004, max_runs: 100}
//   map: {method: strong, max_features: 0, double_image: true}  # SIFT of map and odometry
//   odometry: {residuals: ml, pixel_sigma: 1.0}
//
// Every key is optional except where the driver needs it; unknown keys and
// out-of-range values are errors naming the key.
//
// A session keeps its own copies of the camera, rig and trajectory files
// (session/session_inputs.h): its session.yaml names them relative to the
// session directory, and `copied_from` says where they came from.

#include <map>
#include <string>

#include "vilc/ilc/controller.h"
#include "vilc/ilc/drift_prediction.h"
#include "vilc/ilc/joint_error.h"
#include "vilc/mapping/triangulation.h"
#include "vilc/odometry/pose_solver.h"
#include "vilc/util/status.h"

namespace vilc {

// The files an experiment reads besides the scenario (empty: not given).
struct ExperimentInputs {
  std::string camera;
  std::string rig;
  std::string trajectory;

  bool empty() const { return camera.empty() && rig.empty() && trajectory.empty(); }
};

// A driver of the cell (drivers/driver.h) and its settings, e.g.
// `robot: {driver: abb, host: 192.168.125.1}`: the driver's name and its
// other keys as given; each driver reads and checks its own settings.
struct DriverConfig {
  std::string driver = "sim";
  std::map<std::string, std::string> settings;

  bool operator==(const DriverConfig&) const = default;
};

// The drivers this version knows.
inline constexpr const char* kRobotDrivers = "sim | files | abb | ur | ros";
inline constexpr const char* kCameraDrivers = "sim | files | aravis | ros";

struct ExperimentConfig {
  DriverConfig robot;
  DriverConfig camera_driver;
  std::string scenario = "thesis";
  std::string camera;
  std::string rig;
  std::string trajectory;
  // In a session: the files that camera, rig and trajectory were copied from.
  ExperimentInputs copied_from;
  double speed = 0.0;
  double payload_mass = 0.0;  // kg; 0 = unknown
  bool static_mount = false;
  bool creep = true;
  bool learning = true;
  IlcOptions ilc;
  // Off (gain 0) unless given; feeds the law the deviation expected in the next run.
  DriftPredictionOptions drift_prediction;
  JointErrorModel error_model = JointErrorModel::kFlange;
  StopCriteria stop;
  TriangulationMethod map_method = TriangulationMethod::kStrong;
  int max_features = 0;
  // SiftOptions::double_image for the map and the odometry alike.
  bool sift_double_image = true;
  ResidualForm residuals = ResidualForm::kMl;
  double pixel_sigma = 1.0;

  // A simulated driver takes part: the scenario is loaded.
  bool Simulated() const { return robot.driver == "sim" || camera_driver.driver == "sim"; }
  // "sim", or "ROBOT+CAMERA" when the two drivers differ.
  std::string DriverLabel() const;

  // Ranges and names (the ILC options and stop criteria validate themselves).
  Status Validate() const;
};

// The law as summaries name it: "none" without learning, and the law with
// "+drift-prediction" when the drift prediction is on.
std::string LawLabel(const ExperimentConfig& config);

// `source` names the text in errors. Relative file paths are resolved
// against `base_dir` (the directory of the file); preset names stay names.
StatusOr<ExperimentConfig> ParseExperimentConfig(const std::string& text, const std::string& source,
                                                 const std::string& base_dir);
StatusOr<ExperimentConfig> LoadExperimentConfig(const std::string& path);

// The configuration as it was given to the session: camera, rig and
// trajectory are the files they were copied from (the identity when nothing
// was copied).
ExperimentConfig ConfigAsGiven(const ExperimentConfig& config);

// The YAML that ParseExperimentConfig reads back to the same configuration
// (17 significant digits), without the session id.
std::string FormatExperimentConfig(const ExperimentConfig& config);

}  // namespace vilc
