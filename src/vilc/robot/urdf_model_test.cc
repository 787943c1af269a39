#include "vilc/robot/urdf_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include <fmt/format.h>

#include "vilc/robot/irb120.h"
#include "vilc/robot/robot_test_util.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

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
