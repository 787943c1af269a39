#include "vilc/drivers/cell.h"

#include <optional>
#include <utility>

#include "vilc/camera/camera_io.h"
#include "vilc/drivers/abb_driver.h"
#include "vilc/drivers/aravis_camera.h"
#include "vilc/drivers/files_driver.h"
#include "vilc/drivers/ros_driver.h"
#include "vilc/drivers/sim_driver.h"
#include "vilc/drivers/ur_driver.h"

namespace vilc {
namespace {

// The model of a cell without a simulator: the configuration's files.
StatusOr<CellModel> FilesModel(const ExperimentConfig& config) {
  StatusOr<Rig> rig = LoadRig(config.rig);
  if (!rig.ok()) {
    return rig.status();
  }
  StatusOr<CameraModel> camera = ReadCameraModel(config.camera);
  if (!camera.ok()) {
    return camera.status();
  }
  StatusOr<JointTable> task = ReadJointTable(config.trajectory, rig->robot.num_joints());
  if (!task.ok()) {
    return task.status();
  }
  return CellModel{std::move(rig).value(), std::move(camera).value(), task->joints,
                   config.payload_mass};
}

// The payload on the flange: as configured, else the simulated camera's.
double SimPayloadMass(const ExperimentConfig& config, const Scenario& scenario) {
  return config.payload_mass > 0.0 ? config.payload_mass : scenario.runs.mount.camera_mass;
}

// The nominal model of a simulated cell, with the configured task if any.
StatusOr<CellModel> SimModel(const ExperimentConfig& config, const Scenario& scenario,
                             const SimulatedCell& cell) {
  CellModel model{cell.rig(), cell.camera(), cell.nominal_waypoints(),
                  SimPayloadMass(config, scenario)};
  if (!config.trajectory.empty()) {
    StatusOr<JointTable> task = ReadJointTable(config.trajectory, model.rig.robot.num_joints());
    if (!task.ok()) {
      return task.status();
    }
    model.task = task->joints;
  }
  return model;
}

StatusOr<std::unique_ptr<RobotDriver>> MakeRobotDriver(const DriverConfig& config,
                                                       const std::shared_ptr<SimulatedStage>& stage,
                                                       const CellModel& model, double speed) {
  if (config.driver == "abb") {
    StatusOr<AbbOptions> options = AbbOptionsFromSettings(config);
    if (!options.ok()) {
      return options.status();
    }
    StatusOr<std::unique_ptr<AbbRobotDriver>> abb =
        AbbRobotDriver::Create(std::move(options).value(), model, speed);
    if (!abb.ok()) {
      return abb.status();
    }
    return std::unique_ptr<RobotDriver>(std::move(abb).value());
  }
  if (config.driver == "ur") {
    StatusOr<UrRobotOptions> options = UrRobotOptionsFromSettings(config);
    if (!options.ok()) {
      return options.status();
    }
    return std::unique_ptr<RobotDriver>(
        std::make_unique<UrRobotDriver>(std::move(options).value(), model.rig.robot, speed));
  }
  if (config.driver == "ros") {
    StatusOr<RosRobotOptions> options = RosRobotOptionsFromSettings(config);
    if (!options.ok()) {
      return options.status();
    }
    StatusOr<std::unique_ptr<RosRobotDriver>> ros =
        RosRobotDriver::Create(std::move(options).value(), model.rig.robot, speed);
    if (!ros.ok()) {
      return ros.status();
    }
    return std::unique_ptr<RobotDriver>(std::move(ros).value());
  }
  if (config.driver == "sim") {
    return std::unique_ptr<RobotDriver>(std::make_unique<SimRobotDriver>(stage));
  }
  if (config.driver == "files") {
    return std::unique_ptr<RobotDriver>(std::make_unique<FilesRobotDriver>());
  }
  return InvalidArgument("robot driver '{}' is unknown ({})", config.driver, kRobotDrivers);
}

StatusOr<std::unique_ptr<CameraDriver>> MakeCameraDriver(
    const DriverConfig& config, const std::shared_ptr<SimulatedStage>& stage,
    const CameraModel& camera) {
  if (config.driver == "aravis") {
    StatusOr<AravisCameraOptions> options = AravisOptionsFromSettings(config);
    if (!options.ok()) {
      return options.status();
    }
    return std::unique_ptr<CameraDriver>(std::make_unique<AravisCameraDriver>(
        std::move(options).value(), camera.width, camera.height));
  }
  if (config.driver == "ros") {
    StatusOr<RosCameraOptions> options = RosCameraOptionsFromSettings(config);
    if (!options.ok()) {
      return options.status();
    }
    return std::unique_ptr<CameraDriver>(
        std::make_unique<RosCameraDriver>(std::move(options).value(), camera.width, camera.height));
  }
  if (config.driver == "sim") {
    return std::unique_ptr<CameraDriver>(std::make_unique<SimCameraDriver>(stage));
  }
  if (config.driver == "files") {
    return std::unique_ptr<CameraDriver>(std::make_unique<FilesCameraDriver>());
  }
  return InvalidArgument("camera driver '{}' is unknown ({})", config.driver, kCameraDrivers);
}

}  // namespace

StatusOr<Scenario> ScenarioOf(const ExperimentConfig& config) {
  StatusOr<Scenario> scenario = LoadScenarioByName(config.scenario);
  if (!scenario.ok()) {
    return scenario.status();
  }
  if (!config.camera.empty()) {
    scenario->camera_file = config.camera;
  }
  if (config.speed > 0.0) {
    scenario->timing.speed_override = config.speed;
  }
  if (config.static_mount) {
    // Thesis Table 4.5: the reference mount in every run, nothing moved.
    scenario->runs = scenario->reference;
    scenario->scene_changes.clear();
  }
  if (!config.creep) {
    // A repeatable disturbance: the flexible mount sags the same in every run.
    scenario->runs.mount.creep = 0.0;
  }
  return scenario;
}

StatusOr<double> SpeedOf(const ExperimentConfig& config) {
  if (!config.Simulated()) {
    return config.speed > 0.0 ? config.speed : 1.0;
  }
  StatusOr<Scenario> scenario = ScenarioOf(config);
  if (!scenario.ok()) {
    return scenario.status();
  }
  return scenario->timing.speed_override;
}

Status CheckCellInputs(const ExperimentConfig& config) {
  if (!config.Simulated()) {
    return FilesModel(config).status();
  }
  StatusOr<Scenario> scenario = ScenarioOf(config);
  if (!scenario.ok()) {
    return scenario.status();
  }
  if (StatusOr<CameraModel> camera = ReadCameraModel(scenario->camera_file); !camera.ok()) {
    return camera.status();
  }
  if (!config.trajectory.empty()) {
    return ReadJointTable(config.trajectory).status();
  }
  return Status::Ok();
}

StatusOr<Cell> OpenCell(const ExperimentConfig& config) {
  std::shared_ptr<SimulatedStage> stage;
  std::optional<CellModel> model;
  // A real cell: the configured speed override, if any, for the report.
  double speed = config.speed > 0.0 ? config.speed : 1.0;
  if (config.Simulated()) {
    StatusOr<Scenario> scenario = ScenarioOf(config);
    if (!scenario.ok()) {
      return scenario.status();
    }
    StatusOr<std::shared_ptr<SimulatedStage>> created = SimulatedStage::Create(*scenario);
    if (!created.ok()) {
      return created.status();
    }
    stage = std::move(created).value();
    StatusOr<CellModel> sim = SimModel(config, *scenario, stage->cell());
    if (!sim.ok()) {
      return sim.status();
    }
    model.emplace(std::move(sim).value());
    speed = scenario->timing.speed_override;
  } else {
    StatusOr<CellModel> files = FilesModel(config);
    if (!files.ok()) {
      return files.status();
    }
    model.emplace(std::move(files).value());
  }
  StatusOr<std::unique_ptr<RobotDriver>> robot =
      MakeRobotDriver(config.robot, stage, *model, speed);
  if (!robot.ok()) {
    return robot.status();
  }
  StatusOr<std::unique_ptr<CameraDriver>> camera =
      MakeCameraDriver(config.camera_driver, stage, model->camera);
  if (!camera.ok()) {
    return camera.status();
  }
  return Cell{std::move(*model), std::move(robot).value(), std::move(camera).value(), speed};
}

StatusOr<CellModel> ReadCellModel(const ExperimentConfig& config) {
  if (!config.Simulated()) {
    return FilesModel(config);
  }
  StatusOr<Scenario> scenario = ScenarioOf(config);
  if (!scenario.ok()) {
    return scenario.status();
  }
  StatusOr<Rig> rig = LoadRig(scenario->rig_file);
  StatusOr<CameraModel> camera = ReadCameraModel(scenario->camera_file);
  for (const Status& s : {rig.status(), camera.status()}) {
    if (!s.ok()) {
      return s;
    }
  }
  return CellModel{std::move(rig).value(), *camera, {}, SimPayloadMass(config, *scenario)};
}

}  // namespace vilc
