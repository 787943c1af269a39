#include "vilc/robot/rig.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "vilc/util/deep_text_testing.h"
#include "vilc/util/eigen_testing.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using testing::Repeat;
namespace fs = std::filesystem;

class RigTest : public ::testing::Test {
 protected:
  std::string Write(const std::string& name, const std::string& text) {
    return temp_.Write(name, text);
  }
  testing::TempDir temp_;
  const fs::path& dir_ = temp_.path();
};

TEST_F(RigTest, ShippedRigGivesTheCameraPose) {
  StatusOr<Rig> rig =
      LoadRig(std::string(VILC_SOURCE_DIR) + "/configs/rigs/irb120_photonfocus.yaml");
  ASSERT_TRUE(rig.ok()) << rig.status().ToString();
  EXPECT_EQ(rig->robot.name(), "abb_irb120");
  // At q = 0 the flange z axis is world +x and flange y is world +y, so the
  // camera at (0, -0.06, 0.05) in the flange is at (0.374 + 0.05, -0.06, 0.63).
  EXPECT_MATRIX_NEAR(rig->WorldFromCamera(JointVector::Zero(6)).translation(),
                     Eigen::Vector3d(0.424, -0.06, 0.63), 1e-15);
}

TEST_F(RigTest, ReadsHandEyeFileAndUrdfRelativeToTheRig) {
  Write("hand_eye.yaml",
        "flange_from_camera:\n  translation: [0.01, 0.02, 0.03]\n"
        "  quaternion_xyzw: [0, 0, 0, 1]\nreprojection_rms_px: 0.2\n");
  fs::copy_file(std::string(VILC_SOURCE_DIR) + "/configs/robots/irb120.urdf", dir_ / "arm.urdf");
  const std::string path = Write(
      "rig.yaml", "robot: arm.urdf\ntip_link: tool0\nhand_eye: hand_eye.yaml\ncamera: cam.yaml\n");
  StatusOr<Rig> rig = LoadRig(path);
  ASSERT_TRUE(rig.ok()) << rig.status().ToString();
  EXPECT_MATRIX_NEAR(rig->flange_from_camera.translation(), Eigen::Vector3d(0.01, 0.02, 0.03), 0.0);
  EXPECT_EQ(rig->camera_file, (dir_ / "cam.yaml").string());
  EXPECT_EQ(rig->robot.num_joints(), 6);
}

TEST_F(RigTest, ClearErrors) {
  EXPECT_EQ(LoadRig((dir_ / "none.yaml").string()).status().code(), StatusCode::kNotFound);
  EXPECT_THAT(LoadRig(Write("a.yaml", "flange_from_camera: {}\n")).status().message(),
              HasSubstr("missing 'robot'"));
  EXPECT_THAT(LoadRig(Write("b.yaml", "robot: kuka\n")).status().message(),
              HasSubstr("unknown robot"));
  EXPECT_THAT(LoadRig(Write("c.yaml",
                            "robot: irb120\nflange_from_camera:\n  translation: [0, 0]\n"
                            "  rotation_vector: [0, 0, 0]\n"))
                  .status()
                  .message(),
              HasSubstr("flange_from_camera.translation must be a list of 3 numbers"));
  EXPECT_THAT(LoadRig(Write("d.yaml", "robot: irb120\nhand_eye: x.yaml\nflange_from_camera: {}\n"))
                  .status()
                  .message(),
              HasSubstr("not both"));
  EXPECT_THAT(LoadRig(Write("e.yaml", "robot: [irb120\n")).status().message(), HasSubstr("e.yaml"));
}

TEST_F(RigTest, ACameraFarFromTheFlangeIsRefused) {
  const std::string path =
      Write("far.yaml",
            "robot: irb120\nflange_from_camera:\n  translation: [3, 4, 1e300]\n"
            "  rotation_vector: [0, 0, 0]\n");
  EXPECT_EQ(LoadRig(path).status().message(),
            path +
                ": flange_from_camera puts the camera 1e+300 m from the flange, beyond the "
                "accepted 5 m");
  Write("he.yaml",
        "flange_from_camera:\n  translation: [3, 4, 0.1]\n  rotation_vector: [0, 0, 0]\n");
  EXPECT_THAT(LoadRig(Write("r.yaml", "robot: irb120\nhand_eye: he.yaml\n")).status().message(),
              HasSubstr("he.yaml: flange_from_camera puts the camera 5.001 m from the flange"));
}

TEST_F(RigTest, ADeepUrdfOrRigIsAnErrorNotACrash) {
  const std::string urdf =
      Write("deep.urdf", "<robot name=\"r\">" + Repeat("<link name=\"a\">", 60000) +
                             Repeat("</link>", 60000) + "</robot>");
  const Status status = LoadRig(Write("rig.yaml", "robot: deep.urdf\n")).status();
  EXPECT_EQ(status.code(), StatusCode::kParseError);
  EXPECT_THAT(status.message(), HasSubstr(urdf + ": nesting depth 60001 exceeds the limit of 64"));
  // yaml-cpp limits its own recursion; the rig's path is in the error.
  const Status deep_rig =
      LoadRig(Write("deep.yaml", "robot: " + Repeat("[", 100000) + Repeat("]", 100000) + "\n"))
          .status();
  EXPECT_EQ(deep_rig.code(), StatusCode::kParseError);
  EXPECT_THAT(deep_rig.message(), HasSubstr("deep.yaml"));
}

TEST_F(RigTest, AKeyOfTheWrongKindIsNamed) {
  EXPECT_EQ(LoadRig(Write("a.yaml", "robot: {name: irb120}\n")).status().message(),
            (dir_ / "a.yaml").string() + ": 'robot' must be a name or a path, got a mapping");
  EXPECT_EQ(LoadRig(Write("b.yaml", "robot: irb120\ntip_link: [tool0]\n")).status().message(),
            (dir_ / "b.yaml").string() + ": 'tip_link' must be a name or a path, got a list");
  EXPECT_EQ(LoadRig(Write("c.yaml", "robot: irb120\nhand_eye: {a: 1}\n")).status().message(),
            (dir_ / "c.yaml").string() + ": 'hand_eye' must be a name or a path, got a mapping");
  EXPECT_THAT(LoadRig(Write("d.yaml", "- robot: irb120\n")).status().message(),
              HasSubstr("d.yaml: a rig file must be a YAML mapping"));
}

TEST_F(RigTest, ANameTooLongForTheSystemIsAnErrorNotAnException) {
  // Found by fuzz/rig_fuzzer.cc: std::filesystem's status() throws for a
  // name longer than the system takes (ENAMETOOLONG).
  const std::string name(300, 'x');
  EXPECT_THAT(LoadRig(Write("robot.yaml", "robot: " + name + "\n")).status().message(),
              HasSubstr("unknown robot '" + (dir_ / name).string() + "'"));
  const Status hand_eye =
      LoadRig(Write("hand_eye.yaml", "robot: irb120\nhand_eye: " + name + ".yaml\n")).status();
  EXPECT_EQ(hand_eye.code(), StatusCode::kNotFound);
  EXPECT_THAT(hand_eye.message(), HasSubstr(name + ".yaml' does not exist"));
  EXPECT_EQ(LoadRig((dir_ / name).string()).status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace vilc
