#pragma once

// A robot controller stand-in: the simulated cell behind a vendor's
// controller protocol, on loopback (`vilc sim serve --protocol abb|ur`).
// The real drivers (abb_driver.h, ur_driver.h) talk to it exactly as to a
// controller, so their whole path is exercised without a robot: the stand-in
// interprets the program a driver sends (the RAPID or URScript subset the
// generators write, and nothing else), runs its commanded waypoints on its
// own copy of the deterministic simulated cell (sim/simulated_cell.h), and
// reports the joints and trigger instants the way the controller does.
//
// Faults are injected on request, each once: the connection dropped, a
// controller error, a protective stop, wrong credentials (the stand-in
// expects other ones), a slow controller.

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "vilc/sim/scenario.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/util/status.h"

namespace vilc {

enum class StandInFaultKind {
  kDropConnection,   // the link goes down at the waypoint (sockets closed)
  kControllerError,  // the program stops with a controller error at the waypoint
  kProtectiveStop,   // a protective stop at the waypoint (motors off / safety stop)
  kSlow,             // every answer is delayed by `delay_s` (from the waypoint on)
};
const char* StandInFaultName(StandInFaultKind kind);  // "drop", "error", "stop", "slow"

// One fault: of `kind`, in run `run` (-1: the first run executed), when the
// robot reaches waypoint `waypoint` (0-based). Each fault fires once, so the
// run executed again afterwards completes.
struct StandInFault {
  StandInFaultKind kind = StandInFaultKind::kDropConnection;
  int run = -1;
  int waypoint = 0;
  double delay_s = 0.0;  // kSlow
};

// "KIND[@RUN][:WAYPOINT][+DELAY_S]", e.g. "drop@2:5" (run 2, waypoint 5),
// "stop:3", "slow+0.5". Errors name the part that is wrong.
StatusOr<StandInFault> ParseStandInFault(const std::string& text);

struct StandInOptions {
  Scenario scenario;  // the cell behind the controller
  std::string host = "127.0.0.1";
  int port = 0;  // the main port (RWS; UR: RTDE); 0 = a free one
  // ABB RWS credentials the stand-in accepts (RobotWare's default user).
  std::string user = "Default User";
  std::string password = "robotics";
  // Wall seconds per simulated second of motion: 0 runs a program as fast
  // as the simulation goes, 1 in real time.
  double time_scale = 0.0;
  std::vector<StandInFault> faults;
};

// The cells a stand-in runs its programs on: its scenario at a program's
// speed override, passing the waypoints on the fly or stopping at each (the
// scenario's stop-and-go profile; quintic stop-and-go when the scenario
// flies by). Each is made once, without rendering unless `render` (the
// stand-in on ROS topics renders the camera too), and kept; thread-safe.
class StandInCells {
 public:
  explicit StandInCells(Scenario scenario, bool render = false)
      : scenario_(std::move(scenario)), render_(render) {}
  StatusOr<const SimulatedCell*> For(double speed_override, bool fly_by);

 private:
  Scenario scenario_;
  bool render_ = false;
  std::mutex mutex_;
  std::map<std::pair<double, int>, std::unique_ptr<SimulatedCell>> cells_;
};

class ControllerStandIn {
 public:
  virtual ~ControllerStandIn() = default;
  // "abb" or "ur".
  virtual std::string protocol() const = 0;
  // The ports it listens on by role, e.g. {"rws": 8080} or {"rtde": 30004,
  // "script": 30002, "dashboard": 29999}.
  virtual std::map<std::string, int> ports() const = 0;
  // Stops serving and closes every connection (also done by the destructor).
  virtual void Stop() = 0;
};

}  // namespace vilc
