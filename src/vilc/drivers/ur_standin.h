#pragma once

// The Universal Robots controller stand-in (controller_standin.h): the
// simulated cell behind the three ports the UR driver uses (ur_rtde.h),
//
//   "rtde"      RTDE: protocol v2 (v1 on request), controller version,
//               output recipes (NOT_FOUND for a variable it does not have),
//               start, pause, data packages, text messages;
//   "script"    the secondary interface: a `def ... end` program received
//               runs at once (nothing is streamed back);
//   "dashboard" robotmode, safetystatus, safetymode, programState, stop,
//               unlock protective stop, close safety popup, quit.
//
// A program goes through the URScript subset interpreter
// (ur_script_interpreter.h); anything outside the subset, or a program that
// does not pulse the trigger once after each move, is refused with a text
// message as a controller reports a compile or runtime error, and does not
// run. A program runs on the simulated cell: the commanded waypoints are its
// movej targets, the run is its `vilc_run`; the motion is
// SimulatedCell::Plan's trajectory sampled at the RTDE frequency (the
// highest a client asked for, 125 Hz until one does), plus one package at
// each trigger instant (SimulatedWaypoint::time) with the waypoint's measured
// joints and the trigger output on, which stays on for the pulse length the
// program sleeps, and one at each pulse's end. The motion starts at the
// first waypoint (the approach from where the robot stood takes no time, as
// in SimulatedCell). The program's movej speeds and blend radii shape the
// motion: the speed override is what the v of every move stands for (the
// same for all, read to 1e-6), and r = 0 at the interior waypoints runs the
// cell stop-and-go, r > 0 fly-by (the radius itself is not modelled); a is
// read and checked positive, and the scenario's acceleration limits (scaled
// with the override) time the motion.
//
// Faults at a waypoint (each once; the package of that waypoint is not sent):
//   drop   every connection is closed and the program stops (on a real
//          controller it would run on; the driver stops it over the
//          dashboard when it can);
//   error  the program stops (runtime_state STOPPED) with a text message;
//   stop   a protective stop (safety_mode PROTECTIVE_STOP, the program
//          paused) until `unlock protective stop` on the dashboard;
//   slow   every data package from the waypoint on is delayed by delay_s.
// The ports have no credentials (UR has none), so that fault does not apply.

#include <memory>
#include <optional>

#include "vilc/drivers/controller_standin.h"
#include "vilc/drivers/ur_rtde.h"
#include "vilc/drivers/ur_script_interpreter.h"

namespace vilc {

// What sets one stand-in apart from another controller.
struct UrStandInConfig {
  int max_protocol = 2;                      // 1: an old controller that refuses RTDE v2
  UrControlVersion version{5, 12, 4, 1237};  // major 3 = CB3 (RTDE up to 125 Hz)
};

class UrStandIn : public ControllerStandIn {
 public:
  // Connections accepted so far on all ports.
  virtual int connections() const = 0;
  // The last program received (interpreted), if any.
  virtual std::optional<UrScriptProgram> last_program() const = 0;
};

StatusOr<std::unique_ptr<ControllerStandIn>> StartUrStandIn(const StandInOptions& options);
StatusOr<std::unique_ptr<UrStandIn>> StartUrStandIn(const StandInOptions& options,
                                                    const UrStandInConfig& config);

}  // namespace vilc
