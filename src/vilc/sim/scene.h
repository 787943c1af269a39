#pragma once

// The simulated robot cell: textured primitives placed in the world frame
// (world = robot base, z up, metres, radians; docs/method.md). Loaded from
// YAML:
//
//   name: thesis_cell
//   objects:
//     - name: back_wall
//       type: quad                        # quad | box | cylinder
//       size: [3.0, 2.5]                  # quad [x, y]; box [x, y, z]; cylinder [radius, height]
//       world_from_object:                # pose of the object frame (geometry/pose_yaml.h)
//         translation: [1.3, 0.0, 0.5]
//         rotation_vector: [0.0, -1.5707963267948966, 0.0]
//       shade: 1.0                        # optional brightness factor, default 1
//       texture:                          # exactly one of procedural / image
//         procedural: mixed               # noise | mixed | labels | checkerboard
//         seed: 11
//         resolution: [2048, 2048]        # optional, default [1024, 1024]
//         squares: [12, 10]               # checkerboard only
//       # texture: {image: textures/poster.png}   # relative to the scene file
//
// Object frames and texture mapping (texture pixel (col, row), row 0 at the
// top of the image, size W x H texels; s = col / W, t = row / H in [0, 1]):
//  - quad: the rectangle |x| <= sx/2, |y| <= sy/2 in the object's z = 0 plane,
//    facing +z. Texture point (s, t) lies at x = (s - 1/2) sx, y = (1/2 - t) sy,
//    so the image appears upright (row 0 at +y) when seen from +z.
//  - box: |x| <= sx/2, |y| <= sy/2, |z| <= sz/2. The texture is an atlas of
//    3 x 2 cells, one per face (+x, -x, +y / -y, +z, -z), so no two faces
//    repeat the same features.
//  - cylinder: axis along z, |z| <= height/2; the side uses the top two thirds
//    of the texture (s around the axis), the caps the bottom third.
// Faces are visible from both sides.
//
// Errors name the file and the key: unknown keys, wrong types, a missing
// image file, a non-positive size.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/geometry/se3.h"
#include "vilc/sim/texture.h"
#include "vilc/util/status.h"

namespace vilc {

enum class PrimitiveType { kQuad, kBox, kCylinder };
const char* PrimitiveTypeName(PrimitiveType type);

struct TextureSpec {
  // Set for an image texture (absolute, or resolved against the scene file's
  // directory when loaded); otherwise `procedural` is used.
  std::string image_path;
  ProceduralTextureOptions procedural;
};

struct SceneObject {
  std::string name;
  PrimitiveType type = PrimitiveType::kQuad;
  Pose world_from_object = Pose::Identity();
  // quad: (sx, sy, unused); box: (sx, sy, sz); cylinder: (radius, height, unused).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double shade = 1.0;
  TextureSpec texture;

  // True when the world point lies strictly inside the solid (boxes and
  // cylinders; a quad has no inside), shrunk by `margin` metres.
  bool Contains(const Eigen::Vector3d& point_in_world, double margin = 0.0) const;
};

struct Scene {
  std::string name;
  std::vector<SceneObject> objects;

  // Unique non-empty names, positive sizes, valid poses and textures.
  Status Validate() const;
  // The first solid object containing the point (see SceneObject::Contains).
  const SceneObject* FindContaining(const Eigen::Vector3d& point_in_world,
                                    double margin = 0.0) const;
};

// Parses scene YAML; `source` names the text in errors and `base_dir`
// resolves relative image paths. Image files must exist.
StatusOr<Scene> ParseScene(const std::string& text, const std::string& source,
                           const std::string& base_dir);
StatusOr<Scene> LoadScene(const std::string& path);

// The texture image of an object: the image file (converted to RGB) or the
// procedural texture. Fails if an image file cannot be read.
StatusOr<cv::Mat> LoadTextureImage(const TextureSpec& spec);

// Triangles of an object in world coordinates with texture coordinates
// (s, t) in [0, 1] (t = 0 at the texture image's top row) and the object's
// shade times a fixed directional lighting factor, so faces at different
// orientations differ in brightness the same way from every viewpoint.
struct Mesh {
  std::vector<Eigen::Vector3f> positions;  // world, three per triangle
  std::vector<Eigen::Vector2f> texcoords;
  std::vector<float> shades;
};
Mesh TessellateObject(const SceneObject& object);

}  // namespace vilc
