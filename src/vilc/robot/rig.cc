#include "vilc/robot/rig.h"

#include <filesystem>

#include <yaml-cpp/yaml.h>

#include "vilc/geometry/pose_yaml.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/urdf_model.h"
#include "vilc/util/yaml_load.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;

std::string Resolve(const fs::path& base_dir, const std::string& path) {
  const fs::path p(path);
  return p.is_absolute() ? p.string() : (base_dir / p).lexically_normal().string();
}

StatusOr<YAML::Node> LoadExistingYaml(const std::string& path) {
  // The error_code forms here and in LoadRobotModel: a name the system
  // refuses (a component over 255 bytes) does not exist, it is no exception.
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    return NotFound("'{}' does not exist", path);
  }
  return LoadYamlFile(path);
}

std::string OptionalString(const YAML::Node& node, const char* key) {
  return node[key] ? node[key].as<std::string>() : std::string();
}

StatusOr<Pose> ReadHandEye(const YAML::Node& rig, const fs::path& dir, const std::string& path) {
  if (rig["flange_from_camera"] && rig["hand_eye"]) {
    return ParseError("{}: give flange_from_camera or hand_eye, not both", path);
  }
  if (rig["hand_eye"]) {
    const std::string hand_eye_path = Resolve(dir, rig["hand_eye"].as<std::string>());
    StatusOr<YAML::Node> hand_eye = LoadExistingYaml(hand_eye_path);
    if (!hand_eye.ok()) {
      return hand_eye.status();
    }
    StatusOr<Pose> pose = PoseFromYaml((*hand_eye)["flange_from_camera"], "flange_from_camera");
    if (!pose.ok()) {
      return ParseError("{}: {}", hand_eye_path, pose.status().message());
    }
    return pose;
  }
  StatusOr<Pose> pose = PoseFromYaml(rig["flange_from_camera"], "flange_from_camera");
  if (!pose.ok()) {
    return ParseError("{}: {}", path, pose.status().message());
  }
  return pose;
}

}  // namespace

StatusOr<KinematicModel> LoadRobotModel(const std::string& robot, const std::string& base_link,
                                        const std::string& tip_link) {
  if (robot == "irb120") {
    return Irb120Model();
  }
  std::error_code ec;
  if (fs::path(robot).extension() != ".urdf" && !fs::exists(robot, ec)) {
    return InvalidArgument("unknown robot '{}': use 'irb120' or the path of a URDF file", robot);
  }
  return LoadUrdfModel(robot, base_link, tip_link);
}

StatusOr<Rig> LoadRig(const std::string& path) {
  StatusOr<YAML::Node> rig = LoadExistingYaml(path);
  if (!rig.ok()) {
    return rig.status();
  }
  const fs::path dir = fs::path(path).parent_path();
  try {
    if (!(*rig)["robot"]) {
      return ParseError("{}: missing 'robot' (irb120 or a URDF path)", path);
    }
    std::string robot = (*rig)["robot"].as<std::string>();
    if (robot != "irb120") {
      robot = Resolve(dir, robot);
    }
    StatusOr<KinematicModel> model =
        LoadRobotModel(robot, OptionalString(*rig, "base_link"), OptionalString(*rig, "tip_link"));
    if (!model.ok()) {
      return model.status();
    }
    StatusOr<Pose> flange_from_camera = ReadHandEye(*rig, dir, path);
    if (!flange_from_camera.ok()) {
      return flange_from_camera.status();
    }
    const std::string camera = OptionalString(*rig, "camera");
    return Rig{*model, *flange_from_camera, camera.empty() ? "" : Resolve(dir, camera)};
  } catch (const YAML::Exception& e) {
    return ParseError("{}: {}", path, e.what());
  }
}

}  // namespace vilc
