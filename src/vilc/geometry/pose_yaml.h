#pragma once

// Rigid transforms in YAML, the form every vilc configuration file uses:
//
//   flange_from_camera:
//     translation: [x, y, z]             # metres
//     rotation_vector: [rx, ry, rz]      # axis * angle, radians
//     quaternion_xyzw: [qx, qy, qz, qw]  # optional alternative; must agree if both
//
// A node needs `translation` and at least one of the two rotation forms.

#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

// Rotation forms given together must agree within this angle (rad).
inline constexpr double kYamlRotationAgreement = 1e-6;

// A list of exactly `size` finite numbers; `what` names the node in errors.
StatusOr<std::vector<double>> ReadYamlNumbers(const YAML::Node& node, const std::string& what,
                                              size_t size);

// Rejects keys of the map `node` outside `allowed`, naming the node ("objects[2].texture")
// and listing the allowed keys: a misspelt key is an error, never silently ignored.
Status CheckYamlKeys(const YAML::Node& node, const std::set<std::string>& allowed,
                     const std::string& what);

// What a value of type T must be, for messages: "a number", "a whole number", ...
template <typename T>
constexpr const char* YamlTypeName() {
  if constexpr (std::is_same_v<T, bool>) {
    return "true or false";
  } else if constexpr (std::is_integral_v<T>) {
    return "a whole number";
  } else if constexpr (std::is_floating_point_v<T>) {
    return "a number";
  } else {
    return "a single value";
  }
}

// Reads node[key] into *value when the key is present (an absent key, or a
// node that is not a map, leaves *value as it is); a value of the wrong type
// is a ParseError naming `where`, the key, its line and the value
// ("e.yaml: stop: 'max_runs' (line 3) is '1e300', not a whole number").
template <typename T>
Status ReadYamlValue(const YAML::Node& node, const std::string& key, const std::string& where,
                     T* value) {
  if (!node || !node.IsMap()) {
    return Status::Ok();
  }
  const YAML::Node child = node[key];
  if (!child) {
    return Status::Ok();
  }
  try {
    *value = child.as<T>();
  } catch (const YAML::Exception&) {
    return ParseError("{}: '{}' (line {}) is '{}', not {}", where, key, child.Mark().line + 1,
                      child.IsScalar() ? child.Scalar() : std::string("a list or a map"),
                      YamlTypeName<T>());
  }
  return Status::Ok();
}

// `what` names the node in error messages (e.g. "flange_from_camera").
StatusOr<Pose> PoseFromYaml(const YAML::Node& node, const std::string& what);
// Emits translation, rotation_vector and quaternion_xyzw at full precision.
YAML::Node PoseToYaml(const Pose& pose);

}  // namespace vilc
