#include "vilc/util/range_check.h"

#include <fmt/format.h>

namespace vilc {

bool ValueRange::Contains(double value) const {
  const bool above_min = min_open ? value > min : value >= min;
  const bool below_max = max_open ? value < max : value <= max;
  return above_min && below_max;  // false for NaN
}

std::string ValueRange::ToString() const {
  std::string range =
      fmt::format("{}{}, {}{}", min_open ? "(" : "[", min, max, max_open ? ")" : "]");
  if (*unit != '\0') {
    range += fmt::format(" {}", unit);
  }
  return range;
}

Status CheckRange(std::string_view name, double value, const ValueRange& range) {
  if (range.Contains(value)) {
    return Status::Ok();
  }
  return InvalidArgument("{} must be in {}, got {}", name, range.ToString(), value);
}

}  // namespace vilc
