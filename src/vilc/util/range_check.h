#pragma once

// The accepted range of a number read from a file or an option, with its
// unit, for the range checks at vilc's boundaries: a value outside is an
// error that names the value and the range ("max_step must be in (0, 1]
// rad per run, got 1e+300"). NaN is never in a range; infinity only in one
// whose bound is infinite.

#include <string>
#include <string_view>

#include "vilc/util/status.h"

namespace vilc {

struct ValueRange {
  double min = 0.0;
  double max = 0.0;
  bool min_open = false;  // (min, ...: min itself is outside
  bool max_open = false;  // ..., max): max itself is outside
  const char* unit = "";  // "rad", "m", "px", ... appended to the range

  bool Contains(double value) const;
  // "(0, 1] rad", "[0, 100] kg".
  std::string ToString() const;
};

// [min, max] and (min, max].
constexpr ValueRange ClosedRange(double min, double max, const char* unit = "") {
  return {min, max, false, false, unit};
}
constexpr ValueRange PositiveRange(double max, const char* unit = "") {
  return {0.0, max, true, false, unit};
}

// Ok when `value` is in `range`; otherwise kInvalidArgument
// "NAME must be in RANGE, got VALUE".
Status CheckRange(std::string_view name, double value, const ValueRange& range);

}  // namespace vilc
