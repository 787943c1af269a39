#include "vilc/sim/run_files.h"

#include <utility>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "vilc/geometry/pose_io.h"
#include "vilc/robot/joint_table.h"
#include "vilc/sim/render_files.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

using Json = nlohmann::ordered_json;

std::string ImageName(size_t index) { return fmt::format("{:04d}.png", index); }

Json AteJson(double position, double rotation) {
  return {{"position_m", position}, {"rotation_rad", rotation}};
}

Status MakeRunSubdirectories(const StagedDirectory& staged, const SimulatedRun& run) {
  for (const char* sub : {"images", "truth", "truth/depth"}) {
    if (std::string(sub) == "truth/depth" && run.depths.empty()) {
      continue;
    }
    if (Status s = staged.MakeSubdirectory(sub); !s.ok()) {
      return s;
    }
  }
  return {};
}

// The images (and truth depths) of every waypoint.
Status WriteRunImages(const std::string& dir, const SimulatedRun& run) {
  for (size_t i = 0; i < run.waypoints.size(); ++i) {
    if (!run.images.empty()) {
      if (Status s = WritePng(dir + "/images/" + ImageName(i), run.images[i]); !s.ok()) {
        return s;
      }
    }
    if (!run.depths.empty()) {
      if (Status s =
              WritePng(dir + "/truth/depth/" + ImageName(i), DepthMillimetres(run.depths[i]));
          !s.ok()) {
        return s;
      }
    }
  }
  return {};
}

}  // namespace

StatusOr<Scenario> ResolveScenario(const ScenarioChoice& choice) {
  StatusOr<Scenario> scenario = LoadScenarioByName(choice.scenario);
  if (!scenario.ok()) {
    return scenario.status();
  }
  Scenario result = std::move(scenario).value();
  if (!choice.camera.empty()) {
    result.camera_file = choice.camera;
  }
  if (choice.speed != 0.0) {
    result.timing.speed_override = choice.speed;
    if (Status s = result.timing.Validate(); !s.ok()) {
      return InvalidArgument("--speed: {}", s.message());
    }
  }
  return result;
}

StatusOr<std::unique_ptr<SimulatedCell>> CreateCell(const ScenarioChoice& choice, bool render) {
  StatusOr<Scenario> scenario = ResolveScenario(choice);
  if (!scenario.ok()) {
    return scenario.status();
  }
  return SimulatedCell::Create(*scenario, render);
}

StatusOr<size_t> WriteNominalPath(const ScenarioChoice& choice, const std::string& out) {
  StatusOr<std::unique_ptr<SimulatedCell>> cell = CreateCell(choice, false);
  if (!cell.ok()) {
    return cell.status();
  }
  const std::vector<JointVector>& waypoints = (*cell)->nominal_waypoints();
  if (Status s = WriteJointTable(out, JointTable{waypoints, {}}); !s.ok()) {
    return s;
  }
  return waypoints.size();
}

StatusOr<SimRunSetup> PrepareSimRun(const SimRunRequest& request) {
  StatusOr<StagedDirectory> staged = StagedDirectory::Create(request.out);
  if (!staged.ok()) {
    return staged.status();
  }
  StatusOr<std::unique_ptr<SimulatedCell>> cell = CreateCell(request.scenario, true);
  if (!cell.ok()) {
    return cell.status();
  }
  std::vector<JointVector> commanded = (*cell)->nominal_waypoints();
  if (!request.commanded.empty()) {
    StatusOr<JointTable> table =
        ReadJointTable(request.commanded, (*cell)->rig().robot.num_joints());
    if (!table.ok()) {
      return table.status();
    }
    commanded = table->joints;
  }
  return SimRunSetup{std::move(staged).value(), std::move(cell).value(), std::move(commanded)};
}

std::string RunYaml(const Scenario& scenario, const SimulatedRun& run, size_t commanded) {
  YAML::Emitter yaml;
  yaml << YAML::BeginMap;
  yaml << YAML::Key << "scenario" << YAML::Value << scenario.name;
  yaml << YAML::Key << "scenario_file" << YAML::Value << scenario.source;
  yaml << YAML::Key << "seed" << YAML::Value << scenario.seed;
  yaml << YAML::Key << "run" << YAML::Value << run.run;
  yaml << YAML::Key << "waypoints" << YAML::Value << commanded;
  yaml << YAML::Key << "speed" << YAML::Value << scenario.timing.speed_override;
  yaml << YAML::Key << "profile" << YAML::Value << TimingProfileName(scenario.timing.profile);
  yaml << YAML::Key << "duration_s" << YAML::Value << run.duration;
  yaml << YAML::Key << "gain" << YAML::Value << run.gain;
  yaml << YAML::Key << "blur_samples" << YAML::Value << YAML::Flow << run.blur_samples;
  yaml << YAML::Key << "warnings" << YAML::Value << run.warnings;
  yaml << YAML::EndMap;
  return std::string(yaml.c_str()) + "\n";
}

Status WriteRunDirectory(SimRunSetup& setup, const SimulatedRun& run) {
  const std::string dir = setup.staged.path();
  if (Status s = MakeRunSubdirectories(setup.staged, run); !s.ok()) {
    return s;
  }
  JointTable measured;
  std::vector<StampedPose> truth;
  for (const SimulatedWaypoint& w : run.waypoints) {
    measured.joints.push_back(w.measured_joints);
    measured.times.push_back(w.time);
    truth.push_back({w.time, w.world_from_camera});
  }
  if (Status s = WriteRunImages(dir, run); !s.ok()) {
    return s;
  }
  const Scenario& scenario = setup.cell->scenario();
  for (const Status& s :
       {WriteJointTable(dir + "/joints.csv", measured),
        WriteJointTable(dir + "/commanded.csv", JointTable{setup.commanded, {}}),
        WriteTumTrajectory(dir + "/truth/camera_poses.tum", truth),
        WriteFileAtomic(dir + "/run.yaml", RunYaml(scenario, run, setup.commanded.size()))}) {
    if (!s.ok()) {
      return s;
    }
  }
  return setup.staged.Commit();
}

StatusOr<std::string> SimulatedRunJson(const SimRunSetup& setup, const SimulatedRun& run) {
  const Json json = {{"out", setup.staged.target()},
                     {"scenario", setup.cell->scenario().name},
                     {"run", run.run},
                     {"waypoints", run.waypoints.size()},
                     {"duration_s", run.duration},
                     {"gain", run.gain}};
  return DumpFinite(json, "the run");
}

std::string SimulatedRunText(const SimRunSetup& setup, const SimulatedRun& run) {
  return fmt::format("run {} of scenario '{}': {} waypoints in {:.2f} s, written to {}\n", run.run,
                     setup.cell->scenario().name, run.waypoints.size(), run.duration,
                     setup.staged.target());
}

StatusOr<std::string> ScenarioErrorsJson(const Scenario& scenario, const ScenarioErrors& errors) {
  Json drift = Json::array();
  for (const ScenarioErrors::Point& p : errors.drift) {
    drift.push_back({{"run", p.run}, {"ate", AteJson(p.ate_position, p.ate_rotation)}});
  }
  const ScenarioErrors::Point& last = errors.drift.back();
  const Json json = {
      {"scenario", scenario.name},
      {"speed", scenario.timing.speed_override},
      {"initial_ate", AteJson(errors.initial.ate_position, errors.initial.ate_rotation)},
      {"drift_end", AteJson(last.ate_position, last.ate_rotation)},
      {"drift", drift}};
  return DumpFinite(json, "the scenario's errors");
}

std::string ScenarioErrorsText(const Scenario& scenario, const ScenarioErrors& errors) {
  const ScenarioErrors::Point& last = errors.drift.back();
  return fmt::format("scenario '{}' at {:.0f} % speed\n", scenario.name,
                     100.0 * scenario.timing.speed_override) +
         fmt::format("initial ATE (run 1 vs reference): {:.4f} m / {:.4f} rad\n",
                     errors.initial.ate_position, errors.initial.ate_rotation) +
         fmt::format("drift without learning (run {} vs run 1): {:.4f} m / {:.4f} rad\n", last.run,
                     last.ate_position, last.ate_rotation);
}

}  // namespace vilc
