#pragma once

// The ABB controller stand-in (`vilc sim serve --protocol abb`): Robot Web
// Services of RobotWare 6 on loopback (HTTP, digest authentication with the
// options' user and password, the session cookie) in front of a RAPID
// interpreter (abb_rapid_interpreter.h) and the simulated cell.
//
// Resources: GET /rw/panel/{ctrlstate,opmode,speedratio},
// GET /rw/rapid/execution, POST /rw/rapid/execution?action={resetpp,start,stop},
// POST /rw/mastership?action={request,release},
// PUT/GET/DELETE /fileservice/$HOME/FILE,
// POST /rw/rapid/tasks/TASK?action={loadmod,unloadmod}, GET /rw/elog/0.
// Loading a module interprets it (a load error names the line, as a
// controller does, and goes to the event log); starting it runs its
// waypoints on a SimulatedCell of the scenario, with the program's VelSet
// override as the speed and its zone as the profile (fine: stop at each
// waypoint, a fly-by zone: fly by; the zone's size is not modelled), and
// writes the joint log the program writes, from the simulated measured
// joints and trigger times. RobotWare 7 (OmniCore) on request: see
// StartAbbStandInWithPanel.
//
// Faults (StandInOptions::faults), at the waypoint the robot reaches:
//   drop   the RWS server stops answering (its sockets closed) for a moment
//          and comes back with its sessions gone; the program runs on;
//   error  the program stops with an execution error in the event log;
//   stop   a protective stop: the motors go off (controller state
//          guardstop) and the event log says why; the stop is reset (the
//          operator's part) when the client releases mastership;
//   slow   every answer is delayed by delay_s until the client stops the
//          program or releases mastership.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vilc/drivers/abb_rapid_interpreter.h"
#include "vilc/drivers/controller_standin.h"

namespace vilc {

// The realm of RobotWare 6's digest challenge.
inline constexpr const char* kRwsRealm = "validusers@robapi.abb";

// The stand-in with its FlexPendant: what tests set and read besides RWS.
class AbbStandIn : public ControllerStandIn {
 public:
  std::string protocol() const override { return "abb"; }
  // The operating mode: "AUTO", "MANR" (manual, reduced speed), "MANF".
  virtual void SetOperatingMode(const std::string& opmode) = 0;
  // The motors: "motoron" or "motoroff".
  virtual void SetControllerState(const std::string& ctrlstate) = 0;
  // HTTP requests received so far (answered or refused).
  virtual int requests() const = 0;
  // The program of the last start, as interpreted.
  virtual std::optional<RapidProgram> last_program() const = 0;
  // The trigger output's rising edges in the last run: (waypoint, time s).
  virtual std::vector<std::pair<int, double>> trigger_edges() const = 0;
  // Waits until RWS answers again after a dropped link (at most timeout_s).
  virtual bool WaitServing(double timeout_s) const = 0;
};

// `robotware` 7 serves RobotWare 7's paths instead (`/rw/rapid/execution/start`,
// `/rw/panel/ctrl-state`, ...) over HTTPS, with a self-signed certificate
// made at start, and basic authentication; the answers keep RWS' JSON shape.
StatusOr<std::unique_ptr<AbbStandIn>> StartAbbStandInWithPanel(const StandInOptions& options,
                                                               int robotware = 6);
StatusOr<std::unique_ptr<ControllerStandIn>> StartAbbStandIn(const StandInOptions& options);

}  // namespace vilc
