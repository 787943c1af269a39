#pragma once

// A robot and a camera on a ROS 1 graph (docs/ros.md), as the thesis cell
// ran them (thesis 3.3): the robot behind a trajectory controller, the
// camera behind a camera driver (camera_aravis).
//
//   robot:
//     driver: ros
//     trajectory_topic: /arm_controller/command   # trajectory_msgs/JointTrajectory
//     joint_states_topic: /joint_states
//     joint_names: joint_1,joint_2,...            # default: the rig's
//     dwell_s: 0.5            # the robot stands at each waypoint this long
//     min_move_s: 0.2         # the shortest move between two waypoints
//     reach_tolerance: 0.001  # rad: at the waypoint
//     settle_velocity: 0.001  # rad/s: standing still
//     speed_cap: 0.5          # the largest speed override sent
//     limit_margin: 0         # rad kept inside the joint limits
//     timeout_s: 5            # for the controller, a joint state, a waypoint's arrival
//     master_uri: http://127.0.0.1:11311/   # default: ROS_MASTER_URI
//   camera:
//     driver: ros
//     image_topic: /camera/image_raw
//     camera_info_topic: /camera/camera_info
//     true_pose_topic: ""     # simulation only: the true camera poses (metrics)
//     timeout_s: 2            # for the frame after a waypoint is reached
//
// A run is one JointTrajectory (the input of ros_control's
// joint_trajectory_controller): for waypoint k an arrival point a_k and a
// dwell point a_k + dwell_s at u_k, both with zero velocity, so the robot
// stops and stands at every waypoint (stop and shoot, thesis 3.1.3). Move
// k takes T_k = max(min_move_s, 1.5 max_i |du_i| / (speed vmax_i)): the
// cubic a controller interpolates between two points at rest peaks at
// 1.5 du / T, which stays within the speed override of each joint's limit
// (CommandGuard checks it, with the waypoints, before anything is sent).
//
// Waypoint k is reached at the first /joint_states message within
// reach_tolerance of u_k with every |velocity| below settle_velocity (or,
// with no velocities, standing within reach_tolerance of the previous
// message); its arrival time is reported to the camera, which takes the
// first frame stamped at or after it (the software trigger of the thesis).
// The joints recorded are those of the last message when the frame is in;
// the robot must still stand there, else the run fails (dwell_s too short
// for the camera). A waypoint not reached within timeout_s of its planned
// arrival, a controller that does not subscribe, no joint states or no
// frames fail the run with a Status naming the topic and the waypoint.

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "vilc/drivers/command_guard.h"
#include "vilc/drivers/driver.h"
#include "vilc/drivers/ros_bag_io.h"
#include "vilc/robot/kinematic_model.h"
#include "vilc/session/experiment_config.h"

namespace vilc {

namespace ros_io {
class Link;
}

// The node the drivers (and `vilc ros`) join.
struct RosNodeOptions {
  std::string master_uri;  // empty: ROS_MASTER_URI
  std::string node_name = "vilc";
  double connect_timeout_s = 5.0;
};

// The process' ROS node (ros_link.h: one per process).
StatusOr<std::shared_ptr<ros_io::Link>> ConnectRos(const RosNodeOptions& options);

struct RosRobotOptions {
  RosNodeOptions node;
  std::string trajectory_topic = "/arm_controller/command";
  std::string joint_states_topic = "/joint_states";
  std::vector<std::string> joint_names;  // empty: the rig's
  double dwell_s = 0.5;
  double min_move_s = 0.2;
  double reach_tolerance = 1e-3;  // rad
  double settle_velocity = 1e-3;  // rad/s
  double speed_cap = 0.5;
  double limit_margin = 0.0;  // rad
  double timeout_s = 5.0;

  Status Validate() const;
};

struct RosCameraOptions {
  RosNodeOptions node;
  std::string image_topic = "/camera/image_raw";
  std::string camera_info_topic = "/camera/camera_info";
  std::string true_pose_topic;  // empty: none
  double timeout_s = 2.0;

  Status Validate() const;
};

// The `robot:` and `camera:` settings of the ros drivers; unknown keys and
// bad values are errors naming the key.
StatusOr<RosRobotOptions> RosRobotOptionsFromSettings(const DriverConfig& config);
StatusOr<RosCameraOptions> RosCameraOptionsFromSettings(const DriverConfig& config);

// The trajectory of a run (see the top): `start` is where the robot stands.
struct RosRunTrajectory {
  rosbag_io::JointTrajectoryMessage message;
  std::vector<double> arrival_s;    // a_k, from the start of the trajectory
  std::vector<double> dwell_end_s;  // a_k + dwell_s
  JointVector peak_speed;           // the largest |q_i'| of any move, rad/s
};
RosRunTrajectory PlanRosTrajectory(const JointVector& start,
                                   const std::vector<JointVector>& commanded,
                                   const std::vector<std::string>& joint_names,
                                   const JointVector& max_velocity, double speed,
                                   const RosRobotOptions& options);

// One waypoint's timing, for the latency figures (host ns).
struct RosWaypointTiming {
  int run = 0;
  int waypoint = 0;
  int64_t reached_ns = 0;         // receipt of the joint state that reached it
  int64_t frame_stamp_ns = 0;     // the frame's exposure (its header stamp)
  int64_t frame_received_ns = 0;  // the frame's receipt
};

class RosRobotDriver : public RobotDriver {
 public:
  // `robot`: the nominal model (joint names, limits, velocity limits);
  // `speed`: the speed override of the runs, in (0, 1].
  static StatusOr<std::unique_ptr<RosRobotDriver>> Create(RosRobotOptions options,
                                                          const KinematicModel& robot,
                                                          double speed);
  ~RosRobotDriver() override;

  std::string name() const override { return "ros"; }
  DriverState State() const override;
  StatusOr<std::optional<RobotMotion>> Execute(const RunPlan& plan) override;
  bool ReportsWaypoints() const override { return true; }
  // RUN_DIR/trajectory.json: the message Execute() would publish from the
  // first commanded waypoint, and the command checks.
  Status DryRun(const RunPlan& plan) const override;

  const RosRobotOptions& options() const { return options_; }

 private:
  class Watch;
  RosRobotDriver(RosRobotOptions options, CommandGuard guard, const KinematicModel& robot,
                 double speed);
  Status Connect();
  StatusOr<RosRunTrajectory> Checked(const JointVector& start,
                                     const std::vector<JointVector>& commanded) const;
  // Waits for each waypoint of the published trajectory and reports it.
  StatusOr<RobotMotion> Follow(const RunPlan& plan, const RosRunTrajectory& trajectory,
                               int64_t start_ns, uint64_t after_seq);
  Status Fail(const Status& cause);

  RosRobotOptions options_;
  CommandGuard guard_;
  JointVector max_velocity_;
  double speed_ = 1.0;
  std::shared_ptr<Watch> watch_;
  mutable std::mutex state_mutex_;
  DriverState state_{DriverHealth::kDisconnected, "not connected yet"};
};

class RosCameraDriver : public CameraDriver {
 public:
  // `width` x `height`: the camera model's size, which the frames must have.
  RosCameraDriver(RosCameraOptions options, int width, int height);
  ~RosCameraDriver() override;

  std::string name() const override { return "ros"; }
  DriverState State() const override;
  Status Arm(const RunPlan& plan) override;
  Status OnWaypointReached(int waypoint, int64_t reached_ns) override;
  StatusOr<std::optional<std::vector<cv::Mat>>> Collect(const RunPlan& plan,
                                                        const RobotMotion& motion) override;
  std::vector<StampedPose> TrueCameraPoses(int run) const override;

  // The timing of every waypoint taken so far, in order.
  std::vector<RosWaypointTiming> Timings() const;

 private:
  class Frames;
  Status Connect();
  void CollectTruth();  // (holding mutex_)

  RosCameraOptions options_;
  int width_ = 0;
  int height_ = 0;
  std::shared_ptr<Frames> frames_;
  int run_ = -1;
  std::vector<cv::Mat> images_;
  std::vector<int64_t> frame_stamps_;  // of each waypoint's frame
  std::vector<StampedPose> true_poses_;
  std::vector<RosWaypointTiming> timings_;
  mutable std::mutex mutex_;
};

}  // namespace vilc
