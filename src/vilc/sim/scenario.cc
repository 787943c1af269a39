#include "vilc/sim/scenario.h"

#include <cmath>
#include <filesystem>
#include <set>

#include <yaml-cpp/yaml.h>

#include "vilc/geometry/pose_yaml.h"
#include "vilc/util/config_dir.h"
#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/status_path.h"
#include "vilc/util/yaml_load.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;

// A finite double at node[key] into *value when present.
Status ReadNumber(const YAML::Node& node, const std::string& key, const std::string& what,
                  double* value) {
  if (!node || !node[key]) {
    return Status::Ok();
  }
  double parsed = 0.0;
  if (!node[key].IsScalar() || !YAML::convert<double>::decode(node[key], parsed) ||
      !std::isfinite(parsed)) {
    return ParseError("{}.{} must be a finite number", what, key);
  }
  *value = parsed;
  return Status::Ok();
}

Status ReadVector(const YAML::Node& node, const std::string& key, const std::string& what,
                  size_t size, JointVector* value) {
  if (!node || !node[key]) {
    return Status::Ok();
  }
  StatusOr<std::vector<double>> v = ReadYamlNumbers(node[key], what + "." + key, size);
  if (!v.ok()) {
    return v.status();
  }
  *value = Eigen::Map<const Eigen::VectorXd>(v->data(), static_cast<Eigen::Index>(size));
  return Status::Ok();
}

Status ReadVector3(const YAML::Node& node, const std::string& key, const std::string& what,
                   Eigen::Vector3d* value) {
  if (!node || !node[key]) {
    return Status::Ok();
  }
  StatusOr<std::vector<double>> v = ReadYamlNumbers(node[key], what + "." + key, 3);
  if (!v.ok()) {
    return v.status();
  }
  *value = Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
  return Status::Ok();
}

// Runs the readers in order and returns the first failure.
template <typename... Readers>
Status All(Readers&&... readers) {
  Status status = Status::Ok();
  ((status.ok() ? (status = readers(), 0) : 0), ...);
  return status;
}

// The number of joints is not known while parsing; vectors of any length
// are accepted here and checked against the robot by RobotTruth::Create.
Status ReadVectorAnySize(const YAML::Node& node, const std::string& key, const std::string& what,
                         JointVector* value) {
  if (!node || !node[key]) {
    return Status::Ok();
  }
  if (!node[key].IsSequence() || node[key].size() == 0 || node[key].size() > kMaxJoints) {
    return ParseError("{}.{} must be a list of 1 to {} numbers", what, key, kMaxJoints);
  }
  return ReadVector(node, key, what, node[key].size(), value);
}

// A map with keys from `allowed`, or absent.
Status CheckMap(const YAML::Node& node, const std::set<std::string>& allowed,
                const std::string& what) {
  if (!node) {
    return Status::Ok();
  }
  if (!node.IsMap()) {
    return ParseError("{} must be a map", what);
  }
  return CheckYamlKeys(node, allowed, what);
}

Status ReadMount(const YAML::Node& node, const std::string& what, MountCompliance* mount) {
  if (Status s = CheckMap(node,
                          {"offset", "camera_mass", "lever", "linear_stiffness",
                           "rotational_stiffness", "creep", "creep_time_constant", "dynamic"},
                          what);
      !s.ok()) {
    return s;
  }
  if (node["offset"]) {
    StatusOr<Pose> offset = PoseFromYaml(node["offset"], what + ".offset");
    if (!offset.ok()) {
      return offset.status();
    }
    mount->offset = *offset;
  }
  if (node["dynamic"]) {
    if (!YAML::convert<bool>::decode(node["dynamic"], mount->dynamic)) {
      return ParseError("{}.dynamic must be true or false", what);
    }
  }
  return All(
      [&] { return ReadNumber(node, "camera_mass", what, &mount->camera_mass); },
      [&] { return ReadNumber(node, "lever", what, &mount->lever); },
      [&] { return ReadNumber(node, "linear_stiffness", what, &mount->linear_stiffness); },
      [&] { return ReadNumber(node, "rotational_stiffness", what, &mount->rotational_stiffness); },
      [&] { return ReadNumber(node, "creep", what, &mount->creep); },
      [&] { return ReadNumber(node, "creep_time_constant", what, &mount->creep_time_constant); });
}

StatusOr<RobotTruthOptions> ReadTruth(const YAML::Node& node, const std::string& what) {
  RobotTruthOptions truth;
  if (!node) {
    return truth;
  }
  if (!node.IsMap()) {
    return ParseError("{} must be a map", what);
  }
  if (Status s = CheckYamlKeys(
          node, {"dh", "joint_elasticity", "mount", "trigger", "encoder_noise"}, what);
      !s.ok()) {
    return s;
  }
  const YAML::Node dh = node["dh"];
  const YAML::Node elasticity = node["joint_elasticity"];
  const YAML::Node trigger = node["trigger"];
  Status status = All(
      [&] {
        return CheckMap(dh, {"joint_offset", "a", "d"}, what + ".dh");
      },
      [&] { return ReadVectorAnySize(dh, "joint_offset", what + ".dh", &truth.dh.joint_offset); },
      [&] { return ReadVectorAnySize(dh, "a", what + ".dh", &truth.dh.a); },
      [&] { return ReadVectorAnySize(dh, "d", what + ".dh", &truth.dh.d); },
      [&] {
        return CheckMap(elasticity, {"stiffness", "link_masses"}, what + ".joint_elasticity");
      },
      [&] {
        return ReadVectorAnySize(elasticity, "stiffness", what + ".joint_elasticity",
                                 &truth.joint_stiffness);
      },
      [&] {
        return ReadVectorAnySize(elasticity, "link_masses", what + ".joint_elasticity",
                                 &truth.link_masses);
      },
      [&] {
        return node["mount"] ? ReadMount(node["mount"], what + ".mount", &truth.mount)
                             : Status::Ok();
      },
      [&] {
        return CheckMap(trigger, {"latency", "jitter"}, what + ".trigger");
      },
      [&] { return ReadNumber(trigger, "latency", what + ".trigger", &truth.trigger_latency); },
      [&] { return ReadNumber(trigger, "jitter", what + ".trigger", &truth.trigger_jitter); },
      [&] { return ReadNumber(node, "encoder_noise", what, &truth.encoder_noise); });
  if (!status.ok()) {
    return status;
  }
  return truth;
}

StatusOr<SensorEffects> ReadSensor(const YAML::Node& node) {
  SensorEffects sensor;
  if (!node) {
    return sensor;
  }
  if (Status s =
          CheckMap(node, {"noise_sigma", "gain_sigma", "exposure_time", "blur_samples"}, "sensor");
      !s.ok()) {
    return s;
  }
  double samples = 0.0;
  Status status =
      All([&] { return ReadNumber(node, "noise_sigma", "sensor", &sensor.noise_sigma); },
          [&] { return ReadNumber(node, "gain_sigma", "sensor", &sensor.gain_sigma); },
          [&] { return ReadNumber(node, "exposure_time", "sensor", &sensor.exposure_time); },
          [&] { return ReadNumber(node, "blur_samples", "sensor", &samples); });
  if (!status.ok()) {
    return status;
  }
  if (samples != std::floor(samples) || samples < 0.0 || samples > 256.0) {
    return ParseError("sensor.blur_samples must be an integer in [0, 256], got {}", samples);
  }
  sensor.blur_samples = static_cast<int>(samples);
  if (Status valid = sensor.Validate(); !valid.ok()) {
    return ParseError("sensor: {}", valid.message());
  }
  return sensor;
}

StatusOr<std::vector<SceneChange>> ReadSceneChanges(const YAML::Node& node) {
  std::vector<SceneChange> changes;
  if (!node) {
    return changes;
  }
  if (!node.IsSequence()) {
    return ParseError("scene_changes must be a list");
  }
  for (size_t i = 0; i < node.size(); ++i) {
    const std::string what = fmt::format("scene_changes[{}]", i);
    const YAML::Node item = node[i];
    if (Status s = CheckMap(item, {"object", "translation", "rotation_vector"}, what); !s.ok()) {
      return s;
    }
    SceneChange change;
    if (!item["object"] || !item["object"].IsScalar()) {
      return ParseError("{}: missing 'object' (the name of a scene object)", what);
    }
    change.object = item["object"].as<std::string>();
    if (Status s = All(
            [&] { return ReadVector3(item, "translation", what, &change.translation); },
            [&] { return ReadVector3(item, "rotation_vector", what, &change.rotation_vector); });
        !s.ok()) {
      return s;
    }
    changes.push_back(change);
  }
  return changes;
}

StatusOr<TimingOptions> ReadTiming(const YAML::Node& node) {
  TimingOptions timing;
  if (!node) {
    return timing;
  }
  if (Status s = CheckMap(node, {"speed", "profile"}, "trajectory"); !s.ok()) {
    return s;
  }
  if (Status s = ReadNumber(node, "speed", "trajectory", &timing.speed_override); !s.ok()) {
    return s;
  }
  if (node["profile"]) {
    StatusOr<TimingProfile> profile = ParseTimingProfile(node["profile"].as<std::string>());
    if (!profile.ok()) {
      return ParseError("trajectory.profile: {}", profile.status().message());
    }
    timing.profile = *profile;
  }
  if (Status valid = timing.Validate(); !valid.ok()) {
    return ParseError("trajectory: {}", valid.message());
  }
  return timing;
}

StatusOr<std::string> ReadPath(const YAML::Node& root, const std::string& key,
                               const std::string& base_dir) {
  if (!root[key] || !root[key].IsScalar()) {
    return ParseError("missing '{}' (a file path relative to the scenario file)", key);
  }
  const fs::path path(root[key].as<std::string>());
  std::string resolved =
      path.is_absolute() ? path.string() : (fs::path(base_dir) / path).lexically_normal().string();
  if (!fs::is_regular_file(resolved)) {
    return NotFound("{}: file '{}' does not exist", key, resolved);
  }
  return resolved;
}

StatusOr<Scenario> ParseRoot(const YAML::Node& root, const std::string& base_dir) {
  if (!root.IsMap()) {
    return ParseError("a scenario must be a YAML map");
  }
  if (Status s = CheckYamlKeys(root,
                               {"name", "description", "scene", "camera", "rig", "seed",
                                "trajectory", "sensor", "reference", "runs", "scene_changes"},
                               "scenario");
      !s.ok()) {
    return s;
  }
  Scenario scenario;
  scenario.name = root["name"] ? root["name"].as<std::string>() : "unnamed";
  scenario.description = root["description"] ? root["description"].as<std::string>() : "";
  if (root["seed"]) {
    scenario.seed = root["seed"].as<uint64_t>();
  }
  StatusOr<std::string> scene = ReadPath(root, "scene", base_dir);
  StatusOr<std::string> camera = ReadPath(root, "camera", base_dir);
  StatusOr<std::string> rig = ReadPath(root, "rig", base_dir);
  for (const Status& s : {scene.status(), camera.status(), rig.status()}) {
    if (!s.ok()) {
      return s;
    }
  }
  scenario.scene_file = *scene;
  scenario.camera_file = *camera;
  scenario.rig_file = *rig;
  StatusOr<TimingOptions> timing = ReadTiming(root["trajectory"]);
  StatusOr<SensorEffects> sensor = ReadSensor(root["sensor"]);
  StatusOr<RobotTruthOptions> reference = ReadTruth(root["reference"], "reference");
  StatusOr<RobotTruthOptions> runs = ReadTruth(root["runs"], "runs");
  StatusOr<std::vector<SceneChange>> changes = ReadSceneChanges(root["scene_changes"]);
  for (const Status& s :
       {timing.status(), sensor.status(), reference.status(), runs.status(), changes.status()}) {
    if (!s.ok()) {
      return s;
    }
  }
  scenario.timing = *timing;
  scenario.sensor = *sensor;
  scenario.reference = *reference;
  scenario.runs = *runs;
  scenario.reference.seed = scenario.seed;
  scenario.runs.seed = scenario.seed;
  scenario.scene_changes = *changes;
  if (Status valid = scenario.Validate(); !valid.ok()) {
    return ParseError("{}", valid.message());
  }
  return scenario;
}

}  // namespace

Status SensorEffects::Validate() const {
  if (!(noise_sigma >= 0.0)) {
    return InvalidArgument("need noise_sigma >= 0, got {}", noise_sigma);
  }
  if (!(gain_sigma >= 0.0 && gain_sigma <= 1.0)) {
    return InvalidArgument("need gain_sigma in [0, 1], got {}", gain_sigma);
  }
  if (!(exposure_time >= 0.0 && exposure_time <= 1.0)) {
    return InvalidArgument("need exposure_time in [0, 1] s, got {}", exposure_time);
  }
  if (blur_samples < 0) {
    return InvalidArgument("need blur_samples >= 0, got {}", blur_samples);
  }
  return Status::Ok();
}

Status SceneChange::Validate() const {
  if (object.empty()) {
    return InvalidArgument("object must name a scene object");
  }
  if (!translation.allFinite() || !rotation_vector.allFinite()) {
    return InvalidArgument("translation and rotation_vector of '{}' must be finite", object);
  }
  return Status::Ok();
}

Status Scenario::Validate() const {
  if (Status s = timing.Validate(); !s.ok()) {
    return WithPath(s, "timing: ");
  }
  if (Status s = sensor.Validate(); !s.ok()) {
    return WithPath(s, "sensor: ");
  }
  if (Status s = reference.Validate(); !s.ok()) {
    return WithPath(s, "reference.");
  }
  if (Status s = runs.Validate(); !s.ok()) {
    return WithPath(s, "runs.");
  }
  for (size_t i = 0; i < scene_changes.size(); ++i) {
    if (Status s = scene_changes[i].Validate(); !s.ok()) {
      return WithPath(s, fmt::format("scene_changes[{}]: ", i));
    }
  }
  return Status::Ok();
}

StatusOr<TimingProfile> ParseTimingProfile(const std::string& name) {
  for (const TimingProfile p : {TimingProfile::kQuinticFlyBy, TimingProfile::kQuinticStopAndGo,
                                TimingProfile::kTrapezoidalStopAndGo}) {
    if (name == TimingProfileName(p)) {
      return p;
    }
  }
  return InvalidArgument("unknown profile '{}' (fly-by, stop-and-go, stop-and-go-trapezoidal)",
                         name);
}

const char* TimingProfileName(TimingProfile profile) {
  switch (profile) {
    case TimingProfile::kQuinticFlyBy:
      return "fly-by";
    case TimingProfile::kQuinticStopAndGo:
      return "stop-and-go";
    case TimingProfile::kTrapezoidalStopAndGo:
      return "stop-and-go-trapezoidal";
  }
  return "unknown";
}

StatusOr<Scenario> ParseScenario(const std::string& text, const std::string& source,
                                 const std::string& base_dir) {
  try {
    const YAML::Node root = YAML::Load(text);
    if (Status s = CheckNoDuplicateKeys(root, source); !s.ok()) {
      return s;
    }
    StatusOr<Scenario> scenario = ParseRoot(root, base_dir);
    if (!scenario.ok()) {
      return Status(scenario.status().code(),
                    fmt::format("{}: {}", source, scenario.status().message()));
    }
    Scenario result = std::move(scenario).value();
    result.source = source;
    return result;
  } catch (const YAML::Exception& e) {
    return ParseError("{}: {}", source, e.what());
  }
}

StatusOr<Scenario> LoadScenario(const std::string& path) {
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  return ParseScenario(*text, path, fs::path(path).parent_path().string());
}

StatusOr<Scenario> LoadScenarioByName(const std::string& name_or_path) {
  const bool is_name = name_or_path.find('/') == std::string::npos &&
                       std::filesystem::path(name_or_path).extension() != ".yaml";
  const std::string path =
      is_name ? ShippedConfigDir() + "/scenarios/" + name_or_path + ".yaml" : name_or_path;
  if (is_name && !std::filesystem::exists(path)) {
    return NotFound("no scenario preset '{}' (shipped: thesis, cobot; or give a YAML file)",
                    name_or_path);
  }
  return LoadScenario(path);
}

}  // namespace vilc
