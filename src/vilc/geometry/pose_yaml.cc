#include "vilc/geometry/pose_yaml.h"

#include <cmath>
#include <vector>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

// A quaternion whose norm differs from 1 by more than this is a typo, not
// rounding of the printed digits.
constexpr double kQuaternionNormTolerance = 1e-3;

}  // namespace

StatusOr<std::vector<double>> ReadYamlNumbers(const YAML::Node& node, const std::string& what,
                                              size_t size) {
  if (!node || !node.IsSequence() || node.size() != size) {
    return ParseError("{} must be a list of {} numbers", what, size);
  }
  std::vector<double> values;
  for (const YAML::Node& item : node) {
    double value = 0.0;
    if (!YAML::convert<double>::decode(item, value) || !std::isfinite(value)) {
      return ParseError("{} contains '{}', which is not a finite number", what,
                        item.IsScalar() ? item.Scalar() : std::string("a non-scalar"));
    }
    values.push_back(value);
  }
  return values;
}

Status CheckYamlKeys(const YAML::Node& node, const std::set<std::string>& allowed,
                     const std::string& what) {
  for (const auto& item : node) {
    if (!item.first.IsScalar()) {
      return ParseError("{}: line {}: a key must be a name, not a list or a map", what,
                        item.first.Mark().line + 1);
    }
    const std::string key = item.first.Scalar();
    if (allowed.count(key) == 0) {
      std::string list;
      for (const std::string& a : allowed) {
        list += (list.empty() ? "" : ", ") + a;
      }
      return ParseError("{}: unknown key '{}' (allowed: {})", what, key, list);
    }
  }
  return Status::Ok();
}

StatusOr<Pose> PoseFromYaml(const YAML::Node& node, const std::string& what) {
  if (!node || !node.IsMap()) {
    return ParseError("{} must be a map with translation and rotation_vector or quaternion_xyzw",
                      what);
  }
  StatusOr<std::vector<double>> t = ReadYamlNumbers(node["translation"], what + ".translation", 3);
  if (!t.ok()) {
    return t.status();
  }
  const bool has_vector = static_cast<bool>(node["rotation_vector"]);
  const bool has_quaternion = static_cast<bool>(node["quaternion_xyzw"]);
  if (!has_vector && !has_quaternion) {
    return ParseError("{} needs rotation_vector or quaternion_xyzw", what);
  }
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  if (has_vector) {
    StatusOr<std::vector<double>> r =
        ReadYamlNumbers(node["rotation_vector"], what + ".rotation_vector", 3);
    if (!r.ok()) {
      return r.status();
    }
    rotation = ExpSO3(Eigen::Vector3d((*r)[0], (*r)[1], (*r)[2]));
  }
  if (has_quaternion) {
    StatusOr<std::vector<double>> q =
        ReadYamlNumbers(node["quaternion_xyzw"], what + ".quaternion_xyzw", 4);
    if (!q.ok()) {
      return q.status();
    }
    const Eigen::Quaterniond quaternion((*q)[3], (*q)[0], (*q)[1], (*q)[2]);
    if (std::abs(quaternion.norm() - 1.0) > kQuaternionNormTolerance) {
      return ParseError("{}.quaternion_xyzw has norm {:.6g}, not 1", what, quaternion.norm());
    }
    const Eigen::Matrix3d from_quaternion = MatrixFromQuaternion(quaternion);
    if (has_vector &&
        RotationAngle(from_quaternion * rotation.transpose()) > kYamlRotationAgreement) {
      return ParseError("{}: rotation_vector and quaternion_xyzw describe different rotations",
                        what);
    }
    rotation = from_quaternion;
  }
  return MakePose(rotation, Eigen::Vector3d((*t)[0], (*t)[1], (*t)[2]));
}

YAML::Node PoseToYaml(const Pose& pose) {
  YAML::Node node;
  const Eigen::Vector3d& t = pose.translation();
  const Eigen::Vector3d r = LogSO3(pose.linear());
  const Eigen::Quaterniond q = QuaternionFromMatrix(pose.linear());
  node["translation"] = std::vector<double>{t.x(), t.y(), t.z()};
  node["rotation_vector"] = std::vector<double>{r.x(), r.y(), r.z()};
  node["quaternion_xyzw"] = std::vector<double>{q.x(), q.y(), q.z(), q.w()};
  for (const char* key : {"translation", "rotation_vector", "quaternion_xyzw"}) {
    node[key].SetStyle(YAML::EmitterStyle::Flow);
  }
  return node;
}

}  // namespace vilc
