#include "vilc/robot/urdf_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include <fmt/format.h>

#include "vilc/robot/irb120.h"
#include "vilc/robot/rig.h"
#include "vilc/robot/robot_test_util.h"
#include "vilc/util/deep_text_testing.h"
#include "vilc/util/eigen_testing.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using testing::Repeat;

const std::string kIrb120Urdf = std::string(VILC_SOURCE_DIR) + "/configs/robots/irb120.urdf";

TEST(UrdfModel, ShippedIrb120EqualsBuiltInModel) {
  StatusOr<KinematicModel> urdf = LoadUrdfModel(kIrb120Urdf);  // tip defaults to tool0
  ASSERT_TRUE(urdf.ok()) << urdf.status().ToString();
  const KinematicModel builtin = Irb120Model();
  ASSERT_EQ(urdf->num_joints(), 6);
  EXPECT_EQ(urdf->name(), "abb_irb120");
  EXPECT_MATRIX_NEAR(urdf->lower_limits(), builtin.lower_limits(), 1e-15);
  EXPECT_MATRIX_NEAR(urdf->upper_limits(), builtin.upper_limits(), 1e-15);
  EXPECT_MATRIX_NEAR(urdf->max_velocities(), builtin.max_velocities(), 1e-15);
  std::mt19937_64 rng(41);
  double worst = 0.0;
  for (int trial = 0; trial < 10000; ++trial) {
    const JointVector q = testing::RandomJoints(builtin, rng);
    worst = std::max(
        worst,
        (urdf->FlangePose(q).matrix() - builtin.FlangePose(q).matrix()).cwiseAbs().maxCoeff());
    worst = std::max(
        worst, (urdf->GeometricJacobian(q) - builtin.GeometricJacobian(q)).cwiseAbs().maxCoeff());
  }
  RecordProperty("max_difference", fmt::format("{:.3g}", worst));
  EXPECT_LE(worst, 1e-12);
}

TEST(UrdfModel, ChainBetweenNamedLinks) {
  StatusOr<KinematicModel> forearm = LoadUrdfModel(kIrb120Urdf, "link_2", "link_4");
  ASSERT_TRUE(forearm.ok()) << forearm.status().ToString();
  ASSERT_EQ(forearm->num_joints(), 2);
  EXPECT_EQ(forearm->joints()[0].name, "joint_3");
  // At zero: link_4 is 0.27 + 0.07 above link_2.
  EXPECT_MATRIX_NEAR(forearm->FlangePose(JointVector::Zero(2)).translation(),
                     Eigen::Vector3d(0, 0, 0.34), 1e-15);
}

std::string Wrap(const std::string& body) { return "<robot name=\"r\">" + body + "</robot>"; }

// Two links joined by one joint of the given type, 0.5 m apart, axis (0, 0, 2).
std::string TwoLinks(const std::string& type, const std::string& limit) {
  return Wrap(
      "<link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"" + type +
      "\"><parent link=\"a\"/><child link=\"b\"/><origin xyz=\"0 0 0.5\"/><axis xyz=\"0 0 2\"/>" +
      limit + "</joint>");
}

TEST(UrdfModel, JointTypes) {
  StatusOr<KinematicModel> continuous = ParseUrdfModel(TwoLinks("continuous", ""));
  ASSERT_TRUE(continuous.ok()) << continuous.status().ToString();
  EXPECT_TRUE(std::isinf(continuous->upper_limits()[0]));
  EXPECT_MATRIX_NEAR(continuous->joints()[0].axis, Eigen::Vector3d::UnitZ(), 0.0);  // normalised

  StatusOr<KinematicModel> prismatic = ParseUrdfModel(
      TwoLinks("prismatic", "<limit lower=\"0\" upper=\"0.3\" effort=\"1\" velocity=\"0.5\"/>"));
  ASSERT_TRUE(prismatic.ok()) << prismatic.status().ToString();
  JointVector q(1);
  q << 0.2;
  EXPECT_MATRIX_NEAR(prismatic->FlangePose(q).translation(), Eigen::Vector3d(0, 0, 0.7), 1e-15);
  EXPECT_DOUBLE_EQ(prismatic->max_velocities()[0], 0.5);
}

TEST(UrdfModel, ClearErrorsForBadInput) {
  EXPECT_THAT(ParseUrdfModel("<robot name=\"r\"><link name=\"a\"></robot>").status().message(),
              HasSubstr("malformed URDF"));
  EXPECT_THAT(ParseUrdfModel("not xml at all").status().message(), HasSubstr("malformed URDF"));
  EXPECT_THAT(LoadUrdfModel(kIrb120Urdf, "base_link", "flange").status().message(),
              HasSubstr("no link 'flange' (links: base, base_link, link_1"));
  EXPECT_THAT(LoadUrdfModel(kIrb120Urdf, "link_4", "link_2").status().message(),
              HasSubstr("link 'link_2' is not below link 'link_4'"));
  EXPECT_EQ(LoadUrdfModel("/nonexistent/robot.urdf").status().code(), StatusCode::kNotFound);
  EXPECT_THAT(ParseUrdfModel(TwoLinks("floating", "")).status().message(),
              HasSubstr("floating or planar"));
  EXPECT_THAT(ParseUrdfModel(TwoLinks("revolute", "")).status().message(),
              HasSubstr("malformed URDF"));  // urdfdom requires <limit> for revolute joints
  EXPECT_THAT(ParseUrdfModel(TwoLinks("fixed", "")).status().message(),
              HasSubstr("no movable joints"));
  EXPECT_THAT(
      ParseUrdfModel(
          Wrap("<link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>"
               "<joint name=\"j1\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>"
               "<joint name=\"j2\" type=\"fixed\"><parent link=\"a\"/><child link=\"c\"/></joint>"))
          .status()
          .message(),
      HasSubstr("2 leaf links (b, c)"));
}

// 60,000 nested links overflowed the stack in TinyXML (SIGSEGV).
const std::string kDeepUrdf = Wrap(Repeat("<link name=\"a\">", 60000) + Repeat("</link>", 60000));

TEST(UrdfModel, RefusesDeepNestingBeforeTinyXmlSeesIt) {
  EXPECT_EQ(ParseUrdfModel(kDeepUrdf).status().message(),
            "nesting depth 60001 exceeds the limit of 64 (XML elements); refused before parsing");
  testing::TempDir dir;
  const std::string path = dir.Write("deep.urdf", kDeepUrdf);
  for (const Status& status : {LoadUrdfModel(path).status(), LoadRobotModel(path).status()}) {
    EXPECT_EQ(status.code(), StatusCode::kParseError);
    EXPECT_THAT(status.message(),
                HasSubstr(path + ": nesting depth 60001 exceeds the limit of 64"));
  }
  // Nesting at the limit is left to urdfdom, which reports its own error.
  EXPECT_THAT(ParseUrdfModel(Wrap(Repeat("<a>", 63) + Repeat("</a>", 63))).status().message(),
              HasSubstr("malformed URDF"));
}

TEST(UrdfModel, RefusesAFileOverTheSizeLimit) {
  testing::TempDir dir;
  const std::string path =
      dir.Write("big.urdf", TwoLinks("continuous", "") + std::string(kMaxInputFileBytes, ' '));
  EXPECT_THAT(LoadUrdfModel(path).status().message(),
              HasSubstr(path + ": 16777391 bytes exceeds the limit of 16777216 bytes (16 MiB)"));
}

std::string Limit(const std::string& lower, const std::string& upper, const std::string& velocity) {
  return "<limit lower=\"" + lower + "\" upper=\"" + upper + "\" effort=\"1\" velocity=\"" +
         velocity + "\"/>";
}

TEST(UrdfModel, RefusesImplausibleLimitsNamingTheJointAndTheRange) {
  auto error = [](const std::string& type, const std::string& limit) {
    return ParseUrdfModel(TwoLinks(type, limit)).status().message();
  };
  EXPECT_TRUE(ParseUrdfModel(TwoLinks("revolute", Limit("-100", "100", "100"))).ok());
  EXPECT_EQ(error("revolute", Limit("-2147483648", "1", "1")),
            "joint 'j': <limit lower> = -2147483648 is outside [-100, 100] (rad, about 16 turns)");
  EXPECT_EQ(error("prismatic", Limit("0", "1e9", "1")),
            "joint 'j': <limit upper> = 1000000000 is outside [-100, 100] (m)");
  EXPECT_EQ(error("revolute", "<limit effort=\"1\" velocity=\"1\"/>"),
            "joint 'j': <limit lower> = 0 must be below upper = 0 (a joint that cannot move; "
            "urdfdom reads a missing lower or upper as 0)");
  EXPECT_THAT(error("revolute", Limit("1", "-1", "1")), HasSubstr("lower> = 1 must be below"));
  EXPECT_EQ(error("revolute", Limit("-1", "1", "-2")),
            "joint 'j': <limit velocity> = -2 is outside (0, 100] (rad/s; 0 means unknown)");
  EXPECT_EQ(
      error("continuous", Limit("0", "0", "1e9")),
      "joint 'j': <limit velocity> = 1000000000 is outside (0, 100] (rad/s; 0 means unknown)");
  EXPECT_EQ(error("prismatic", Limit("0", "1", "25")),
            "joint 'j': <limit velocity> = 25 is outside (0, 20] (m/s; 0 means unknown)");
  // Velocity 0 is URDF's "unknown": no velocity limit.
  EXPECT_TRUE(std::isinf(
      ParseUrdfModel(TwoLinks("revolute", Limit("-1", "1", "0"))).value().max_velocities()[0]));
}

TEST(UrdfModel, RefusesAJointOriginFarFromItsParent) {
  const std::string urdf = Wrap(
      "<link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"continuous\">"
      "<parent link=\"a\"/><child link=\"b\"/><origin xyz=\"0 6e6 8e6\"/></joint>");
  EXPECT_EQ(ParseUrdfModel(urdf).status().message(),
            "joint 'j': <origin xyz> = (0 6000000 8000000) is 10000000 m from its parent link, "
            "outside [0, 100] m");
}

TEST(UrdfModel, AJointWhoseParentIsItsChildIsAnError) {
  // Found by fuzz/urdf_fuzzer.cc (fuzz/corpus/urdf/self_parent.urdf):
  // urdfdom accepts the joint j1 from link a to link a, off the tree of the
  // root base_link, and the walk from the tip tool0 up to the base went
  // round a for ever.
  const std::string xml = Wrap(
      "<link name=\"base_link\"/><link name=\"a\"/><link name=\"tool0\"/>"
      "<joint name=\"j1\" type=\"continuous\"><parent link=\"a\"/><child link=\"a\"/></joint>"
      "<joint name=\"j2\" type=\"fixed\"><parent link=\"a\"/><child link=\"tool0\"/></joint>");
  EXPECT_THAT(ParseUrdfModel(xml).status().message(),
              HasSubstr("link 'tool0' is not below link 'base_link'"));
}

}  // namespace
}  // namespace vilc
