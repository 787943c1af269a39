#include "vilc/drivers/driver.h"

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

}  // namespace vilc
