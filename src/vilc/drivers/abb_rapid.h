#pragma once

// The RAPID program vilc sends to an ABB controller (IRC5 / RobotWare 6,
// OmniCore / RobotWare 7) for one run, and the joint log that program writes
// on the controller (abb_driver.h).
//
// The module moves the robot through the run's commanded waypoints
// (`CONST jointtarget`, degrees) at the run's speed override (`VelSet`) with
// the configured zone (`fine`: stop at each waypoint; `z1`, `z5`, ...: fly
// by), and at each waypoint
//   - sets the camera's trigger output at the waypoint itself (`TriggIO`,
//     timed by the motion system: the camera's hardware trigger), and
//   - runs an interrupt routine at the same point (`TriggInt` + TRAP) that
//     ends the output pulse and writes the measured joints (`CJointT()`)
//     and the time since the run's start (`ClkRead`) to a log file in the
//     controller's HOME directory, which the driver fetches afterwards.
// The first waypoint is reached at rest before the clock starts (the
// approach from wherever the robot stands is not part of the run), and its
// trigger and log line are made there directly.
//
// RAPID's `num` is a 32-bit float: the waypoints are written as the floats
// the controller will hold (9 significant digits, exactly), and the log
// carries NumToStr's fixed decimals of floats (kRapidLogDecimals).

#include <string>
#include <vector>

#include "vilc/robot/joint_table.h"
#include "vilc/util/status.h"

namespace vilc {

// The predefined RAPID zones the generator writes (`fine` and `z0` ... `z200`).
bool IsRapidZone(const std::string& zone);

// Decimals of the joint values (degrees) and times (s) in the joint log.
inline constexpr int kRapidLogDecimals = 4;
// The approach to the first waypoint (mm/s TCP, `v200`), and the TCP speed
// that VelSet's percentage applies to (RobotWare's `vmax`, 7000 mm/s): the
// joint moves are limited by the axes' speeds times the override.
inline constexpr const char* kRapidApproachSpeed = "v200";
inline constexpr int kRapidMaxTcpSpeed = 7000;
// The module's name (one vilc module in the task at a time: loading the next
// run's replaces it) and the files of run `run` in the controller's HOME.
inline constexpr const char* kRapidModuleName = "VilcRun";
std::string RapidProgramFile(int run);  // "vilc_run_0003.mod"
std::string RapidLogFile(int run);      // "vilc_run_0003.log"

struct RapidProgramSpec {
  int run = 0;
  std::vector<JointVector> commanded;  // rad, 6 robot axes, at least 2 waypoints
  double speed_override = 1.0;         // (0, 1]: VelSet's percentage / 100
  std::string zone = "fine";           // of every waypoint but the last (always fine)
  std::string trigger_output = "DO_CamTrig";
  double pulse_s = 0.01;  // the trigger pulse's length (PulseDO \PLength)
};

// The whole module; fails naming a bad field (waypoint count or size, a
// non-finite value, the zone, the output's name, the pulse length).
StatusOr<std::string> GenerateRapidModule(const RapidProgramSpec& spec);

// The float a RAPID `num` literal of `value` holds.
inline double RapidNum(double value) { return static_cast<double>(static_cast<float>(value)); }

// A run's joint log as the module writes it:
//   vilc_run 3
//   1 0.0020 12.3456 -10.0000 ... (waypoint, time s, 6 joints in degrees)
//   ...
//   end
// into joints in rad and times in s, one row per waypoint logged. Fails
// naming the line on a wrong run number or a malformed line, and on more
// rows than `waypoints`; `complete` tells whether the `end` line is there
// (the program ran to its end, every waypoint logged).
struct RapidJointLog {
  JointTable table;
  bool complete = false;
};
StatusOr<RapidJointLog> ParseRapidJointLog(const std::string& text, int run, int waypoints);

}  // namespace vilc
