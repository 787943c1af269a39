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

// The string at `key` (empty when absent); a mapping or a list there is an
// error naming the file and the key, not yaml-cpp's "bad conversion".
StatusOr<std::string> OptionalString(const YAML::Node& node, const char* key,
                                     const std::string& path) {
  const YAML::Node value = node[key];
  const bool mapping = value && value.IsMap();  // an absent key is an invalid node
  return ReadYamlString(
      node, key, path,
      mapping ? "a name or a path, got a mapping" : "a name or a path, got a list");
}

// The hand-eye transform read from `source` (the rig or its hand-eye file).
StatusOr<Pose> CheckedHandEye(StatusOr<Pose> pose, const std::string& source) {
  if (!pose.ok()) {
    return ParseError("{}: {}", source, pose.status().message());
  }
  const double distance = pose->translation().stableNorm();
  if (!(distance <= kMaxFlangeToCamera)) {
    return ParseError(
        "{}: flange_from_camera puts the camera {:.6g} m from the flange, beyond the accepted {} m",
        source, distance, kMaxFlangeToCamera);
  }
  return pose;
}

StatusOr<Pose> ReadHandEye(const YAML::Node& rig, const fs::path& dir, const std::string& path) {
  if (rig["flange_from_camera"] && rig["hand_eye"]) {
    return ParseError("{}: give flange_from_camera or hand_eye, not both", path);
  }
  if (rig["hand_eye"]) {
    StatusOr<std::string> name = OptionalString(rig, "hand_eye", path);
    if (!name.ok()) {
      return name.status();
    }
    const std::string hand_eye_path = Resolve(dir, *name);
    StatusOr<YAML::Node> hand_eye = LoadExistingYaml(hand_eye_path);
    if (!hand_eye.ok()) {
      return hand_eye.status();
    }
    return CheckedHandEye(PoseFromYaml((*hand_eye)["flange_from_camera"], "flange_from_camera"),
                          hand_eye_path);
  }
  return CheckedHandEye(PoseFromYaml(rig["flange_from_camera"], "flange_from_camera"), path);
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
  if (!rig->IsMap()) {
    return ParseError("{}: a rig file must be a YAML mapping (robot, flange_from_camera, ...)",
                      path);
  }
  const fs::path dir = fs::path(path).parent_path();
  try {
    StatusOr<std::string> robot = OptionalString(*rig, "robot", path);
    StatusOr<std::string> base_link = OptionalString(*rig, "base_link", path);
    StatusOr<std::string> tip_link = OptionalString(*rig, "tip_link", path);
    StatusOr<std::string> camera = OptionalString(*rig, "camera", path);
    for (const auto* s : {&robot, &base_link, &tip_link, &camera}) {
      if (!s->ok()) {
        return s->status();
      }
    }
    if (robot->empty()) {
      return ParseError("{}: missing 'robot' (irb120 or a URDF path)", path);
    }
    StatusOr<KinematicModel> model =
        LoadRobotModel(*robot == "irb120" ? *robot : Resolve(dir, *robot), *base_link, *tip_link);
    if (!model.ok()) {
      return model.status();
    }
    StatusOr<Pose> flange_from_camera = ReadHandEye(*rig, dir, path);
    if (!flange_from_camera.ok()) {
      return flange_from_camera.status();
    }
    return Rig{*model, *flange_from_camera, camera->empty() ? "" : Resolve(dir, *camera)};
  } catch (const YAML::Exception& e) {
    return ParseError("{}: {}", path, e.what());
  }
}

}  // namespace vilc
