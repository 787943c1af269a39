#include "vilc/drivers/controller_standin.h"

#include <cmath>
#include <cstdlib>

namespace vilc {
namespace {

constexpr struct {
  StandInFaultKind kind;
  const char* name;
} kFaultNames[] = {
    {StandInFaultKind::kDropConnection, "drop"},
    {StandInFaultKind::kControllerError, "error"},
    {StandInFaultKind::kProtectiveStop, "stop"},
    {StandInFaultKind::kSlow, "slow"},
};

// A whole-string integer >= 0 (or the number, for the delay).
bool ParseCount(const std::string& text, int* out) {
  if (text.empty() || text.size() > 6 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  *out = std::atoi(text.c_str());
  return true;
}

}  // namespace

const char* StandInFaultName(StandInFaultKind kind) {
  for (const auto& entry : kFaultNames) {
    if (entry.kind == kind) {
      return entry.name;
    }
  }
  return "unknown";
}

StatusOr<const SimulatedCell*> StandInCells::For(double speed_override, bool fly_by) {
  Scenario scenario = scenario_;
  scenario.timing.speed_override = speed_override;
  if (fly_by) {
    scenario.timing.profile = TimingProfile::kQuinticFlyBy;
  } else if (scenario.timing.profile == TimingProfile::kQuinticFlyBy) {
    scenario.timing.profile = TimingProfile::kQuinticStopAndGo;
  }
  std::lock_guard lock(mutex_);
  const std::pair<double, int> key(speed_override, static_cast<int>(scenario.timing.profile));
  auto it = cells_.find(key);
  if (it == cells_.end()) {
    StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(scenario, render_);
    if (!cell.ok()) {
      return cell.status();
    }
    it = cells_.emplace(key, std::move(cell).value()).first;
  }
  return static_cast<const SimulatedCell*>(it->second.get());
}

StatusOr<StandInFault> ParseStandInFault(const std::string& text) {
  const size_t end = text.find_first_of("@:+");
  const std::string name = text.substr(0, end);
  StandInFault fault;
  bool known = false;
  for (const auto& entry : kFaultNames) {
    if (name == entry.name) {
      fault.kind = entry.kind;
      known = true;
    }
  }
  if (!known) {
    return InvalidArgument("fault '{}': unknown kind '{}' (drop, error, stop, slow)", text, name);
  }
  size_t pos = end;
  while (pos != std::string::npos) {
    const char tag = text[pos];
    const size_t next = text.find_first_of("@:+", pos + 1);
    const std::string value =
        text.substr(pos + 1, next == std::string::npos ? next : next - pos - 1);
    if (tag == '+') {
      char* stop = nullptr;
      fault.delay_s = std::strtod(value.c_str(), &stop);
      if (value.empty() || *stop != '\0' || !std::isfinite(fault.delay_s) || fault.delay_s <= 0.0) {
        return InvalidArgument("fault '{}': delay '{}' is not a positive number of seconds", text,
                               value);
      }
    } else if (!ParseCount(value, tag == '@' ? &fault.run : &fault.waypoint)) {
      return InvalidArgument("fault '{}': {} '{}' is not a count >= 0", text,
                             tag == '@' ? "run" : "waypoint", value);
    }
    pos = next;
  }
  if (fault.kind == StandInFaultKind::kSlow && fault.delay_s <= 0.0) {
    fault.delay_s = 1.0;
  }
  return fault;
}

}  // namespace vilc
