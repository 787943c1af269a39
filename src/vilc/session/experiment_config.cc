#include "vilc/session/experiment_config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "vilc/geometry/pose_yaml.h"
#include "vilc/ilc/joint_error.h"
#include "vilc/ilc/learning_law.h"
#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/range_check.h"
#include "vilc/util/yaml_load.h"

namespace vilc {
namespace {

bool IsPresetName(const std::string& value) {
  return value.find('/') == std::string::npos &&
         std::filesystem::path(value).extension() != ".yaml";
}

std::string Resolve(const std::string& path, const std::string& base_dir) {
  if (path.empty() || std::filesystem::path(path).is_absolute() || base_dir.empty()) {
    return path;
  }
  return (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

Status ReadSection(const YAML::Node& root, const std::string& section,
                   const std::set<std::string>& keys, const std::string& source, YAML::Node* out) {
  const YAML::Node child = root[section];
  if (!child) {
    return Status::Ok();  // *out stays an empty node
  }
  *out = child;
  if (!out->IsMap()) {
    return ParseError("{}: '{}' must be a map", source, section);
  }
  return CheckYamlKeys(*out, keys, source + ": " + section);
}

// law: thesis | norm-optimal | adaptive | predictive (ilc/learning_law.h).
Status ReadLaw(const YAML::Node& root, const std::string& source, ExperimentConfig* config) {
  std::string name = LearningLawName(config->ilc.law);
  if (Status s = ReadYamlValue(root, "law", source, &name); !s.ok()) {
    return s;
  }
  StatusOr<LearningLawKind> law = ParseLearningLaw(name);
  if (!law.ok()) {
    return InvalidArgument(
        "{}: law '{}' is unknown (thesis | norm-optimal | adaptive | predictive)", source, name);
  }
  config->ilc.law = *law;
  return Status::Ok();
}

Status ReadIlc(const YAML::Node& root, const std::string& source, ExperimentConfig* config) {
  YAML::Node gains, norm, predictive, safety, stop, prediction;
  for (const Status& s :
       {ReadSection(root, "gains", {"kp", "kd", "alpha"}, source, &gains),
        ReadSection(root, "norm_optimal", {"change_weight", "correction_weight"}, source, &norm),
        ReadSection(root, "predictive",
                    {"rate_noise_std", "measurement_std", "initial_rate_std", "covariance_scale"},
                    source, &predictive),
        ReadSection(root, "safety", {"max_step", "limit_margin"}, source, &safety),
        ReadSection(root, "drift_prediction", {"gain", "run_smoothing", "waypoint_sigma"}, source,
                    &prediction),
        ReadSection(root, "stop", {"position_ate", "rotation_ate", "max_runs"}, source, &stop)}) {
    if (!s.ok()) {
      return s;
    }
  }
  ThesisLawOptions& thesis = config->ilc.laws.thesis;
  NormOptimalLawOptions& norm_optimal = config->ilc.laws.norm_optimal;
  PredictiveLawOptions& drift = config->ilc.laws.predictive;
  const std::string in_predictive = source + ": predictive";
  const std::string in_prediction = source + ": drift_prediction";
  for (const Status& s :
       {ReadLaw(root, source, config), ReadYamlValue(gains, "kp", source + ": gains", &thesis.kp),
        ReadYamlValue(gains, "kd", source + ": gains", &thesis.kd),
        ReadYamlValue(gains, "alpha", source + ": gains", &thesis.alpha),
        ReadYamlValue(norm, "change_weight", source + ": norm_optimal",
                      &norm_optimal.change_weight),
        ReadYamlValue(norm, "correction_weight", source + ": norm_optimal",
                      &norm_optimal.correction_weight),
        ReadYamlValue(predictive, "rate_noise_std", in_predictive, &drift.rate_noise_std),
        ReadYamlValue(predictive, "measurement_std", in_predictive, &drift.min_measurement_std),
        ReadYamlValue(predictive, "initial_rate_std", in_predictive, &drift.initial_rate_std),
        ReadYamlValue(predictive, "covariance_scale", in_predictive, &drift.covariance_scale),
        ReadYamlValue(prediction, "gain", in_prediction, &config->drift_prediction.gain),
        ReadYamlValue(prediction, "run_smoothing", in_prediction,
                      &config->drift_prediction.run_smoothing),
        ReadYamlValue(prediction, "waypoint_sigma", in_prediction,
                      &config->drift_prediction.waypoint_sigma),
        ReadYamlValue(safety, "max_step", source + ": safety", &config->ilc.safety.max_step),
        ReadYamlValue(safety, "limit_margin", source + ": safety",
                      &config->ilc.safety.limit_margin),
        ReadYamlValue(stop, "position_ate", source + ": stop", &config->stop.position_ate),
        ReadYamlValue(stop, "rotation_ate", source + ": stop", &config->stop.rotation_ate),
        ReadYamlValue(stop, "max_runs", source + ": stop", &config->stop.max_runs)}) {
    if (!s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

// `q_filter: {sigma, radius}` switches the zero-phase Q-filter (M50,
// ilc/q_filter.h) on; without the key it stays off.
Status ReadQFilter(const YAML::Node& root, const std::string& source, ExperimentConfig* config) {
  YAML::Node filter;
  if (Status s = ReadSection(root, "q_filter", {"sigma", "radius"}, source, &filter); !s.ok()) {
    return s;
  }
  if (!filter.IsMap()) {  // the key is absent
    return Status::Ok();
  }
  QFilterOptions& options = config->ilc.q_filter;
  options.enabled = true;
  for (const Status& s :
       {ReadYamlValue(filter, "sigma", source + ": q_filter", &options.sigma),
        ReadYamlValue(filter, "radius", source + ": q_filter", &options.radius)}) {
    if (!s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

Status ReadEstimation(const YAML::Node& root, const std::string& source, ExperimentConfig* config) {
  YAML::Node map, odometry;
  for (const Status& s :
       {ReadSection(root, "map", {"method", "max_features", "double_image"}, source, &map),
        ReadSection(root, "odometry", {"residuals", "pixel_sigma"}, source, &odometry)}) {
    if (!s.ok()) {
      return s;
    }
  }
  std::string method = TriangulationMethodName(config->map_method);
  std::string residuals = ResidualFormName(config->residuals);
  for (const Status& s :
       {ReadYamlValue(map, "method", source + ": map", &method),
        ReadYamlValue(map, "max_features", source + ": map", &config->max_features),
        ReadYamlValue(map, "double_image", source + ": map", &config->sift_double_image),
        ReadYamlValue(odometry, "residuals", source + ": odometry", &residuals),
        ReadYamlValue(odometry, "pixel_sigma", source + ": odometry", &config->pixel_sigma)}) {
    if (!s.ok()) {
      return s;
    }
  }
  if (method != "strong" && method != "thesis") {
    return InvalidArgument("{}: map.method '{}' is unknown (strong | thesis)", source, method);
  }
  config->map_method =
      method == "thesis" ? TriangulationMethod::kThesis : TriangulationMethod::kStrong;
  if (residuals != "ml" && residuals != "demo") {
    return InvalidArgument("{}: odometry.residuals '{}' is unknown (ml | demo)", source, residuals);
  }
  config->residuals = residuals == "demo" ? ResidualForm::kDemo : ResidualForm::kMl;
  return Status::Ok();
}

// error_model: thesis | flange (ilc/joint_error.h).
Status ReadErrorModel(const YAML::Node& root, const std::string& source, ExperimentConfig* config) {
  std::string name = JointErrorModelName(config->error_model);
  if (Status s = ReadYamlValue(root, "error_model", source, &name); !s.ok()) {
    return s;
  }
  StatusOr<JointErrorModel> model = ParseJointErrorModel(name);
  if (!model.ok()) {
    return Status(model.status().code(), fmt::format("{}: {}", source, model.status().message()));
  }
  config->error_model = *model;
  return Status::Ok();
}

// A driver section: `KEY: {driver: NAME, other: value, ...}`; the keys in
// `own` (e.g. the camera's `file`) are returned in *own_values, every other
// scalar is a setting of the driver.
Status ReadDriverMap(const YAML::Node& node, const std::string& where,
                     const std::set<std::string>& own, DriverConfig* driver,
                     std::map<std::string, std::string>* own_values) {
  if (!node["driver"]) {
    return ParseError("{}: names no 'driver'", where);
  }
  for (const auto& item : node) {
    if (!item.first.IsScalar() || !item.second.IsScalar()) {
      return ParseError("{}: line {}: '{}' must be a single value", where,
                        item.second.Mark().line + 1,
                        item.first.IsScalar() ? item.first.Scalar() : "a key");
    }
    const std::string key = item.first.Scalar();
    const std::string value = item.second.Scalar();
    if (key == "driver") {
      driver->driver = value;
    } else if (own.count(key) > 0) {
      (*own_values)[key] = value;
    } else {
      driver->settings[key] = value;
    }
  }
  return Status::Ok();
}

// The drivers: the older `driver: NAME` sets both; `robot: {driver: ...}`
// and `camera: {driver: ..., file: ...}` set each (`camera: FILE` is the
// camera model file alone).
Status ReadDrivers(const YAML::Node& root, const std::string& source, ExperimentConfig* config) {
  std::string both;
  if (Status s = ReadYamlValue(root, "driver", source, &both); !s.ok()) {
    return s;
  }
  if (!both.empty()) {
    config->robot.driver = both;
    config->camera_driver.driver = both;
  }
  if (const YAML::Node robot = root["robot"]; robot) {
    if (!robot.IsMap()) {
      return ParseError("{}: 'robot' must be a map such as {{driver: sim}}", source);
    }
    std::map<std::string, std::string> none;
    config->robot = DriverConfig{};
    if (Status s = ReadDriverMap(robot, source + ": robot", {}, &config->robot, &none); !s.ok()) {
      return s;
    }
  }
  const YAML::Node camera = root["camera"];
  if (!camera || camera.IsScalar()) {
    return ReadYamlValue(root, "camera", source, &config->camera);
  }
  if (!camera.IsMap()) {
    return ParseError("{}: 'camera' must be a file or a map such as {{driver: sim}}", source);
  }
  std::map<std::string, std::string> own;
  config->camera_driver = DriverConfig{};
  if (Status s = ReadDriverMap(camera, source + ": camera", {"file"}, &config->camera_driver, &own);
      !s.ok()) {
    return s;
  }
  config->camera = own["file"];
  return Status::Ok();
}

// The camera and its mount on the flange: the largest industrial robots
// carry 2.3 t.
constexpr ValueRange kPayloadMassRange = ClosedRange(0.0, 2500.0, "kg");
// The odometry's own limits on a usable estimate (0.05 m / 0.05 rad) are far
// inside these.
constexpr ValueRange kFileRateStdRange = ClosedRange(0.0, 0.1, "rad per run");
constexpr ValueRange kFilePositiveRateStdRange = PositiveRange(0.1, "rad per run");
constexpr ValueRange kFileMeasurementStdRange = PositiveRange(0.1, "rad");
constexpr ValueRange kMaxFeaturesRange = ClosedRange(0.0, 1e6, "features per image");
constexpr ValueRange kPixelSigmaRange = PositiveRange(100.0, "px");

// A number of the configuration as the file names it, with its range.
struct RangedKey {
  const char* key;  // "safety.max_step"
  double value;
  ValueRange range;
};

// Every number of the configuration but `speed` (0 or (0, 1]), with its
// accepted range (docs/session.md, "Configuration").
std::vector<RangedKey> RangedKeys(const ExperimentConfig& c) {
  const ThesisLawOptions& thesis = c.ilc.laws.thesis;
  const NormOptimalLawOptions& norm = c.ilc.laws.norm_optimal;
  const PredictiveLawOptions& predictive = c.ilc.laws.predictive;
  return {
      {"payload_mass", c.payload_mass, kPayloadMassRange},
      {"gains.kp", thesis.kp, kThesisKpRange},
      {"gains.kd", thesis.kd, kThesisKdRange},
      {"gains.alpha", thesis.alpha, kThesisAlphaRange},
      {"norm_optimal.change_weight", norm.change_weight, kPenaltyWeightRange},
      {"norm_optimal.correction_weight", norm.correction_weight, kPenaltyWeightRange},
      {"predictive.rate_noise_std", predictive.rate_noise_std, kFileRateStdRange},
      {"predictive.measurement_std", predictive.min_measurement_std, kFileMeasurementStdRange},
      {"predictive.initial_rate_std", predictive.initial_rate_std, kFilePositiveRateStdRange},
      {"predictive.covariance_scale", predictive.covariance_scale, kCovarianceScaleRange},
      {"drift_prediction.gain", c.drift_prediction.gain, kDriftGainRange},
      {"drift_prediction.run_smoothing", c.drift_prediction.run_smoothing, kRunSmoothingRange},
      {"drift_prediction.waypoint_sigma", c.drift_prediction.waypoint_sigma, kWaypointSigmaRange},
      {"q_filter.sigma", c.ilc.q_filter.sigma, kQFilterSigmaRange},
      {"q_filter.radius", static_cast<double>(c.ilc.q_filter.radius), kQFilterRadiusRange},
      {"safety.max_step", c.ilc.safety.max_step, kMaxStepRange},
      {"safety.limit_margin", c.ilc.safety.limit_margin, kLimitMarginRange},
      {"stop.position_ate", c.stop.position_ate, kPositionAteRange},
      {"stop.rotation_ate", c.stop.rotation_ate, kRotationAteRange},
      {"stop.max_runs", static_cast<double>(c.stop.max_runs), kMaxRunsRange},
      {"map.max_features", static_cast<double>(c.max_features), kMaxFeaturesRange},
      {"odometry.pixel_sigma", c.pixel_sigma, kPixelSigmaRange},
  };
}

// ":LINE" of `key` ("a.b") in the file, or "" when the file does not give it.
std::string LineOf(const YAML::Node& root, const std::string& key) {
  YAML::Node node = root;
  std::stringstream path(key);
  for (std::string part; std::getline(path, part, '.');) {
    const YAML::Node parent = node;  // the const operator[] never adds a key
    if (!parent.IsMap() || !parent[part]) {
      return "";
    }
    node.reset(parent[part]);  // `node = ...` would assign the value, not rebind
  }
  return fmt::format(":{}", node.Mark().line + 1);
}

// The first number outside its range, named with the file, its line, the
// key, the value and the range.
Status CheckRanges(const ExperimentConfig& config, const YAML::Node& root,
                   const std::string& source) {
  for (const RangedKey& k : RangedKeys(config)) {
    if (Status s = CheckRange(k.key, k.value, k.range); !s.ok()) {
      return Status(s.code(), fmt::format("{}{}: {}", source, LineOf(root, k.key), s.message()));
    }
  }
  return Status::Ok();
}

// Where a session's copies came from: absolute paths, written by the session
// itself, so they are not resolved.
Status ReadCopiedFrom(const YAML::Node& root, const std::string& source, ExperimentInputs* from) {
  YAML::Node copied;
  if (Status s = ReadSection(root, "copied_from", {"camera", "rig", "trajectory"}, source, &copied);
      !s.ok()) {
    return s;
  }
  const std::string where = source + ": copied_from";
  for (const Status& s : {ReadYamlValue(copied, "camera", where, &from->camera),
                          ReadYamlValue(copied, "rig", where, &from->rig),
                          ReadYamlValue(copied, "trajectory", where, &from->trajectory)}) {
    if (!s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

}  // namespace

std::string ExperimentConfig::DriverLabel() const {
  return robot.driver == camera_driver.driver ? robot.driver
                                              : robot.driver + "+" + camera_driver.driver;
}

Status ExperimentConfig::Validate() const {
  if (robot.driver != "sim" && robot.driver != "files" && robot.driver != "abb" &&
      robot.driver != "ur" && robot.driver != "ros") {
    return InvalidArgument("robot driver '{}' is unknown ({})", robot.driver, kRobotDrivers);
  }
  if (camera_driver.driver != "sim" && camera_driver.driver != "files" &&
      camera_driver.driver != "aravis" && camera_driver.driver != "ros") {
    return InvalidArgument("camera driver '{}' is unknown ({})", camera_driver.driver,
                           kCameraDrivers);
  }
  for (const DriverConfig* d : {&robot, &camera_driver}) {
    // The hardware drivers check their own settings (drivers/aravis_camera.h,
    // abb_driver.h, ur_driver.h, ros_driver.h).
    const bool hardware =
        d->driver == "aravis" || d->driver == "abb" || d->driver == "ur" || d->driver == "ros";
    if (!d->settings.empty() && !hardware) {
      return InvalidArgument("the {} driver takes no settings, got '{}'", d->driver,
                             d->settings.begin()->first);
    }
  }
  if (!Simulated() && (camera.empty() || rig.empty() || trajectory.empty())) {
    return InvalidArgument(
        "a real cell (robot driver '{}', camera driver '{}') needs 'camera', "
        "'rig' and 'trajectory'",
        robot.driver, camera_driver.driver);
  }
  if (Simulated() && scenario.empty()) {
    return InvalidArgument("the sim driver needs a 'scenario'");
  }
  if (!(speed == 0.0 || (speed > 0.0 && speed <= 1.0))) {
    return InvalidArgument("speed must be 0 (the scenario's) or in (0, 1], got {}", speed);
  }
  // Gains beyond the stability range of the thesis law on a constant error
  // (docs/method.md M43a: 0 < alpha kp < 2 (1 + ... ); kp <= 1 keeps every mode
  // contracting) are refused rather than left to diverge on a real robot;
  // every other number has its range too.
  for (const RangedKey& k : RangedKeys(*this)) {
    if (Status s = CheckRange(k.key, k.value, k.range); !s.ok()) {
      return s;
    }
  }
  if (Status s = drift_prediction.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = ilc.Validate(); !s.ok()) {
    return s;
  }
  return stop.Validate();
}

StatusOr<ExperimentConfig> ParseExperimentConfig(const std::string& text, const std::string& source,
                                                 const std::string& base_dir) {
  StatusOr<YAML::Node> loaded = LoadYaml(text, source);
  if (!loaded.ok()) {
    return loaded.status();
  }
  YAML::Node root = *loaded;
  if (!root.IsMap()) {
    return ParseError("{}: an experiment configuration must be a YAML map", source);
  }
  const std::set<std::string> keys = {
      "driver",      "scenario",     "camera",     "rig",   "trajectory",
      "speed",       "static_mount", "learning",   "law",   "error_model",
      "gains",       "norm_optimal", "safety",     "stop",  "map",
      "odometry",    "session",      "predictive", "creep", "drift_prediction",
      "copied_from", "payload_mass", "q_filter",   "robot"};
  if (Status s = CheckYamlKeys(root, keys, source); !s.ok()) {
    return s;
  }
  ExperimentConfig config;
  for (const Status& s : {ReadDrivers(root, source, &config),
                          ReadYamlValue(root, "scenario", source, &config.scenario),
                          ReadYamlValue(root, "rig", source, &config.rig),
                          ReadYamlValue(root, "trajectory", source, &config.trajectory),
                          ReadYamlValue(root, "speed", source, &config.speed),
                          ReadYamlValue(root, "payload_mass", source, &config.payload_mass),
                          ReadYamlValue(root, "static_mount", source, &config.static_mount),
                          ReadYamlValue(root, "creep", source, &config.creep),
                          ReadYamlValue(root, "learning", source, &config.learning),
                          ReadErrorModel(root, source, &config), ReadIlc(root, source, &config),
                          ReadQFilter(root, source, &config), ReadEstimation(root, source, &config),
                          ReadCopiedFrom(root, source, &config.copied_from)}) {
    if (!s.ok()) {
      return s;
    }
  }
  if (!IsPresetName(config.scenario)) {
    config.scenario = Resolve(config.scenario, base_dir);
  }
  config.camera = Resolve(config.camera, base_dir);
  config.rig = Resolve(config.rig, base_dir);
  config.trajectory = Resolve(config.trajectory, base_dir);
  if (Status s = CheckRanges(config, root, source); !s.ok()) {
    return s;
  }
  if (Status s = config.Validate(); !s.ok()) {
    return Status(s.code(), fmt::format("{}: {}", source, s.message()));
  }
  return config;
}

StatusOr<ExperimentConfig> LoadExperimentConfig(const std::string& path) {
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  const std::string base = std::filesystem::absolute(path).parent_path().string();
  return ParseExperimentConfig(*text, path, base);
}

std::string LawLabel(const ExperimentConfig& config) {
  if (!config.learning) {
    return "none";
  }
  const std::string law = LearningLawName(config.ilc.law);
  return config.drift_prediction.enabled() ? law + "+drift-prediction" : law;
}

ExperimentConfig ConfigAsGiven(const ExperimentConfig& config) {
  ExperimentConfig given = config;
  for (const auto& [path, source] :
       {std::pair<std::string*, const std::string*>{&given.camera, &config.copied_from.camera},
        {&given.rig, &config.copied_from.rig},
        {&given.trajectory, &config.copied_from.trajectory}}) {
    if (!source->empty()) {
      *path = *source;
    }
  }
  given.copied_from = ExperimentInputs();
  return given;
}

namespace {

// `key: {driver: NAME, file: FILE, setting: value, ...}` in flow style.
void EmitDriver(YAML::Emitter& yaml, const char* key, const DriverConfig& driver,
                const std::string& file) {
  yaml << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  yaml << YAML::Key << "driver" << YAML::Value << driver.driver;
  if (!file.empty()) {
    yaml << YAML::Key << "file" << YAML::Value << file;
  }
  for (const auto& [name, value] : driver.settings) {
    yaml << YAML::Key << name << YAML::Value << value;
  }
  yaml << YAML::EndMap;
}

// The predictive law, the drift prediction and the Q-filter (the last two
// only when on: absent = off, as in older sessions).
void EmitLearningExtras(YAML::Emitter& yaml, const ExperimentConfig& config) {
  const PredictiveLawOptions& drift = config.ilc.laws.predictive;
  yaml << YAML::Key << "predictive" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
       << "rate_noise_std" << YAML::Value << drift.rate_noise_std << YAML::Key << "measurement_std"
       << YAML::Value << drift.min_measurement_std << YAML::Key << "initial_rate_std" << YAML::Value
       << drift.initial_rate_std << YAML::Key << "covariance_scale" << YAML::Value
       << drift.covariance_scale << YAML::EndMap;
  if (config.drift_prediction.enabled()) {
    const DriftPredictionOptions& prediction = config.drift_prediction;
    yaml << YAML::Key << "drift_prediction" << YAML::Value << YAML::Flow << YAML::BeginMap
         << YAML::Key << "gain" << YAML::Value << prediction.gain << YAML::Key << "run_smoothing"
         << YAML::Value << prediction.run_smoothing << YAML::Key << "waypoint_sigma" << YAML::Value
         << prediction.waypoint_sigma << YAML::EndMap;
  }
  if (config.ilc.q_filter.enabled) {
    yaml << YAML::Key << "q_filter" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
         << "sigma" << YAML::Value << config.ilc.q_filter.sigma << YAML::Key << "radius"
         << YAML::Value << config.ilc.q_filter.radius << YAML::EndMap;
  }
}

}  // namespace

std::string FormatExperimentConfig(const ExperimentConfig& config) {
  const ThesisLawOptions& thesis = config.ilc.laws.thesis;
  const NormOptimalLawOptions& norm = config.ilc.laws.norm_optimal;
  YAML::Emitter yaml;
  yaml.SetDoublePrecision(17);
  yaml << YAML::BeginMap;
  const bool one_driver = config.robot.driver == config.camera_driver.driver &&
                          config.robot.settings.empty() && config.camera_driver.settings.empty();
  if (one_driver) {  // the older form, as sessions of one driver always had it
    yaml << YAML::Key << "driver" << YAML::Value << config.robot.driver;
  } else {
    EmitDriver(yaml, "robot", config.robot, "");
    EmitDriver(yaml, "camera", config.camera_driver, config.camera);
  }
  yaml << YAML::Key << "scenario" << YAML::Value << config.scenario;
  for (const auto& [key, value] :
       {std::pair<const char*, const std::string*>{"camera", one_driver ? &config.camera : nullptr},
        {"rig", &config.rig},
        {"trajectory", &config.trajectory}}) {
    if (value == nullptr) {
      continue;
    }
    if (!value->empty()) {
      yaml << YAML::Key << key << YAML::Value << *value;
    }
  }
  if (!config.copied_from.empty()) {  // absent in an experiment file and in older sessions
    yaml << YAML::Key << "copied_from" << YAML::Value << YAML::BeginMap;
    for (const auto& [key, value] :
         {std::pair<const char*, const std::string*>{"camera", &config.copied_from.camera},
          {"rig", &config.copied_from.rig},
          {"trajectory", &config.copied_from.trajectory}}) {
      if (!value->empty()) {
        yaml << YAML::Key << key << YAML::Value << *value;
      }
    }
    yaml << YAML::EndMap;
  }
  yaml << YAML::Key << "speed" << YAML::Value << config.speed;
  if (config.payload_mass > 0.0) {  // absent in older sessions
    yaml << YAML::Key << "payload_mass" << YAML::Value << config.payload_mass;
  }
  yaml << YAML::Key << "static_mount" << YAML::Value << config.static_mount;
  yaml << YAML::Key << "creep" << YAML::Value << config.creep;
  yaml << YAML::Key << "learning" << YAML::Value << config.learning;
  yaml << YAML::Key << "law" << YAML::Value << LearningLawName(config.ilc.law);
  yaml << YAML::Key << "error_model" << YAML::Value << JointErrorModelName(config.error_model);
  yaml << YAML::Key << "gains" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "kp"
       << YAML::Value << thesis.kp << YAML::Key << "kd" << YAML::Value << thesis.kd << YAML::Key
       << "alpha" << YAML::Value << thesis.alpha << YAML::EndMap;
  yaml << YAML::Key << "norm_optimal" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
       << "change_weight" << YAML::Value << norm.change_weight << YAML::Key << "correction_weight"
       << YAML::Value << norm.correction_weight << YAML::EndMap;
  EmitLearningExtras(yaml, config);
  yaml << YAML::Key << "safety" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
       << "max_step" << YAML::Value << config.ilc.safety.max_step << YAML::Key << "limit_margin"
       << YAML::Value << config.ilc.safety.limit_margin << YAML::EndMap;
  yaml << YAML::Key << "stop" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
       << "position_ate" << YAML::Value << config.stop.position_ate << YAML::Key << "rotation_ate"
       << YAML::Value << config.stop.rotation_ate << YAML::Key << "max_runs" << YAML::Value
       << config.stop.max_runs << YAML::EndMap;
  yaml << YAML::Key << "map" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "method"
       << YAML::Value << TriangulationMethodName(config.map_method) << YAML::Key << "max_features"
       << YAML::Value << config.max_features << YAML::Key << "double_image" << YAML::Value
       << config.sift_double_image << YAML::EndMap;
  yaml << YAML::Key << "odometry" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key
       << "residuals" << YAML::Value << ResidualFormName(config.residuals) << YAML::Key
       << "pixel_sigma" << YAML::Value << config.pixel_sigma << YAML::EndMap;
  yaml << YAML::EndMap;
  return std::string(yaml.c_str()) + "\n";
}

}  // namespace vilc
