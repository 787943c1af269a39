#pragma once

// A Universal Robots arm (CB3 or e-Series) as the robot of the cell:
//
//   robot:
//     driver: ur
//     host: 192.168.1.10
//     port: 30004            # RTDE
//     script_port: 30002     # secondary interface (URScript)
//     dashboard_port: 29999
//     frequency: 125         # RTDE output Hz: up to 125 (CB3) or 500 (e-Series)
//     blend_radius: 0        # m; 0 = stop at each waypoint
//     acceleration: 1.4      # rad/s^2, movej's a
//     trigger_output: 0      # standard digital output to the camera trigger
//     pulse_ms: 10
//     done_register: 0       # output integer register of the end marker
//     speed_cap: 0.5         # the largest speed override sent
//     limit_margin: 0        # rad kept inside the joint limits
//     timeout_s: 2           # every network call
//     run_timeout_s: 600     # the longest a run may take
//
// Execute() checks the command (CommandGuard: waypoints, speed override and
// every movej's joint speeds) before it connects, then: RTDE (protocol v2,
// v1 if refused; the controller version; the output recipe timestamp,
// actual_q, actual_digital_output_bits, robot_mode, safety_mode,
// runtime_state, speed_scaling and the end marker register), the robot must
// be RUNNING with safety mode NORMAL (or REDUCED) and no program running;
// the run's program (ur_script.h) goes to the secondary interface; from the
// first data package with runtime_state PLAYING (time 0 of the run) every
// rising edge of the trigger output is a waypoint reached: its joints and
// time are recorded and NotifyWaypointReached() is called at once. The
// controller does not wait for the listener (it runs the program on its
// own), so a camera must take the picture within the pulse. The run ends
// when runtime_state is STOPPED with the end marker set.
//
// A protective or emergency stop, a controller error (the program stopped
// without its end marker), a lost connection or a timeout ends the run with
// a failed Status naming the cause and the waypoint reached; the driver then
// stops the program over the dashboard (when it can reach it) and reports
// State() kFault until a run succeeds. It never unlocks a protective stop:
// the operator does, on the teach pendant or with the dashboard's
// `unlock protective stop`; until then Execute() refuses to start.
//
// DryRun() writes program.script and command_checks.json into the run
// directory without connecting.
//
// The UR ports have no credentials: put the robot on a cell network.

#include <memory>
#include <string>
#include <vector>

#include "vilc/drivers/command_guard.h"
#include "vilc/drivers/driver.h"
#include "vilc/drivers/ur_script.h"
#include "vilc/session/experiment_config.h"

namespace vilc {

struct UrRobotOptions {
  std::string host;
  int port = 30004;
  int script_port = 30002;
  int dashboard_port = 29999;
  double frequency = 125.0;  // Hz
  UrScriptOptions script;
  double speed_cap = 0.5;
  double limit_margin = 0.0;  // rad
  double timeout_s = 2.0;
  double run_timeout_s = 600.0;

  Status Validate() const;
};

// The `robot:` settings of a ur driver; unknown keys and bad values are
// errors naming the key.
StatusOr<UrRobotOptions> UrRobotOptionsFromSettings(const DriverConfig& config);

// One command check of a run, as command_checks.json lists it.
struct UrCommandCheck {
  std::string name;  // "waypoints", "speed override", "joint speeds move 3", ...
  bool passed = true;
  std::string message;
};

class UrRobotDriver : public RobotDriver {
 public:
  // `robot`: the nominal model (6 joints: limits and velocity limits);
  // `speed`: the speed override of the runs, in (0, 1].
  UrRobotDriver(UrRobotOptions options, const KinematicModel& robot, double speed);

  std::string name() const override { return "ur"; }
  DriverState State() const override { return state_; }
  StatusOr<std::optional<RobotMotion>> Execute(const RunPlan& plan) override;
  bool ReportsWaypoints() const override { return true; }
  // RUN_DIR/program.script and RUN_DIR/command_checks.json.
  Status DryRun(const RunPlan& plan) const override;

  // The checks of `plan` and, when they pass, its program.
  StatusOr<std::string> Program(const RunPlan& plan, std::vector<UrCommandCheck>* checks) const;
  const UrRobotOptions& options() const { return options_; }

 private:
  class Session;
  Status Fail(const Status& cause, bool stop_program);
  std::string Where() const;

  UrRobotOptions options_;
  StatusOr<CommandGuard> guard_;
  JointVector max_velocity_;
  int joints_ = 0;
  double speed_ = 1.0;
  DriverState state_{DriverHealth::kDisconnected, "not connected yet"};
};

}  // namespace vilc
