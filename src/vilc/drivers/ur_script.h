#pragma once

// The URScript program of one run (ur_driver.h sends it to the controller's
// secondary interface, where a `def ... end` program runs at once):
//
//   def vilc_run_3():
//     vilc_run = 3                               # the run (the stand-in's truth)
//     write_output_integer_register(0, 0)        # end marker cleared
//     movej([q1, ..., q6], a=1.4, v=0.8, r=0)    # waypoint 0 (rad)
//     set_standard_digital_out(0, True)          # camera trigger pulse
//     sleep(0.01)
//     set_standard_digital_out(0, False)
//     ...                                        # waypoints 1 .. n-1
//     write_output_integer_register(0, vilc_run + 1)  # end marker
//     textmsg("vilc_run_3 done")
//   end
//
// movej's v is the joint speed of the leading axis (the joint with the
// largest displacement; the controller moves the others proportionally
// slower so that all arrive together): the speed override times the
// largest leading-axis speed that keeps every joint within its velocity
// limit. The first move starts wherever the robot stands, so it is given the
// speed override times the smallest joint velocity limit, which is within
// every joint's limit whatever the leading axis.
//
// With a blend radius r > 0 a movej returns as its blend begins, up to r
// before the waypoint, and a pulse's sleep() after it would stop the blend:
// the pulse then runs in a thread (`run vilc_pulse()`), joined before the
// next one. The last move always stops (r = 0).

#include <string>
#include <vector>

#include "vilc/drivers/command_guard.h"
#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

struct UrScriptOptions {
  double acceleration = 1.4;  // rad/s^2: movej's a (leading axis), the controller's default
  double blend_radius = 0.0;  // m: movej's r at the interior waypoints; 0 = stop at each
  int trigger_output = 0;     // standard digital output 0..7 wired to the camera trigger
  double pulse_s = 0.01;      // s: trigger pulse length
  int done_register = 0;      // output integer register 0..23 of the end marker

  Status Validate() const;
};

// The speed of one movej: v and the joint speeds it makes (rad/s).
struct UrMoveSpeed {
  double v = 0.0;
  int leading_joint = 0;  // -1 for the first move (unknown start)
  JointVector joint_speed;
};

// The movej speeds of `commanded` at `speed_override` x `max_velocity`.
std::vector<UrMoveSpeed> UrMoveSpeeds(const std::vector<JointVector>& commanded,
                                      double speed_override, const JointVector& max_velocity);

// "vilc_run_N".
std::string UrProgramName(int run);
// The value the end marker register holds when the program of `run` ended.
inline int UrDoneMarker(int run) { return run + 1; }

// The program of run `run` (6-joint waypoints, speeds from UrMoveSpeeds).
std::string WriteUrScript(const std::vector<JointVector>& commanded, int run,
                          const std::vector<UrMoveSpeed>& speeds, const UrScriptOptions& options);

// A double as a URScript literal that reads back to the same double
// (shortest round-trip digits, never an exponent).
std::string UrNumber(double value);

}  // namespace vilc
