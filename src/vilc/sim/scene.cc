#include "vilc/sim/scene.h"

#include <cmath>
#include <filesystem>
#include <set>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vilc/geometry/pose_yaml.h"
#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/yaml_load.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;

// Cylinders are tessellated into this many side facets.
constexpr int kCylinderSegments = 64;
// Largest deviation of an object pose from a rigid transform.
constexpr double kObjectPoseTolerance = 1e-6;

StatusOr<TextureSpec> ReadTexture(const YAML::Node& node, const std::string& what,
                                  const std::string& base_dir) {
  if (!node || !node.IsMap()) {
    return ParseError("{} must be a map with 'procedural' or 'image'", what);
  }
  if (Status keys =
          CheckYamlKeys(node, {"procedural", "seed", "resolution", "squares", "image"}, what);
      !keys.ok()) {
    return keys;
  }
  TextureSpec spec;
  if (node["image"] && node["procedural"]) {
    return ParseError("{}: give 'procedural' or 'image', not both", what);
  }
  if (node["image"]) {
    if (node["seed"] || node["resolution"] || node["squares"]) {
      return ParseError("{}: 'seed', 'resolution' and 'squares' apply only to procedural textures",
                        what);
    }
    const fs::path path(node["image"].as<std::string>());
    spec.image_path = path.is_absolute() ? path.string()
                                         : (fs::path(base_dir) / path).lexically_normal().string();
    if (!fs::is_regular_file(spec.image_path)) {
      return NotFound("{}.image: texture file '{}' does not exist", what, spec.image_path);
    }
    return spec;
  }
  if (!node["procedural"]) {
    return ParseError("{}: missing 'procedural' (noise, mixed, labels, checkerboard) or 'image'",
                      what);
  }
  StatusOr<TextureKind> kind = ParseTextureKind(node["procedural"].as<std::string>());
  if (!kind.ok()) {
    return ParseError("{}.procedural: {}", what, kind.status().message());
  }
  spec.procedural.kind = *kind;
  if (node["seed"]) {
    spec.procedural.seed = node["seed"].as<uint64_t>();
  }
  if (node["resolution"]) {
    StatusOr<std::vector<double>> r = ReadYamlNumbers(node["resolution"], what + ".resolution", 2);
    if (!r.ok()) {
      return r.status();
    }
    spec.procedural.width = static_cast<int>((*r)[0]);
    spec.procedural.height = static_cast<int>((*r)[1]);
  }
  if (node["squares"]) {
    StatusOr<std::vector<double>> s = ReadYamlNumbers(node["squares"], what + ".squares", 2);
    if (!s.ok()) {
      return s.status();
    }
    spec.procedural.squares_x = static_cast<int>((*s)[0]);
    spec.procedural.squares_y = static_cast<int>((*s)[1]);
  }
  if (Status valid = spec.procedural.Validate(); !valid.ok()) {
    return ParseError("{}: {}", what, valid.message());
  }
  return spec;
}

StatusOr<SceneObject> ReadObject(const YAML::Node& node, const std::string& what,
                                 const std::string& base_dir) {
  if (!node.IsMap()) {
    return ParseError("{} must be a map", what);
  }
  if (Status keys = CheckYamlKeys(
          node, {"name", "type", "size", "world_from_object", "shade", "texture"}, what);
      !keys.ok()) {
    return keys;
  }
  SceneObject object;
  if (!node["name"]) {
    return ParseError("{}: missing 'name'", what);
  }
  object.name = node["name"].as<std::string>();
  const std::string named = what + " (" + object.name + ")";
  if (!node["type"]) {
    return ParseError("{}: missing 'type' (quad, box or cylinder)", named);
  }
  const std::string type = node["type"].as<std::string>();
  size_t size_count = 3;
  if (type == "quad") {
    object.type = PrimitiveType::kQuad;
    size_count = 2;
  } else if (type == "box") {
    object.type = PrimitiveType::kBox;
  } else if (type == "cylinder") {
    object.type = PrimitiveType::kCylinder;
    size_count = 2;
  } else {
    return ParseError("{}.type: unknown primitive '{}' (use quad, box or cylinder)", named, type);
  }
  StatusOr<std::vector<double>> size = ReadYamlNumbers(node["size"], named + ".size", size_count);
  if (!size.ok()) {
    return size.status();
  }
  for (size_t i = 0; i < size_count; ++i) {
    object.size[static_cast<Eigen::Index>(i)] = (*size)[i];
  }
  StatusOr<Pose> pose = PoseFromYaml(node["world_from_object"], named + ".world_from_object");
  if (!pose.ok()) {
    return pose.status();
  }
  object.world_from_object = *pose;
  if (node["shade"]) {
    object.shade = node["shade"].as<double>();
  }
  StatusOr<TextureSpec> texture = ReadTexture(node["texture"], named + ".texture", base_dir);
  if (!texture.ok()) {
    return texture.status();
  }
  object.texture = *texture;
  return object;
}

// Appends the two triangles of the parallelogram origin + a * e1 + b * e2,
// (a, b) in [0, 1]^2, mapped to the texture rectangle [s0, s1] x [t0, t1]
// with (a, b) = (0, 0) at (s0, t1) (so +e2 is "up" in the image).
void AddRectangle(const Eigen::Vector3d& origin, const Eigen::Vector3d& e1,
                  const Eigen::Vector3d& e2, const Eigen::Vector4d& st, float shade, Mesh* mesh) {
  const Eigen::Vector3d corners[4] = {origin, origin + e1, origin + e1 + e2, origin + e2};
  const Eigen::Vector2d tex[4] = {{st[0], st[3]}, {st[1], st[3]}, {st[1], st[2]}, {st[0], st[2]}};
  for (int index : {0, 1, 2, 0, 2, 3}) {
    mesh->positions.push_back(corners[index].cast<float>());
    mesh->texcoords.push_back(tex[index].cast<float>());
    mesh->shades.push_back(shade);
  }
}

// Fixed lighting so faces are told apart by brightness: a sky light from
// above plus a directional light from the front-left, applied to |n| so both
// sides of a face look alike. Values in [0.55, 1].
float Lighting(const Eigen::Vector3d& normal_in_world) {
  const Eigen::Vector3d light = Eigen::Vector3d(-0.4, 0.3, 0.85).normalized();
  const double lambert = std::abs(normal_in_world.normalized().dot(light));
  return static_cast<float>(0.55 + 0.45 * lambert);
}

}  // namespace

const char* PrimitiveTypeName(PrimitiveType type) {
  switch (type) {
    case PrimitiveType::kQuad:
      return "quad";
    case PrimitiveType::kBox:
      return "box";
    case PrimitiveType::kCylinder:
      return "cylinder";
  }
  return "unknown";
}

bool SceneObject::Contains(const Eigen::Vector3d& point_in_world, double margin) const {
  const Eigen::Vector3d p = world_from_object.inverse() * point_in_world;
  switch (type) {
    case PrimitiveType::kQuad:
      return false;
    case PrimitiveType::kBox:
      return (p.cwiseAbs() - (0.5 * size - Eigen::Vector3d::Constant(margin))).maxCoeff() < 0.0;
    case PrimitiveType::kCylinder:
      return p.head<2>().norm() < size[0] - margin && std::abs(p.z()) < 0.5 * size[1] - margin;
  }
  return false;
}

Status Scene::Validate() const {
  std::set<std::string> names;
  for (const SceneObject& object : objects) {
    if (object.name.empty() || !names.insert(object.name).second) {
      return InvalidArgument("scene '{}': object names must be unique and non-empty ('{}')", name,
                             object.name);
    }
    const int dims = object.type == PrimitiveType::kBox ? 3 : 2;
    if ((object.size.head(dims).array() <= 0.0).any() || !object.size.allFinite()) {
      return InvalidArgument("scene '{}', object '{}': size must be positive", name, object.name);
    }
    if (!IsValidPose(object.world_from_object, kObjectPoseTolerance)) {
      return InvalidArgument("scene '{}', object '{}': world_from_object is not a rigid transform",
                             name, object.name);
    }
    if (!(object.shade > 0.0 && object.shade <= 4.0)) {
      return InvalidArgument("scene '{}', object '{}': shade {} is outside (0, 4]", name,
                             object.name, object.shade);
    }
    if (object.texture.image_path.empty()) {
      if (Status valid = object.texture.procedural.Validate(); !valid.ok()) {
        return InvalidArgument("scene '{}', object '{}': {}", name, object.name, valid.message());
      }
    }
  }
  return Status::Ok();
}

const SceneObject* Scene::FindContaining(const Eigen::Vector3d& point_in_world,
                                         double margin) const {
  for (const SceneObject& object : objects) {
    if (object.Contains(point_in_world, margin)) {
      return &object;
    }
  }
  return nullptr;
}

StatusOr<Scene> ParseScene(const std::string& text, const std::string& source,
                           const std::string& base_dir) {
  StatusOr<YAML::Node> loaded = LoadYaml(text, source);
  if (!loaded.ok()) {
    return loaded.status();
  }
  YAML::Node root = *loaded;
  if (!root.IsMap()) {
    return ParseError("{}: a scene file must be a map with 'name' and 'objects'", source);
  }
  try {
    if (Status keys = CheckYamlKeys(root, {"name", "objects"}, source); !keys.ok()) {
      return keys;
    }
    Scene scene;
    scene.name = root["name"] ? root["name"].as<std::string>() : fs::path(source).stem().string();
    const YAML::Node objects = root["objects"];
    if (!objects || !objects.IsSequence() || objects.size() == 0) {
      return ParseError("{}: 'objects' must be a non-empty list", source);
    }
    for (size_t i = 0; i < objects.size(); ++i) {
      StatusOr<SceneObject> object =
          ReadObject(objects[i], fmt::format("objects[{}]", i), base_dir);
      if (!object.ok()) {
        return Status(object.status().code(), source + ": " + object.status().message());
      }
      scene.objects.push_back(*object);
    }
    if (Status valid = scene.Validate(); !valid.ok()) {
      return ParseError("{}: {}", source, valid.message());
    }
    return scene;
  } catch (const YAML::Exception& e) {
    return ParseError("{}: {}", source, e.what());
  }
}

StatusOr<Scene> LoadScene(const std::string& path) {
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  return ParseScene(*text, path, fs::path(path).parent_path().string());
}

StatusOr<cv::Mat> LoadTextureImage(const TextureSpec& spec) {
  if (spec.image_path.empty()) {
    return CachedTexture(spec.procedural);
  }
  cv::Mat bgr = cv::imread(spec.image_path, cv::IMREAD_COLOR);
  if (bgr.empty()) {
    return IoError("cannot read texture image '{}'", spec.image_path);
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

Mesh TessellateObject(const SceneObject& object) {
  Mesh mesh;
  const Pose& T = object.world_from_object;
  const Eigen::Matrix3d R = T.linear();
  const auto rectangle = [&](const Eigen::Vector3d& origin_in_object,
                             const Eigen::Vector3d& e1_in_object,
                             const Eigen::Vector3d& e2_in_object, const Eigen::Vector4d& st) {
    const Eigen::Vector3d e1 = R * e1_in_object;
    const Eigen::Vector3d e2 = R * e2_in_object;
    const float shade = static_cast<float>(object.shade) * Lighting(e1.cross(e2));
    AddRectangle(T * origin_in_object, e1, e2, st, shade, &mesh);
  };
  const Eigen::Vector3d h = 0.5 * object.size;
  switch (object.type) {
    case PrimitiveType::kQuad:
      rectangle({-h.x(), -h.y(), 0.0}, {object.size.x(), 0, 0}, {0, object.size.y(), 0},
                {0.0, 1.0, 0.0, 1.0});
      break;
    case PrimitiveType::kBox: {
      // Atlas cell (i, j) of 3 x 2: s in [i/3, (i+1)/3], t in [j/2, (j+1)/2].
      const auto cell = [](int i, int j) {
        return Eigen::Vector4d(i / 3.0, (i + 1) / 3.0, j / 2.0, (j + 1) / 2.0);
      };
      const Eigen::Vector3d s = object.size;
      // Each face seen from outside with "up" along +z (or +y for the caps).
      rectangle({h.x(), -h.y(), -h.z()}, {0, s.y(), 0}, {0, 0, s.z()}, cell(0, 0));   // +x
      rectangle({-h.x(), h.y(), -h.z()}, {0, -s.y(), 0}, {0, 0, s.z()}, cell(1, 0));  // -x
      rectangle({h.x(), h.y(), -h.z()}, {-s.x(), 0, 0}, {0, 0, s.z()}, cell(2, 0));   // +y
      rectangle({-h.x(), -h.y(), -h.z()}, {s.x(), 0, 0}, {0, 0, s.z()}, cell(0, 1));  // -y
      rectangle({-h.x(), -h.y(), h.z()}, {s.x(), 0, 0}, {0, s.y(), 0}, cell(1, 1));   // +z
      rectangle({-h.x(), h.y(), -h.z()}, {s.x(), 0, 0}, {0, -s.y(), 0}, cell(2, 1));  // -z
      break;
    }
    case PrimitiveType::kCylinder: {
      const double r = object.size[0];
      const double half = 0.5 * object.size[1];
      for (int k = 0; k < kCylinderSegments; ++k) {
        const double a0 = 2.0 * M_PI * k / kCylinderSegments;
        const double a1 = 2.0 * M_PI * (k + 1) / kCylinderSegments;
        const Eigen::Vector3d p0(r * std::cos(a0), r * std::sin(a0), -half);
        const Eigen::Vector3d p1(r * std::cos(a1), r * std::sin(a1), -half);
        const double s0 = static_cast<double>(k) / kCylinderSegments;
        const double s1 = static_cast<double>(k + 1) / kCylinderSegments;
        rectangle(p0, p1 - p0, {0, 0, 2.0 * half}, {s0, s1, 0.0, 2.0 / 3.0});
        // Cap triangles (fan around the axis), textured from the bottom third:
        // the top cap on the left half, the bottom cap on the right half.
        for (const double z : {half, -half}) {
          const double s_centre = z > 0 ? 0.25 : 0.75;
          const Eigen::Vector3d c(0, 0, z);
          const Eigen::Vector3d q0(p0.x(), p0.y(), z);
          const Eigen::Vector3d q1(p1.x(), p1.y(), z);
          const float shade =
              static_cast<float>(object.shade) * Lighting(R * Eigen::Vector3d::UnitZ());
          for (const Eigen::Vector3d& q : {c, q0, q1}) {
            mesh.positions.push_back((T * q).cast<float>());
            const Eigen::Vector2d st(s_centre + 0.24 * q.x() / r, 5.0 / 6.0 - 0.16 * q.y() / r);
            mesh.texcoords.push_back(st.cast<float>());
            mesh.shades.push_back(shade);
          }
        }
      }
      break;
    }
  }
  return mesh;
}

}  // namespace vilc
