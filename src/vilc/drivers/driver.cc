#include "vilc/drivers/driver.h"

#include <chrono>

namespace vilc {

const char* DriverHealthName(DriverHealth health) {
  switch (health) {
    case DriverHealth::kDisconnected:
      return "disconnected";
    case DriverHealth::kReady:
      return "ready";
    case DriverHealth::kFault:
      return "fault";
  }
  return "unknown";
}

int64_t HostNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Status RobotDriver::DryRun(const RunPlan& /*plan*/) const {
  return FailedPrecondition("the {} robot driver sends no program: nothing to check in a dry run",
                            name());
}

Status RobotDriver::NotifyWaypointReached(int waypoint) const {
  if (!listener_) {
    return Status::Ok();
  }
  return listener_(waypoint, HostNowNs());
}

Status RobotDriver::NotifyWaypointReached(int waypoint, int64_t reached_ns) const {
  if (!listener_) {
    return Status::Ok();
  }
  return listener_(waypoint, reached_ns);
}

}  // namespace vilc
