#include "vilc/sim/scene.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "vilc/geometry/so3.h"
#include "vilc/robot/options_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

constexpr const char* kQuadScene = R"(
name: test
objects:
  - name: wall
    type: quad
    size: [2.0, 1.0]
    world_from_object: {translation: [1, 0, 0], rotation_vector: [0, -1.5707963267948966, 0]}
    texture: {procedural: noise, seed: 4, resolution: [256, 128]}
  - name: crate
    type: box
    size: [0.4, 0.2, 0.3]
    world_from_object: {translation: [0.5, 0.5, 0.15], rotation_vector: [0, 0, 0.3]}
    shade: 0.8
    texture: {procedural: mixed, seed: 5}
)";

TEST(SceneTest, ParsesObjects) {
  StatusOr<Scene> scene = ParseScene(kQuadScene, "test.yaml", "/tmp");
  ASSERT_TRUE(scene.ok()) << scene.status().ToString();
  ASSERT_EQ(scene->objects.size(), 2U);
  const SceneObject& wall = scene->objects[0];
  EXPECT_EQ(wall.type, PrimitiveType::kQuad);
  EXPECT_EQ(wall.texture.procedural.kind, TextureKind::kNoise);
  EXPECT_EQ(wall.texture.procedural.width, 256);
  EXPECT_EQ(wall.texture.procedural.height, 128);
  EXPECT_EQ(scene->objects[1].shade, 0.8);
  EXPECT_EQ(scene->objects[1].texture.procedural.seed, 5U);
}

TEST(SceneTest, UnknownKeysNameFileAndKey) {
  std::string text = kQuadScene;
  text.replace(text.find("shade: 0.8"), 10, "colour: red");
  const Status status = ParseScene(text, "cell.yaml", "/tmp").status();
  EXPECT_EQ(status.code(), StatusCode::kParseError);
  EXPECT_THAT(status.message(), HasSubstr("cell.yaml"));
  EXPECT_THAT(status.message(), HasSubstr("objects[1]"));
  EXPECT_THAT(status.message(), HasSubstr("unknown key 'colour'"));

  text = kQuadScene;
  text.replace(text.find("seed: 4"), 7, "sead: 4");
  EXPECT_THAT(ParseScene(text, "cell.yaml", "/tmp").status().message(),
              HasSubstr("objects[0] (wall).texture: unknown key 'sead'"));
  EXPECT_THAT(ParseScene("name: x\nobject: []\n", "cell.yaml", "/tmp").status().message(),
              HasSubstr("unknown key 'object'"));
}

TEST(SceneTest, MissingTextureFileIsNamed) {
  std::string text = kQuadScene;
  text.replace(text.find("{procedural: noise, seed: 4, resolution: [256, 128]}"), 52,
               "{image: textures/missing.png}");
  const Status status = ParseScene(text, "cell.yaml", "/data/scenes").status();
  EXPECT_EQ(status.code(), StatusCode::kNotFound);
  EXPECT_THAT(status.message(), HasSubstr("/data/scenes/textures/missing.png"));
  EXPECT_THAT(status.message(), HasSubstr("objects[0] (wall).texture.image"));
}

TEST(SceneTest, BadValuesAreRejected) {
  std::string text = kQuadScene;
  text.replace(text.find("type: box"), 9, "type: cone");
  EXPECT_THAT(ParseScene(text, "c.yaml", "/").status().message(), HasSubstr("unknown primitive"));
  text = kQuadScene;
  text.replace(text.find("[0.4, 0.2, 0.3]"), 15, "[0.4, 0.2]");
  EXPECT_THAT(ParseScene(text, "c.yaml", "/").status().message(),
              HasSubstr("size must be a list of 3 numbers"));
  text = kQuadScene;
  text.replace(text.find("[0.4, 0.2, 0.3]"), 15, "[0.4, 0.0, 0.3]");
  EXPECT_THAT(ParseScene(text, "c.yaml", "/").status().message(), HasSubstr("positive"));
  text = kQuadScene;
  text.replace(text.find("name: crate"), 11, "name: wall");
  EXPECT_THAT(ParseScene(text, "c.yaml", "/").status().message(), HasSubstr("unique"));
}

TEST(SceneTest, ContainsAndTessellation) {
  StatusOr<Scene> scene = ParseScene(kQuadScene, "test.yaml", "/tmp");
  ASSERT_TRUE(scene.ok());
  EXPECT_EQ(scene->FindContaining({0.5, 0.5, 0.15})->name, "crate");
  EXPECT_EQ(scene->FindContaining({0.5, 0.5, 0.35}), nullptr);
  EXPECT_EQ(scene->FindContaining({1.0, 0.0, 0.0}), nullptr);  // on the quad: no inside
  // The quad's texture corner (s, t) = (0, 0) (image top-left) is at object
  // (-sx/2, +sy/2, 0); with the wall rotated -90 deg about y, object x -> world z.
  const Mesh quad = TessellateObject(scene->objects[0]);
  ASSERT_EQ(quad.positions.size(), 6U);
  bool found = false;
  for (size_t i = 0; i < quad.positions.size(); ++i) {
    if (quad.texcoords[i].isZero()) {
      found = true;
      const Eigen::Vector3d expected =
          scene->objects[0].world_from_object * Eigen::Vector3d(-1.0, 0.5, 0.0);
      EXPECT_LT((quad.positions[i].cast<double>() - expected).norm(), 1e-6);
    }
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(TessellateObject(scene->objects[1]).positions.size(), 36U);
}

TEST(SceneTest, ThesisCellLoads) {
  StatusOr<Scene> scene =
      LoadScene(std::string(VILC_SOURCE_DIR) + "/configs/scenes/thesis_cell.yaml");
  ASSERT_TRUE(scene.ok()) << scene.status().ToString();
  EXPECT_EQ(scene->name, "thesis_cell");
  EXPECT_GE(scene->objects.size(), 10U);
  // The robot base (origin) and the camera's working volume are free.
  EXPECT_EQ(scene->FindContaining({0.3, 0.0, 0.45}), nullptr);
}

TEST(SceneTest, ValidateNamesTheObjectAndTheBadField) {
  SceneObject wall;
  wall.name = "wall";
  wall.size = Eigen::Vector3d(2.0, 1.0, 0.0);
  Scene valid;
  valid.name = "cell";
  valid.objects = {wall};
  testing::ExpectValidateMessages<Scene>(
      {
          {[](auto& s) { s.objects.push_back(s.objects[0]); },
           "scene 'cell': object names must be unique and non-empty ('wall')"},
          {[](auto& s) { s.objects[0].size.y() = 0.0; },
           "scene 'cell', object 'wall': size must be positive"},
          {[](auto& s) { s.objects[0].world_from_object.linear() *= 2.0; },
           "scene 'cell', object 'wall': world_from_object is not a rigid transform"},
          {[](auto& s) { s.objects[0].shade = 5.0; },
           "scene 'cell', object 'wall': shade 5 is outside (0, 4]"},
          {[](auto& s) { s.objects[0].texture.procedural.width = 8; },
           "scene 'cell', object 'wall': texture width x height 8x1024 is outside [16, 8192]"},
      },
      valid);
}

}  // namespace
}  // namespace vilc
