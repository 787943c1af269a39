#pragma once

// An ABB robot (IRC5 with RobotWare 6, OmniCore with RobotWare 7) as a
// RobotDriver, over Robot Web Services (abb_rws_client.h), configured by
//
//   robot: {driver: abb, host: 192.168.125.1, port: 80, user: "Default User",
//           password: robotics, robotware: 6, zone: fine, trigger_output: DO_CamTrig,
//           pulse_ms: 10, task: T_ROB1, speed_cap: 0.5, limit_margin: 0,
//           timeout_s: 5, run_timeout_s: 600, verify_tls: true}
//
// (port 80 for RobotWare 6, 443 for 7 when not given; verify_tls only for 7).
// Execute() checks the command (CommandGuard, before anything is sent),
// reads the controller's state (it refuses to start in manual mode, with the
// motors off, with a program running or with the FlexPendant's speed ratio
// below 100 %), takes mastership, uploads the run's RAPID module
// (abb_rapid.h) to HOME, loads it into the task, sets the program pointer to
// main, starts it and polls the execution state until the program stops.
// It then fetches the joint log the program wrote, unloads the module and
// releases mastership. A fault (connection lost, a timeout, wrong
// credentials, a controller error, a protective or emergency stop) is a
// failed Status naming the cause, with the event log's messages where the
// controller has them, after the driver has stopped the program where it
// still can; the same plan can then be executed again.
//
// ReportsWaypoints() is false: the program sets the digital output
// `trigger_output` at each waypoint, and that output, wired to the camera's
// trigger input, is the camera's trigger. The joints and times come back
// afterwards from the controller's log (times from the program's clock,
// started at the first waypoint).
//
// DryRun() writes `program.mod` (the module Execute() would upload) and
// `command_checks.json` (each check: name, pass, message) into plan.run_dir.

#include <memory>
#include <string>

#include "vilc/drivers/cell.h"
#include "vilc/drivers/command_guard.h"
#include "vilc/drivers/driver.h"
#include "vilc/session/experiment_config.h"

namespace vilc {

struct AbbOptions {
  std::string host;
  int port = 0;  // 0: 80 for RobotWare 6, 443 for 7
  std::string user = "Default User";
  std::string password = "robotics";
  int robotware = 6;
  std::string zone = "fine";  // fine, z0, z1, z5, ... z200
  std::string trigger_output = "DO_CamTrig";
  double pulse_ms = 10.0;
  std::string task = "T_ROB1";
  double speed_cap = 0.5;
  double limit_margin = 0.0;  // rad
  double timeout_s = 5.0;     // of every call
  double run_timeout_s = 600.0;
  bool verify_tls = true;

  int EffectivePort() const { return port != 0 ? port : (robotware == 7 ? 443 : 80); }
};

// The options of `robot: {driver: abb, ...}`; an unknown key or a bad value
// is an error naming the key.
StatusOr<AbbOptions> AbbOptionsFromSettings(const DriverConfig& config);

class AbbRobotDriver : public RobotDriver {
 public:
  // `speed` is the runs' speed override in (0, speed_cap].
  static StatusOr<std::unique_ptr<AbbRobotDriver>> Create(AbbOptions options,
                                                          const CellModel& model, double speed);

  std::string name() const override { return "abb"; }
  DriverState State() const override { return state_; }
  StatusOr<std::optional<RobotMotion>> Execute(const RunPlan& plan) override;
  Status DryRun(const RunPlan& plan) const override;
  // The module Execute() would upload for `plan`, or the first check that
  // refuses it (the guard's message).
  StatusOr<std::string> Program(const RunPlan& plan) const;

  const AbbOptions& options() const { return options_; }
  // "host:port", as the messages name the controller.
  std::string Address() const;

 private:
  AbbRobotDriver(AbbOptions options, CommandGuard guard, double speed)
      : options_(std::move(options)), guard_(std::move(guard)), speed_(speed) {}

  struct Check {
    std::string name;
    Status status;
  };
  // The guard's checks and the program's generation, in order; `program`
  // receives the module when every check passes.
  std::vector<Check> CheckCommand(const RunPlan& plan, std::string* program) const;

  AbbOptions options_;
  CommandGuard guard_;
  double speed_ = 1.0;
  DriverState state_;
};

}  // namespace vilc
