#include "vilc/session/session_inputs.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "vilc/geometry/pose_yaml.h"
#include "vilc/robot/rig.h"
#include "vilc/util/file_io.h"
#include "vilc/util/yaml_load.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;

constexpr char kInputsDir[] = "inputs";

// As given when it is absolute (a demo compares it with its own path).
std::string Absolute(const std::string& path) { return fs::absolute(path).string(); }

// `path` as a rig file names it: relative to the rig's directory.
std::string FromRig(const std::string& rig_path, const std::string& path) {
  const fs::path p(path);
  return p.is_absolute() ? p.string() : (fs::path(rig_path).parent_path() / p).string();
}

// Adds the copy SESSION/inputs/name of `from`; returns its name in the session.
StatusOr<std::string> AddCopy(const std::string& from, const std::string& name,
                              SessionInputs* inputs) {
  StatusOr<std::string> contents = ReadTextFile(from);
  if (!contents.ok()) {
    return contents.status();
  }
  inputs->files.emplace_back(name, std::move(contents).value());
  return fmt::format("{}/{}", kInputsDir, name);
}

// The rig's copy names the copies of its URDF and hand-eye file (siblings in
// inputs/). Its `camera` key is dropped: the session's camera is the one used.
Status AddRig(const std::string& path, SessionInputs* inputs) {
  // The whole rig must load (robot model, hand-eye): errors name the user's files.
  if (StatusOr<Rig> rig = LoadRig(path); !rig.ok()) {
    return rig.status();
  }
  StatusOr<YAML::Node> loaded = LoadYamlFile(path);
  if (!loaded.ok()) {
    return loaded.status();
  }
  YAML::Node rig = *loaded;
  std::string robot;
  std::string hand_eye;
  for (const Status& s : {ReadYamlValue(rig, "robot", path, &robot),
                          ReadYamlValue(rig, "hand_eye", path, &hand_eye)}) {
    if (!s.ok()) {
      return s;
    }
  }
  if (robot != "irb120") {
    StatusOr<std::string> copy = AddCopy(FromRig(path, robot), "robot.urdf", inputs);
    if (!copy.ok()) {
      return copy.status();
    }
    rig["robot"] = "robot.urdf";
  }
  if (rig["hand_eye"]) {
    StatusOr<std::string> copy = AddCopy(FromRig(path, hand_eye), "hand_eye.yaml", inputs);
    if (!copy.ok()) {
      return copy.status();
    }
    rig["hand_eye"] = "hand_eye.yaml";
  }
  rig.remove("camera");
  YAML::Emitter yaml;
  yaml.SetDoublePrecision(17);
  yaml << rig;
  inputs->files.emplace_back(
      "rig.yaml", fmt::format("# the session's copy of {}\n{}\n", Absolute(path), yaml.c_str()));
  return Status::Ok();
}

}  // namespace

StatusOr<SessionInputs> ReadSessionInputs(const ExperimentConfig& config) {
  SessionInputs inputs;
  inputs.config = config;
  ExperimentConfig& stored = inputs.config;
  ExperimentInputs& from = stored.copied_from;
  from = ExperimentInputs();  // what an experiment file says here is not a copy
  if (!config.camera.empty()) {
    from.camera = Absolute(config.camera);
    StatusOr<std::string> copy = AddCopy(from.camera, "camera.yaml", &inputs);
    if (!copy.ok()) {
      return copy.status();
    }
    stored.camera = *copy;
  }
  if (!config.rig.empty() && !config.Simulated()) {  // the simulator uses its scenario's rig
    from.rig = Absolute(config.rig);
    if (Status s = AddRig(from.rig, &inputs); !s.ok()) {
      return s;
    }
    stored.rig = fmt::format("{}/rig.yaml", kInputsDir);
  }
  if (!config.trajectory.empty()) {
    from.trajectory = Absolute(config.trajectory);
    const std::string name = "trajectory" + fs::path(from.trajectory).extension().string();
    StatusOr<std::string> copy = AddCopy(from.trajectory, name, &inputs);
    if (!copy.ok()) {
      return copy.status();
    }
    stored.trajectory = *copy;
  }
  return inputs;
}

Status WriteSessionInputs(const SessionInputs& inputs, const std::string& dir) {
  if (inputs.files.empty()) {
    return Status::Ok();
  }
  const std::string inputs_dir = fmt::format("{}/{}", dir, kInputsDir);
  std::error_code ec;
  fs::create_directories(inputs_dir, ec);
  if (ec) {
    return IoError("cannot create '{}': {}", inputs_dir, ec.message());
  }
  for (const auto& [name, contents] : inputs.files) {
    if (Status s = WriteFileAtomic(fmt::format("{}/{}", inputs_dir, name), contents); !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

}  // namespace vilc
