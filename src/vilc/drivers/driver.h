#pragma once

// The cell behind the learning loop: a robot driver that executes a run's
// commanded waypoints and reports the joints it reached, and a camera driver
// that delivers the image taken at each waypoint (thesis 3.1, Fig. 3.2).
// The two combine freely: the simulated robot with a real camera, a real
// robot with the simulated camera, the files robot (a person runs the
// command and drops the joint log) with any camera.
//
// A run goes through both drivers in this order (experiment/experiment.h):
//
//   camera.Arm(plan)                 before the robot moves (triggers armed)
//   motion = robot.Execute(plan)     the robot runs the command; a robot that
//                                    reports its waypoints live calls
//                                    camera.OnWaypointReached(k, t) at each
//                                    one and waits (stop and shoot, 3.1.3)
//   images = camera.Collect(plan, motion)
//
// Either driver may answer "not yet" (nullopt): the files drivers do until
// the run's files are in place, and the loop then waits. A driver refuses a
// command outside the robot's limits; a fault (lost link, stop, timeout, a
// bad frame) is a failed Status naming the cause, after which nothing of
// the run has been recorded and the run can be executed again.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "vilc/geometry/pose_io.h"
#include "vilc/robot/joint_table.h"
#include "vilc/util/status.h"

namespace vilc {

// What a driver can do now.
enum class DriverHealth {
  kDisconnected,  // no link to the device (yet)
  kReady,         // connected and able to run
  kFault,         // connected but unable to run: see the reason
};
const char* DriverHealthName(DriverHealth health);

struct DriverState {
  DriverHealth health = DriverHealth::kDisconnected;
  std::string reason;  // why not ready; empty when ready

  bool ready() const { return health == DriverHealth::kReady; }
  static DriverState Ready() { return {DriverHealth::kReady, ""}; }
};

// Host time, ns since the epoch (CLOCK_REALTIME): the clock of the robot's
// waypoint reports and of camera frames mapped from device time.
int64_t HostNowNs();

// The robot's report that it has reached and stopped at waypoint `waypoint`
// (0-based) of the run it executes, at host time `reached_ns`. The robot
// waits for the listener to return before it moves on (the thesis takes the
// picture while the robot stands at the waypoint, 3.1.3); a failed status
// stops the run.
using WaypointListener = std::function<Status(int waypoint, int64_t reached_ns)>;

// One run as the drivers see it.
struct RunPlan {
  int run = 0;                         // 0 = the reference run
  std::vector<JointVector> commanded;  // u_run, inside the limits
  std::string run_dir;                 // SESSION/reference or SESSION/iter_NNNN
};

// What the robot did with a command: the joints it reports at each waypoint
// and the time it reached them (s, from the start of the run).
struct RobotMotion {
  JointTable measured;                         // with times
  std::vector<StampedPose> true_camera_poses;  // simulation only (metrics)
};

class RobotDriver {
 public:
  virtual ~RobotDriver() = default;
  // "sim", "files", ...: the `robot: {driver: NAME}` of the configuration.
  virtual std::string name() const = 0;
  virtual DriverState State() const = 0;
  // Runs `plan.commanded`; nullopt when the motion is not available yet.
  virtual StatusOr<std::optional<RobotMotion>> Execute(const RunPlan& plan) = 0;
  // True when what Execute() returns is already stored in the run's
  // directory (the files driver), so the loop does not write it again.
  virtual bool RecordsInRunDir() const { return false; }

  // True when Execute() reports each waypoint as it is reached (through the
  // listener); a robot whose runs are only known afterwards (the files
  // driver) reports the times in RobotMotion instead.
  virtual bool ReportsWaypoints() const { return false; }
  // The listener of the waypoint reports (the experiment connects the camera).
  void SetWaypointListener(WaypointListener listener) { listener_ = std::move(listener); }

  // `vilc run --dry-run`: writes into `plan.run_dir` what Execute() would
  // send for `plan` (a controller's program) and the result of the command
  // checks, without connecting. The files are named in the driver's header.
  // Fails for a driver that sends no program.
  virtual Status DryRun(const RunPlan& plan) const;

 protected:
  // For drivers: reports waypoint `waypoint` reached now, or at host time
  // `reached_ns` (when the driver knows the instant from the robot's report).
  Status NotifyWaypointReached(int waypoint) const;
  Status NotifyWaypointReached(int waypoint, int64_t reached_ns) const;

 private:
  WaypointListener listener_;
};

class CameraDriver {
 public:
  virtual ~CameraDriver() = default;
  virtual std::string name() const = 0;
  virtual DriverState State() const = 0;
  // Called before the robot executes the run (e.g. to arm a trigger).
  virtual Status Arm(const RunPlan& /*plan*/) { return Status::Ok(); }
  // The robot stands at waypoint `waypoint` of the armed run since host time
  // `reached_ns` (RobotDriver::ReportsWaypoints): a software-triggered camera
  // takes the waypoint's picture now.
  virtual Status OnWaypointReached(int /*waypoint*/, int64_t /*reached_ns*/) {
    return Status::Ok();
  }
  // The image taken at each waypoint of the run the robot just executed (8-bit
  // grey, the camera's size); nullopt when the images are not available yet.
  virtual StatusOr<std::optional<std::vector<cv::Mat>>> Collect(const RunPlan& plan,
                                                                const RobotMotion& motion) = 0;
  virtual bool RecordsInRunDir() const { return false; }

  // Simulation only: the true camera poses of run `run` when this camera
  // knows them and the robot driver does not (the simulated camera with a
  // controller stand-in); empty otherwise.
  virtual std::vector<StampedPose> TrueCameraPoses(int /*run*/) const { return {}; }
};

}  // namespace vilc
