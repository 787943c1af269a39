// Forward kinematics and Jacobian of the built-in IRB 120 against
// orocos-kdl, an independent implementation (test-only dependency).

#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <random>

#include <fmt/format.h>

#include "vilc/robot/irb120.h"
#include "vilc/robot/kdl_testing.h"
#include "vilc/robot/robot_test_util.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using testing::Irb120KdlChain;

Eigen::Matrix4d ToEigen(const KDL::Frame& f) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      m(r, c) = f.M(r, c);
    }
    m(r, 3) = f.p(r);
  }
  return m;
}

TEST(KdlReference, ForwardKinematicsAndJacobianOn10000Configurations) {
  const KinematicModel robot = Irb120Model();
  const KDL::Chain chain = Irb120KdlChain();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  KDL::JntArray q_kdl(6);
  KDL::Jacobian J_kdl(6);
  KDL::Frame flange_kdl;
  std::mt19937_64 rng(31);
  double worst_fk = 0.0;
  double worst_jacobian = 0.0;
  for (int trial = 0; trial < 10000; ++trial) {
    const JointVector q = testing::RandomJoints(robot, rng);
    for (int i = 0; i < 6; ++i) {
      q_kdl(i) = q[i];
    }
    ASSERT_EQ(fk.JntToCart(q_kdl, flange_kdl), 0);
    ASSERT_EQ(jac.JntToJac(q_kdl, J_kdl), 0);
    const Eigen::Matrix4d ours = robot.FlangePose(q).matrix();
    const Jacobian J = robot.GeometricJacobian(q);
    worst_fk = std::max(worst_fk, (ours - ToEigen(flange_kdl)).cwiseAbs().maxCoeff());
    worst_jacobian = std::max(worst_jacobian, (J - J_kdl.data).cwiseAbs().maxCoeff());
  }
  RecordProperty("max_fk_difference", fmt::format("{:.3g}", worst_fk));
  RecordProperty("max_jacobian_difference", fmt::format("{:.3g}", worst_jacobian));
  EXPECT_LE(worst_fk, 1e-9);
  EXPECT_LE(worst_jacobian, 1e-9);
}

TEST(KdlReference, EveryLinkFrameMatchesKdlSegments) {
  const KinematicModel robot = Irb120Model();
  const KDL::Chain chain = Irb120KdlChain();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::JntArray q_kdl(6);
  std::mt19937_64 rng(32);
  for (int trial = 0; trial < 1000; ++trial) {
    const JointVector q = testing::RandomJoints(robot, rng);
    for (int i = 0; i < 6; ++i) {
      q_kdl(i) = q[i];
    }
    const std::vector<Pose> links = robot.LinkPoses(q);
    for (int segment = 0; segment < 6; ++segment) {
      KDL::Frame frame;
      ASSERT_EQ(fk.JntToCart(q_kdl, frame, segment + 1), 0);
      EXPECT_MATRIX_NEAR(links[segment].matrix(), ToEigen(frame), 1e-12) << "link " << segment + 1;
    }
  }
}

}  // namespace
}  // namespace vilc
