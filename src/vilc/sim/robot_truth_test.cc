#include "vilc/sim/robot_truth.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vilc/geometry/so3.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/options_testing.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// Camera 0.1 m out along the flange z axis, looking along it.
const Pose kFlangeFromCamera = PoseFromPositionRotationVector({0, 0, 0.1}, {0, 0, 0});

RobotTruth MakeTruth(RobotTruthOptions options) {
  StatusOr<RobotTruth> truth = RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(),
                                                  kFlangeFromCamera, std::move(options));
  VILC_CHECK(truth.ok(), "{}", truth.status().ToString());
  return std::move(truth).value();
}

JointVector Q(std::initializer_list<double> values) {
  JointVector q(static_cast<int>(values.size()));
  int i = 0;
  for (double v : values) {
    q[i++] = v;
  }
  return q;
}

JointTrajectory ThesisTrajectory(double speed) {
  const KinematicModel robot = Irb120Model();
  TimingOptions timing;
  timing.speed_override = speed;
  return *TimeParameterize(MakeThesisPath(robot)->joints, robot.max_velocities(),
                           Irb120NominalAccelerationLimits(), timing);
}

TEST(RobotTruth, WithoutErrorsTheCameraIsWhereTheModelSays) {
  const RobotTruth truth = MakeTruth({});
  const KinematicModel robot = Irb120Model();
  const JointTrajectory trajectory = ThesisTrajectory(0.2);
  const std::vector<SimulatedWaypoint> run = truth.Execute(trajectory, 3);
  ASSERT_EQ(run.size(), 23u);
  for (size_t i = 0; i < run.size(); ++i) {
    const JointVector& q = trajectory.waypoints()[i].position;
    EXPECT_DOUBLE_EQ(run[i].time, trajectory.waypoints()[i].time);
    EXPECT_MATRIX_NEAR(run[i].measured_joints, q, 1e-12);
    EXPECT_MATRIX_NEAR(run[i].world_from_camera.matrix(),
                       (robot.FlangePose(q) * kFlangeFromCamera).matrix(), 1e-12);
  }
}

TEST(RobotTruth, JointOffsetsAndLinkLengths) {
  RobotTruthOptions options;
  options.dh.joint_offset = Q({0.01, -0.02, 0.0, 0.0, 0.005, 0.0});
  options.dh.a = Q({0.0, 0.003, 0.0, 0.0, 0.0, 0.0});
  const RobotTruth truth = MakeTruth(options);
  const KinematicModel robot = Irb120Model();
  // At q = 0 the upper arm is vertical, so a 3 mm longer a_2 raises the
  // flange by 3 mm; the joint offsets act as commanded-joint offsets.
  const JointVector q = Q({0.1, 0.2, -0.3, 0.4, 0.5, 0.6});
  std::vector<DhRow> longer = Irb120DhTable();
  longer[1].a += 0.003;
  const KinematicModel longer_arm =
      *KinematicModel::FromDh("x", longer, DhConvention::kStandard, Irb120JointLimits());
  EXPECT_MATRIX_NEAR(truth.TrueFlangePose(q).matrix(),
                     longer_arm.FlangePose(q + options.dh.joint_offset).matrix(), 1e-15);
  RobotTruthOptions lengths_only;
  lengths_only.dh.a = options.dh.a;
  EXPECT_MATRIX_NEAR(MakeTruth(lengths_only).TrueFlangePose(JointVector::Zero(6)).translation() -
                         robot.FlangePose(JointVector::Zero(6)).translation(),
                     Eigen::Vector3d(0, 0, 0.003), 1e-15);
}

TEST(RobotTruth, JointElasticityOfAMassAtTheFlange) {
  // 2 kg at the flange only, arm at q = 0: the flange is 0.374 m in front of
  // axes 2 and 3 and 0.072 m in front of axis 5, so gravity turns them
  // (positive about +y tips the arm down) by m g r / k.
  RobotTruthOptions options;
  options.link_masses = Q({0, 0, 0, 0, 0, 2.0});
  options.joint_stiffness = Q({1e4, 2e4, 1e4, 5e3, 5e3, 5e3});
  const RobotTruth truth = MakeTruth(options);
  const JointVector deflection = truth.JointDeflection(JointVector::Zero(6));
  const double mg = 2.0 * kGravity;
  EXPECT_MATRIX_NEAR(deflection, Q({0, mg * 0.374 / 2e4, mg * 0.374 / 1e4, 0, mg * 0.072 / 5e3, 0}),
                     1e-9);
  EXPECT_LT(truth.TrueFlangePose(JointVector::Zero(6)).translation().z(), 0.63);
}

TEST(RobotTruth, StaticMountSagMatchesTheCantileverFormula) {
  RobotTruthOptions options;
  options.mount.camera_mass = 0.5;
  options.mount.lever = 0.1;
  options.mount.linear_stiffness = 2e3;
  options.mount.rotational_stiffness = 50.0;
  const RobotTruth truth = MakeTruth(options);
  // Flange at q = 0: its z axis (the lever) is horizontal (+x), its x axis
  // points down, so all of gravity is across the lever.
  const Pose flange = Irb120Model().FlangePose(JointVector::Zero(6));
  const Pose camera = truth.WorldFromCamera(flange, Eigen::Vector3d::Zero(), 0);
  const double dt = 0.5 * kGravity / 2e3;
  const double dphi = 0.5 * 0.1 * kGravity / 50.0;
  // The camera tips down by dphi about world y and drops by dt plus the lever
  // swing L sin(dphi); it moves back by L (1 - cos(dphi)).
  EXPECT_NEAR(RotationAngle(camera.linear() * (flange * kFlangeFromCamera).linear().transpose()),
              dphi, 1e-12);
  const Eigen::Vector3d expected =
      flange.translation() + Eigen::Vector3d(0.1 * std::cos(dphi), 0, -dt - 0.1 * std::sin(dphi));
  EXPECT_MATRIX_NEAR(camera.translation(), expected, 1e-12);
  // A lever pointing straight down feels no torque and no lateral force.
  const Pose down = MakePose(ExpSO3(Eigen::Vector3d(0, std::numbers::pi / 2, 0)) * flange.linear(),
                             flange.translation());
  ASSERT_NEAR((down.linear() * Eigen::Vector3d::UnitZ()).z(), -1.0, 1e-12);
  EXPECT_MATRIX_NEAR(truth.WorldFromCamera(down, Eigen::Vector3d::Zero(), 0).matrix(),
                     (down * kFlangeFromCamera).matrix(), 1e-12);
}

TEST(RobotTruth, CreepGrowsLogarithmicallyAcrossRuns) {
  RobotTruthOptions options;
  options.mount.camera_mass = 0.5;
  options.mount.rotational_stiffness = 50.0;
  options.mount.creep = 0.5;
  options.mount.creep_time_constant = 10.0;
  const RobotTruth truth = MakeTruth(options);
  const Pose flange = Irb120Model().FlangePose(JointVector::Zero(6));
  const auto sag = [&](int run) {
    const Pose c = truth.WorldFromCamera(flange, Eigen::Vector3d::Zero(), run);
    return RotationAngle(c.linear() * (flange * kFlangeFromCamera).linear().transpose());
  };
  EXPECT_NEAR(sag(10) / sag(0), 1.0 + 0.5 * std::log(2.0), 1e-9);
  EXPECT_NEAR(sag(200) / sag(0), 1.0 + 0.5 * std::log(21.0), 1e-9);
}

TEST(RobotTruth, DynamicDeflectionFollowsTheSpecificForce) {
  RobotTruthOptions options;
  options.mount.camera_mass = 0.5;
  options.mount.linear_stiffness = 2e3;
  options.mount.dynamic = true;
  const RobotTruth truth = MakeTruth(options);
  const Pose flange = Irb120Model().FlangePose(JointVector::Zero(6));
  const Pose rigid = flange * kFlangeFromCamera;
  const auto drop = [&](const Eigen::Vector3d& a) {
    return rigid.translation().z() - truth.WorldFromCamera(flange, a, 0).translation().z();
  };
  const double static_drop = drop(Eigen::Vector3d::Zero());
  // Accelerating up at g doubles the load; free fall removes it.
  EXPECT_NEAR(drop(Eigen::Vector3d(0, 0, kGravity)), 2.0 * static_drop, 1e-6 * static_drop);
  EXPECT_NEAR(drop(Eigen::Vector3d(0, 0, -kGravity)), 0.0, 1e-15);
}

// The camera acceleration of the dynamic load, inside Execute(), against an
// independent central difference of the nominal camera position along the
// trajectory (step 1e-4 s instead of the model's 1e-3 s).
TEST(RobotTruth, ExecutedDynamicDeflectionUsesTheCameraAcceleration) {
  RobotTruthOptions options;
  options.mount.camera_mass = 0.5;
  options.mount.linear_stiffness = 1e3;
  options.mount.rotational_stiffness = 5.0;
  options.mount.dynamic = true;
  const RobotTruth truth = MakeTruth(options);
  const JointTrajectory trajectory = ThesisTrajectory(0.4);
  const KinematicModel robot = Irb120Model();
  const auto camera_position = [&](double t) -> Eigen::Vector3d {
    return (robot.FlangePose(trajectory.Sample(t).position) * kFlangeFromCamera).translation();
  };
  const std::vector<SimulatedWaypoint> run = truth.Execute(trajectory, 0);
  double largest_acceleration = 0.0;
  double largest_dynamic_effect = 0.0;
  for (size_t i = 1; i + 1 < run.size(); ++i) {
    const double t = run[i].time;
    const double h = 1e-4;
    const Eigen::Vector3d a =
        (camera_position(t + h) - 2.0 * camera_position(t) + camera_position(t - h)) / (h * h);
    largest_acceleration = std::max(largest_acceleration, a.norm());
    const Pose expected =
        truth.WorldFromCamera(robot.FlangePose(trajectory.Sample(t).position), a, 0);
    // The two finite differences differ by up to ~3e-3 m/s^2 where the
    // piecewise quintic's jerk jumps (at the waypoints), times the rotational
    // compliance m L / k = 5e-3 rad / (m/s^2): 2e-5. The dynamic term itself
    // is about 80 times larger (checked below).
    EXPECT_MATRIX_NEAR(run[i].world_from_camera.matrix(), expected.matrix(), 5e-5)
        << "waypoint " << i;
    const Pose without_dynamics = truth.WorldFromCamera(
        robot.FlangePose(trajectory.Sample(t).position), Eigen::Vector3d::Zero(), 0);
    largest_dynamic_effect =
        std::max(largest_dynamic_effect,
                 (without_dynamics.matrix() - expected.matrix()).cwiseAbs().maxCoeff());
    EXPECT_MATRIX_NEAR(truth.CameraPoseAt(trajectory, t, 0).matrix(),
                       run[i].world_from_camera.matrix(), 1e-15);
  }
  EXPECT_GT(largest_acceleration, 0.5);  // the turns of the path at 40 % are dynamic
  EXPECT_GT(largest_dynamic_effect, 2e-3);
}

// The flexible connection's static offset: the camera sits at
// flange * offset * flange_from_camera when the mount has no mass.
TEST(RobotTruth, MountOffsetMovesTheCameraRigidly) {
  RobotTruthOptions options;
  options.mount.offset = PoseFromPositionRotationVector({0.005, 0.0, -0.06}, {0.0, 0.16, 0.0});
  const RobotTruth truth = MakeTruth(options);
  const Pose flange = Irb120Model().FlangePose(Q({0.1, -0.2, 0.3, 0.4, 0.5, 0.6}));
  EXPECT_MATRIX_NEAR(truth.WorldFromCamera(flange, Eigen::Vector3d::Zero(), 3).matrix(),
                     (flange * options.mount.offset * kFlangeFromCamera).matrix(), 1e-15);
  options.mount.offset.linear() *= 1.01;  // not a rotation
  EXPECT_FALSE(
      RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(), kFlangeFromCamera, options).ok());
}

TEST(RobotTruth, TriggerLatencyJitterAndEncoderNoise) {
  const JointTrajectory trajectory = ThesisTrajectory(0.4);
  RobotTruthOptions late;
  late.trigger_latency = 0.01;
  const std::vector<SimulatedWaypoint> shifted = MakeTruth(late).Execute(trajectory, 1);
  const KinematicModel robot = Irb120Model();
  for (size_t i = 1; i + 1 < shifted.size(); ++i) {
    const double t = trajectory.waypoints()[i].time + 0.01;
    EXPECT_NEAR(shifted[i].time, t, 1e-12);
    EXPECT_MATRIX_NEAR(
        shifted[i].world_from_camera.matrix(),
        (robot.FlangePose(trajectory.Sample(t).position) * kFlangeFromCamera).matrix(), 1e-12);
  }
  RobotTruthOptions noisy;
  noisy.trigger_jitter = 0.002;
  noisy.encoder_noise = 1e-4;
  noisy.seed = 7;
  const RobotTruth truth = MakeTruth(noisy);
  double time_sq = 0.0;
  double joint_sq = 0.0;
  int time_count = 0;
  int joint_count = 0;
  for (int run = 0; run < 100; ++run) {
    const std::vector<SimulatedWaypoint> rec = truth.Execute(trajectory, run);
    for (size_t i = 1; i + 1 < rec.size(); ++i) {  // the ends are clamped to [0, T]
      const double dt = rec[i].time - trajectory.waypoints()[i].time;
      time_sq += dt * dt;
      ++time_count;
      const JointVector dq = rec[i].measured_joints - trajectory.Sample(rec[i].time).position;
      joint_sq += dq.squaredNorm();
      joint_count += 6;
    }
  }
  EXPECT_NEAR(std::sqrt(time_sq / time_count), 0.002, 0.0002);
  EXPECT_NEAR(std::sqrt(joint_sq / joint_count), 1e-4, 1e-5);
  // Same seed and run: identical; another run: different.
  EXPECT_EQ(truth.Execute(trajectory, 5)[3].time, truth.Execute(trajectory, 5)[3].time);
  EXPECT_NE(truth.Execute(trajectory, 5)[3].time, truth.Execute(trajectory, 6)[3].time);
}

TEST(RobotTruth, RejectsBadParameters) {
  RobotTruthOptions wrong_size;
  wrong_size.dh.a = Q({0.0, 0.0});
  EXPECT_THAT(
      RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(), kFlangeFromCamera, wrong_size)
          .status()
          .message(),
      HasSubstr("dh.a has 2 values for 6 joints"));
  RobotTruthOptions half_elastic;
  half_elastic.joint_stiffness = Q({1, 1, 1, 1, 1, 1});
  EXPECT_THAT(
      RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(), kFlangeFromCamera, half_elastic)
          .status()
          .message(),
      HasSubstr("joint_stiffness and link_masses"));
  RobotTruthOptions soft;
  soft.mount.linear_stiffness = 0.0;
  EXPECT_FALSE(
      RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(), kFlangeFromCamera, soft).ok());
}

TEST(DhErrors, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<DhErrors>({
      {[](auto& o) {
         o.joint_offset = Q({0.0, NAN});
       },
       "joint_offset must be finite"},
      {[](auto& o) { o.a = Q({INFINITY}); }, "a must be finite"},
      {[](auto& o) {
         o.d = Q({0.0, 0.0, -INFINITY});
       },
       "d must be finite"},
  });
}

TEST(MountCompliance, ValidateNamesTheBadField) {
  testing::ExpectValidateMessages<MountCompliance>({
      {[](auto& o) { o.camera_mass = -0.5; }, "camera_mass must be >= 0, got -0.5"},
      {[](auto& o) { o.lever = NAN; }, "lever must be finite, got nan"},
      {[](auto& o) { o.linear_stiffness = 0.0; }, "linear_stiffness must be > 0, got 0"},
      {[](auto& o) { o.rotational_stiffness = -1.4; },
       "rotational_stiffness must be > 0, got -1.4"},
      {[](auto& o) { o.creep = -0.1; }, "creep must be >= 0, got -0.1"},
      {[](auto& o) { o.creep_time_constant = 0.0; }, "creep_time_constant must be > 0, got 0"},
      {[](auto& o) { o.offset.linear() *= 1.01; }, "offset must be a rigid transform"},
  });
}

// A bad field of a part is named with the part's field; RobotTruth::Create
// returns the same status.
TEST(RobotTruthOptions, ValidateNamesThePathOfTheBadField) {
  const testing::SpoiledOptions<RobotTruthOptions> cases = {
      {[](auto& o) {
         o.dh.a = Q({0, 0, 0, NAN, 0, 0});
       },
       "dh: a must be finite"},
      {[](auto& o) {
         o.joint_stiffness = Q({1, 1, 1, 1, 1, INFINITY});
       },
       "joint_stiffness must be finite"},
      {[](auto& o) {
         o.joint_stiffness = Q({1, 1, 1, 1, 1, 1});
         o.link_masses = Q({1, 1, 1, 1, 1, -1});
       },
       "joint elasticity needs positive joint_stiffness and link_masses >= 0, both or neither"},
      {[](auto& o) { o.mount.creep_time_constant = -10.0; },
       "mount: creep_time_constant must be > 0, got -10"},
      {[](auto& o) { o.trigger_latency = INFINITY; }, "trigger_latency must be finite, got inf"},
      {[](auto& o) { o.trigger_jitter = -0.001; }, "trigger_jitter must be >= 0, got -0.001"},
      {[](auto& o) { o.encoder_noise = NAN; }, "encoder_noise must be >= 0, got nan"},
  };
  testing::ExpectValidateMessages(cases);
  for (const auto& [spoil, message] : cases) {
    RobotTruthOptions options;
    spoil(options);
    EXPECT_EQ(RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(), kFlangeFromCamera, options)
                  .status()
                  .message(),
              message);
  }
}

}  // namespace
}  // namespace vilc
