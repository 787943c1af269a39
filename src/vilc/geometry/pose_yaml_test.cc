#include "vilc/geometry/pose_yaml.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "vilc/geometry/so3.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

TEST(PoseYaml, ReadsRotationVectorOrQuaternion) {
  const YAML::Node a =
      YAML::Load("{translation: [0.1, 0, 0.05], rotation_vector: [0, 0, 1.5707963267948966]}");
  StatusOr<Pose> pose = PoseFromYaml(a, "flange_from_camera");
  ASSERT_TRUE(pose.ok()) << pose.status().ToString();
  EXPECT_MATRIX_NEAR(pose->linear() * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 1e-15);
  const YAML::Node b = YAML::Load(
      "{translation: [0.1, 0, 0.05], quaternion_xyzw: [0, 0, 0.7071067811865476, "
      "0.7071067811865476]}");
  StatusOr<Pose> same = PoseFromYaml(b, "x");
  ASSERT_TRUE(same.ok());
  EXPECT_MATRIX_NEAR(same->matrix(), pose->matrix(), 1e-15);
}

TEST(PoseYaml, RoundTripsThroughText) {
  const Pose pose = PoseFromPositionRotationVector({0.01, -0.02, 0.08}, {0.3, -2.9, 0.4});
  YAML::Emitter out;
  out << PoseToYaml(pose);
  StatusOr<Pose> back = PoseFromYaml(YAML::Load(out.c_str()), "x");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_MATRIX_NEAR(back->matrix(), pose.matrix(), 1e-15);
}

TEST(PoseYaml, RejectsMissingInconsistentAndNonNumeric) {
  EXPECT_THAT(
      PoseFromYaml(YAML::Load("{rotation_vector: [0, 0, 0]}"), "hand_eye").status().message(),
      HasSubstr("hand_eye.translation must be a list of 3 numbers"));
  EXPECT_THAT(PoseFromYaml(YAML::Load("{translation: [0, 0, 0]}"), "x").status().message(),
              HasSubstr("needs rotation_vector or quaternion_xyzw"));
  EXPECT_THAT(PoseFromYaml(YAML::Load("{translation: [0, a, 0], rotation_vector: [0, 0, 0]}"), "x")
                  .status()
                  .message(),
              HasSubstr("'a'"));
  EXPECT_THAT(PoseFromYaml(YAML::Load("{translation: [0, 0, 0], rotation_vector: [0, 0, 0.1], "
                                      "quaternion_xyzw: [0, 0, 0, 1]}"),
                           "x")
                  .status()
                  .message(),
              HasSubstr("different rotations"));
  EXPECT_FALSE(PoseFromYaml(YAML::Load("[1, 2]"), "x").ok());
}

// A key that is a list or a map (`? [a]`) threw from yaml-cpp's Scalar()
// before it was refused (fuzz/corpus/experiment, fuzz/corpus/session).
TEST(PoseYaml, KeysMustBeNamesAndKnown) {
  const std::set<std::string> allowed = {"a", "b"};
  EXPECT_EQ(CheckYamlKeys(YAML::Load("a: 1\n? [a]\n: 1\n"), allowed, "f.yaml").message(),
            "f.yaml: line 2: a key must be a name, not a list or a map");
  EXPECT_EQ(CheckYamlKeys(YAML::Load("? {a: 1}\n: 2\n"), allowed, "f.yaml").message(),
            "f.yaml: line 1: a key must be a name, not a list or a map");
  EXPECT_EQ(CheckYamlKeys(YAML::Load("c: 1\n"), allowed, "f.yaml").message(),
            "f.yaml: unknown key 'c' (allowed: a, b)");
  EXPECT_TRUE(CheckYamlKeys(YAML::Load("b: 1\na: [2]\n"), allowed, "f.yaml").ok());
}

}  // namespace
}  // namespace vilc
