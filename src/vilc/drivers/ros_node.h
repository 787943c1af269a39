#pragma once

// `vilc ros`: the learning loop as a ROS 1 node (docs/ros.md). The session
// is a normal vilc session on disk, driven by the drivers its configuration
// names (the ros drivers of ros_driver.h for a cell under ROS); the node
// adds, in its namespace (/vilc by default):
//
//   ~state      std_msgs/String, latched: JSON {"run", "max_runs", "step",
//               "mode", "ate_position_m", "ate_rotation_rad", "message"},
//               published before and after every step (an ATE that is not
//               a finite number would be left out, with "error" saying why)
//   ~deviation  geometry_msgs/PoseStamped: each estimated deviation
//               T_Cj_Cgt (eq. 3.6) of a run, frame_id "vilc_reference_<k>"
//   /tf         the same as transforms vilc_reference_<k> -> vilc_camera_<k>
//   ~start, ~pause, ~step, ~stop   std_srvs/Trigger: run on, pause after the
//               step under way, one run then pause, end after the step under
//               way (the session stays resumable: `vilc ros` or `vilc resume`
//               continues it)
//
// With the ros camera driver, SESSION/ros_timing.csv gets the timing of
// every waypoint (run, waypoint, reached, frame stamp, frame receipt, ns).

#include <atomic>
#include <functional>
#include <string>

#include "vilc/drivers/ros_driver.h"
#include "vilc/experiment/experiment.h"
#include "vilc/experiment/session_runner.h"
#include "vilc/session/session.h"

namespace vilc {

struct RosSessionOptions {
  RosNodeOptions node;    // the drivers' node settings win when they name one
  bool autostart = true;  // false: wait for ~start (or ~step)
};

// Drives `session` as a ROS node until learning stops, ~stop is called or
// `interrupt` becomes true (checked between steps and while paused); writes
// the summary when learning has stopped. Progress lines go to `progress`.
SessionOutcome RunRosSession(Session session, const RosSessionOptions& options,
                             const std::function<void(const Progress&)>& progress,
                             const std::atomic<bool>* interrupt);

}  // namespace vilc
