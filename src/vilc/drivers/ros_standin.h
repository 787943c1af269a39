#pragma once

// The simulated cell on ROS 1 topics (`vilc sim serve --protocol ros`): the
// robot of a scenario's cell as ros_control's joint_trajectory_controller
// and its camera as a camera driver present them, so that vilc's ROS node
// runs a learning session against it without hardware. Topics, messages and
// stamps are those of the ROS conventions (ros_link.h): every stamp is host
// time (system_clock, ns since the epoch).
//
//   subscribes  trajectory_topic  JointTrajectory, one whole run
//               state_topic       String, the node's JSON state ("run")
//   publishes   joint_states_topic                JointState at joint_rate_hz
//               image_topic, camera_info_topic    mono8 Image + CameraInfo at camera_fps
//               true_pose_topic                   PoseStamped, frame "world": the
//                   true world_from_camera of every frame that is a waypoint's
//                   image, stamped as the frame (simulation truth, for metrics)
//
// A trajectory is checked (WaypointsOfTrajectory) and its points grouped
// into waypoints k with arrival a_k and dwell end d_k; a bad one is ignored
// with a message on stderr. Its run index is the "run" of the last state
// received, else the count of trajectories accepted before it (0, 1, ...).
// It is then simulated on the scenario's cell, stop-and-go at the
// scenario's speed override, as the UR stand-in runs a program with blend
// radius 0 (StandInCells::For(override, false)): SimulatedCell::Execute
// gives the joints the controller reports at each waypoint and its image,
// the very images the simulated camera renders for that run of that cell.
// That takes a while (rendering), so the motion starts when it is done:
// the whole timeline shifts by the simulation time (t0 = that instant, or
// the trajectory's header stamp when later). For the thesis scenario (23
// waypoints, 2048x1088) it took 9.5 s for run 0 and 83 s for run 1 on two
// busy cores (load 6.5): one render each in run 0, 8.2 on average in later
// runs, whose soft camera mount moves during the exposure as the cell's
// stop-and-go timing, which has no dwell, starts the next move (automatic
// motion blur sub-frames). At some 170 ms a render on idle cores, about 4 s
// and 33 s. While a run is simulated the cell's time stands still for the
// node: it publishes neither joint states nor frames (a simulator slower
// than real time), so that no frame of the previous run's world is taken
// for the new run; the node's timeout_s must cover the simulation time.
// An empty trajectory stops the robot where it stands (the
// joint_trajectory_controller's stop) and drops the runs not yet played.
//
// Motion (PlayedMotion), t from t0: towards waypoint k over [d_{k-1}, a_k]
// (d_{-1} = 0) a cubic Hermite curve with zero velocity at both ends, from
// the reported joints of waypoint k-1 (the start position for k = 0) to
// those of waypoint k; during the dwell [a_k, d_k] exactly the reported
// joints of waypoint k, velocity zero; after the last dwell it stands still.
// Before any trajectory the robot stands at the scenario's first nominal
// waypoint; a trajectory starts from wherever the robot is at its t0 (the
// end of the previous run, or a point of a motion it cuts short).
//
// Camera. A frame exposed during dwell k, or while standing after the last
// one, is waypoint k's rendered image. A frame while moving is not a view
// the renderer could make in time (one render of the thesis cell at
// 2048x1088 takes some 170 ms on the CPU, render_benchmark, against a frame
// period of 33 ms): it is the image of the waypoint left behind (or of the
// start position), blurred along image rows over 1/16 of the image width,
// which no waypoint image is. Exception: once the robot is within
// `settle_position` of the waypoint it approaches and slower than
// `settle_velocity` (the node's reach criterion), the camera sees that
// waypoint's view, and the frame is its image: the node, which may decide
// on such a joint state that the waypoint is reached, then never takes a
// blurred frame for it. Before the first trajectory the frames show the
// start position, rendered once by Start().

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vilc/drivers/ros_link.h"
#include "vilc/sim/scenario.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/util/status.h"

namespace vilc {

struct RosStandInOptions {
  Scenario scenario;  // the cell (as the UR/ABB stand-ins take it)
  std::string trajectory_topic = "/arm_controller/command";
  std::string joint_states_topic = "/joint_states";
  std::string image_topic = "/camera/image_raw";
  std::string camera_info_topic = "/camera/camera_info";
  std::string state_topic = "/vilc/state";
  std::string true_pose_topic = "/vilc/true_camera_pose";  // empty: not published
  double joint_rate_hz = 100.0;
  double camera_fps = 30.0;
  // A frame while the robot is this close to the waypoint it approaches
  // (every joint) and this slow is that waypoint's image (see the top): the
  // defaults of the node's reach_tolerance and settle_velocity.
  double settle_position = 1e-3;  // rad
  double settle_velocity = 1e-3;  // rad/s

  // Positive finite rates and tolerances, non-empty topics.
  Status Validate() const;
};

// One waypoint of a received trajectory.
struct CommandedWaypoint {
  JointVector positions;   // in the rig's joint order
  double arrival = 0.0;    // a_k, s from the trajectory's start
  double dwell_end = 0.0;  // d_k >= a_k
};

// The waypoints of `trajectory` in the rig's joint order (its joint names
// may come in any order): every rig joint named exactly once and no other,
// at least one point, finite positions (and velocities, when given) of the
// names' count, times from start >= 0 and strictly increasing. Consecutive
// points with equal positions make one waypoint (a_k = the first's time, d_k
// = the last's). Errors name the point and the joint.
StatusOr<std::vector<CommandedWaypoint>> WaypointsOfTrajectory(
    const ros_io::JointTrajectoryMessage& trajectory, const std::vector<std::string>& joint_names);

// The joint motion played for one trajectory, a function of host time.
class PlayedMotion {
 public:
  // Standing still at `position`.
  explicit PlayedMotion(JointVector position);
  // From `start` at `start_ns` through `reported[k]` (the joints the
  // controller reports at waypoint k) on the timing of `commanded` (see the
  // top). Preconditions (contract): reported.size() == commanded.size() > 0,
  // equal joint counts.
  PlayedMotion(JointVector start, int64_t start_ns, const std::vector<CommandedWaypoint>& commanded,
               std::vector<JointVector> reported);

  struct State {
    JointVector position;
    JointVector velocity;
    // The waypoint approached (moving) or dwelt at / stood at after; -1
    // before the motion starts (standing at the start position).
    int waypoint = -1;
    bool moving = false;
  };
  State At(int64_t t_ns) const;

  int64_t start_ns() const { return start_ns_; }
  // The end of the last dwell (start_ns when standing).
  int64_t end_ns() const;
  const JointVector& reported(int k) const { return reported_[static_cast<size_t>(k)]; }

 private:
  JointVector start_;
  int64_t start_ns_ = 0;
  std::vector<double> arrival_;    // s from start_ns
  std::vector<double> dwell_end_;  // s from start_ns
  std::vector<JointVector> reported_;
};

// One run played: what was received, what the cell made of it.
struct RosStandInRun {
  int run = 0;
  int64_t received_ns = 0;
  int64_t start_ns = 0;       // t0, when the simulation was ready
  double simulation_s = 0.0;  // Execute() with rendering, and the blurred frames
  std::vector<CommandedWaypoint> commanded;
  SimulatedRun simulated;  // reported joints, true camera poses, images
};

// Thread-safe. Stop() is also done by the destructor.
class RosCellStandIn {
 public:
  // Makes the cell and renders the start view (seconds: the renderer's
  // textures), then advertises, subscribes and starts publishing.
  static StatusOr<std::unique_ptr<RosCellStandIn>> Start(std::shared_ptr<ros_io::Link> link,
                                                         RosStandInOptions options);
  ~RosCellStandIn();
  RosCellStandIn(const RosCellStandIn&) = delete;
  RosCellStandIn& operator=(const RosCellStandIn&) = delete;

  // Stops publishing, unsubscribes and ends the threads (a simulation under
  // way is finished first).
  void Stop();

  int trajectories_received() const;  // every trajectory message, bad ones included
  int trajectories_rejected() const;  // bad ones, and those the cell refused (joint limits)
  int runs_played() const;            // simulated and played (or playing)
  // The "run" of the last state received, if any.
  std::optional<int> state_run() const;
  // Why the last trajectory ignored was (the message on stderr), empty if none was.
  std::string last_rejection() const;
  // The last run simulated, once there is one.
  std::optional<RosStandInRun> last_run() const;
  // The joint names published (the rig's).
  const std::vector<std::string>& joint_names() const;
  const RosStandInOptions& options() const;

  struct Impl;

 private:
  explicit RosCellStandIn(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace vilc
