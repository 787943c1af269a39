// The ros drivers without a ROS graph: the trajectory of a run against
// hand-computed times, the settings, and the checks made before anything
// connects. ros_node_test.cc runs them against a ROS master.
#include "vilc/drivers/ros_driver.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "vilc/drivers/ros_messages.h"
#include "vilc/robot/rig.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

// s: the points are stored in ns, the moves made 1e-9 longer than needed.
constexpr double kTimeTolerance = 3e-9;

JointVector Joints(std::initializer_list<double> values) {
  JointVector q(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double v : values) {
    q[i++] = v;
  }
  return q;
}

Rig Irb120() { return LoadRig(VILC_SOURCE_DIR "/configs/rigs/irb120_photonfocus.yaml").value(); }

TEST(RosTrajectory, MoveTimesFollowTheSlowestJointAtTheSpeedOverride) {
  RosRobotOptions o;
  o.dwell_s = 0.5;
  o.min_move_s = 0.2;
  const JointVector vmax = Joints({1.0, 2.0});
  const JointVector start = Joints({0.0, 0.0});
  // Move 0: joint 1 turns 0.3 rad at 0.5 x 1 rad/s: T = 1.5 * 0.3 / 0.5 = 0.9 s.
  // Move 1: 0.01 rad, T = 0.03 s < min_move_s: 0.2 s.
  const std::vector<JointVector> u = {Joints({0.3, 0.2}), Joints({0.3, 0.21})};
  const RosRunTrajectory t = PlanRosTrajectory(start, u, {"a", "b"}, vmax, 0.5, o);
  ASSERT_EQ(t.message.points.size(), 4U);
  EXPECT_NEAR(t.arrival_s[0], 0.9, kTimeTolerance);
  EXPECT_NEAR(t.dwell_end_s[0], 1.4, kTimeTolerance);
  EXPECT_NEAR(t.arrival_s[1], 1.6, kTimeTolerance);
  EXPECT_NEAR(t.dwell_end_s[1], 2.1, kTimeTolerance);
  const double times[] = {0.9, 1.4, 1.6, 2.1};
  for (size_t i = 0; i < 4; ++i) {
    const rosbag_io::TrajectoryPoint& p = t.message.points[i];
    EXPECT_NEAR(static_cast<double>(p.time_from_start_ns) * 1e-9, times[i], kTimeTolerance);
    EXPECT_EQ(p.positions, (std::vector<double>{u[i / 2][0], u[i / 2][1]}));
    EXPECT_EQ(p.velocities, (std::vector<double>{0.0, 0.0}));
  }
  // The cubic's peak 1.5 du / T: joint 1 at exactly 0.5 rad/s (its speed
  // override share), joint 2 at 1.5 * 0.2 / 0.9.
  EXPECT_NEAR(t.peak_speed[0], 0.5, 1e-8);
  EXPECT_LE(t.peak_speed[0], 0.5);
  EXPECT_NEAR(t.peak_speed[1], 1.5 * 0.2 / 0.9, 1e-8);
  EXPECT_EQ(t.message.names, (std::vector<std::string>{"a", "b"}));
}

TEST(RosDriverSettings, ReadTopicsNamesAndNumbers) {
  DriverConfig c{"ros",
                 {{"trajectory_topic", "/pos_joint_traj_controller/command"},
                  {"joint_names", "shoulder_pan_joint, shoulder_lift_joint"},
                  {"dwell_s", "0.8"},
                  {"master_uri", "http://10.0.0.2:11311/"}}};
  const RosRobotOptions o = RosRobotOptionsFromSettings(c).value();
  EXPECT_EQ(o.trajectory_topic, "/pos_joint_traj_controller/command");
  EXPECT_EQ(o.joint_names, (std::vector<std::string>{"shoulder_pan_joint", "shoulder_lift_joint"}));
  EXPECT_DOUBLE_EQ(o.dwell_s, 0.8);
  EXPECT_EQ(o.node.master_uri, "http://10.0.0.2:11311/");
  EXPECT_THAT(RosRobotOptionsFromSettings({"ros", {{"dwel_s", "1"}}}).status().message(),
              HasSubstr("no setting 'dwel_s'"));
  EXPECT_THAT(RosRobotOptionsFromSettings({"ros", {{"dwell_s", "-1"}}}).status().message(),
              HasSubstr("'dwell_s' must be a number >= 0"));
  EXPECT_THAT(RosRobotOptionsFromSettings({"ros", {{"dwell_s", "0"}}}).status().message(),
              HasSubstr("must be > 0"));
  EXPECT_THAT(RosCameraOptionsFromSettings({"ros", {{"image_topic", ""}}}).status().message(),
              HasSubstr("'image_topic' must name a topic"));
  EXPECT_EQ(RosRobotOptionsFromSettings({"ros", {{"joint_states_topic", ""}}}).status().message(),
            "robot: 'joint_states_topic' must name a topic");
  EXPECT_EQ(RosCameraOptionsFromSettings({"ros", {{"true_pose_topic", "/t"}}})->true_pose_topic,
            "/t");
}

// A camera_info from a topic or a bag gets the checks of a camera file.
TEST(RosCameraInfo, DistortionAndIntrinsicsAreChecked) {
  rosbag_io::CameraInfoMessage m;
  m.width = 640;
  m.height = 480;
  m.distortion_model = "plumb_bob";
  m.d = {-0.2, 0.05, 0.001, -0.0003, 0.1};
  m.k = {535.9, 0, 342.3, 0, 535.9, 235.6, 0, 0, 1};
  m.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.p = {535.9, 0, 342.3, 0, 0, 535.9, 235.6, 0, 0, 0, 1, 0};
  StatusOr<CameraInfo> info = RosCameraInfoOf(m, "/camera/camera_info");
  ASSERT_TRUE(info.ok()) << info.status().message();
  EXPECT_EQ(info->camera.distortion.k3, 0.1);
  m.d = {-0.2, 0.05, 0.001, -0.0003, 0.1, 0, 0, 0};  // rational terms 0: the same camera
  EXPECT_TRUE(RosCameraInfoOf(m, "/c").ok());
  m.d[6] = 0.3;  // a term plumb_bob cannot hold was dropped before
  EXPECT_EQ(RosCameraInfoOf(m, "/c").status().message(),
            "/c: 8 distortion coefficients (plumb_bob has 5; more only when 0)");
  m.d = {-0.2, 0.05, 0.001, -0.0003, 1e6};
  EXPECT_EQ(RosCameraInfoOf(m, "/c").status().message(),
            "/c: distortion_coefficients: k3 = 1000000 is outside the accepted range [-1000, "
            "1000] (a real lens' radial distortion)");
}

TEST(RosRobotDriverChecks, RefusesBeforeConnecting) {
  const Rig rig = Irb120();
  RosRobotOptions o;
  o.joint_names = {"j1", "j2"};
  EXPECT_THAT(RosRobotDriver::Create(o, rig.robot, 0.5).status().message(),
              HasSubstr("joint_names lists 2 joints, the robot has 6"));
  o.joint_names.clear();
  o.node.master_uri = "http://127.0.0.1:1/";  // nothing there: must not be reached
  std::unique_ptr<RosRobotDriver> driver = RosRobotDriver::Create(o, rig.robot, 0.5).value();
  JointVector outside = JointVector::Zero(6);
  outside[2] = rig.robot.upper_limits()[2] + 0.1;
  const RunPlan plan{1, {JointVector::Zero(6), outside}, ""};
  const StatusOr<std::optional<RobotMotion>> refused = driver->Execute(plan);
  ASSERT_FALSE(refused.ok());
  EXPECT_THAT(refused.status().message(), HasSubstr("waypoint 1, joint 3"));
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
}

TEST(RosRobotDriverChecks, DryRunWritesTheTrajectoryAndItsChecks) {
  const Rig rig = Irb120();
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vilc_ros_dry_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::unique_ptr<RosRobotDriver> driver = RosRobotDriver::Create({}, rig.robot, 0.5).value();
  const JointVector q0 = JointVector::Zero(6);
  JointVector q1 = q0;
  q1[0] = 0.4;
  const Status ok = driver->DryRun({0, {q0, q1}, dir.string()});
  ASSERT_TRUE(ok.ok()) << ok.ToString();
  const nlohmann::json t = nlohmann::json::parse(std::ifstream(dir / "trajectory.json"));
  EXPECT_TRUE(t["checks"]["passed"].get<bool>());
  ASSERT_EQ(t["points"].size(), 4U);
  // From q0 (the first waypoint): move 0 is the minimum, move 1 turns joint 1
  // by 0.4 rad at half its velocity limit.
  const double move1 = 1.5 * 0.4 / (0.5 * rig.robot.max_velocities()[0]);
  EXPECT_NEAR(t["points"][2]["time_from_start"].get<double>(), 0.2 + 0.5 + move1, 1e-8);
  q1[0] = rig.robot.lower_limits()[0] - 0.1;
  EXPECT_THAT(driver->DryRun({0, {q0, q1}, dir.string()}).message(), HasSubstr("waypoint 1"));
  const nlohmann::json refused = nlohmann::json::parse(std::ifstream(dir / "trajectory.json"));
  EXPECT_FALSE(refused["checks"]["passed"].get<bool>());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vilc
