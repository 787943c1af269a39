#pragma once

// A session's cell from its configuration: what the learning loop knows of
// it (CellModel: nominal kinematics, hand-eye, camera model, the task) and
// the robot and camera drivers that `robot: {driver: ...}` and
// `camera: {driver: ...}` name (session/experiment_config.h).
//
// With a simulated driver the scenario is loaded (ScenarioOf) and the model
// is the scenario's nominal one: its rig and camera file, the thesis path
// unless `trajectory` is given. Without one, the model comes from the
// configuration's camera, rig and trajectory files.

#include <memory>

#include "vilc/camera/camera_model.h"
#include "vilc/drivers/driver.h"
#include "vilc/robot/rig.h"
#include "vilc/session/experiment_config.h"
#include "vilc/sim/scenario.h"

namespace vilc {

// What the loop knows of the cell.
struct CellModel {
  Rig rig;  // nominal kinematics and hand-eye
  CameraModel camera;
  std::vector<JointVector> task;  // the commanded waypoints of the task (u_1)
  // Camera and mount on the flange (kg), for the inertial force of thesis
  // Table 4.7; 0 = unknown.
  double payload_mass_kg = 0.0;
};

struct Cell {
  CellModel model;
  std::unique_ptr<RobotDriver> robot;
  std::unique_ptr<CameraDriver> camera;
  double speed = 1.0;  // the speed override of the runs, for the report
};

// The simulated cell of a configuration with a sim driver: its scenario with
// the configuration's camera, speed, static_mount and creep applied.
StatusOr<Scenario> ScenarioOf(const ExperimentConfig& config);

// The speed override the runs are made with: the scenario's (with a sim
// driver), else the configured one, else 1.
StatusOr<double> SpeedOf(const ExperimentConfig& config);

// The files a new session is made from load: a bad camera, rig, trajectory
// or scenario file is an error naming it.
Status CheckCellInputs(const ExperimentConfig& config);

// The model and the connected drivers.
StatusOr<Cell> OpenCell(const ExperimentConfig& config);

// The model alone, without a simulator or a connection (for a report): the
// nominal rig and camera and the payload's mass (the task is empty with a
// sim driver).
StatusOr<CellModel> ReadCellModel(const ExperimentConfig& config);

}  // namespace vilc
