#pragma once

// Composing the statuses of nested validations: the first error of a list of
// checks, and the path of the option that failed before its message
// ("laws.adaptive: adaptive law needs max_gain in (0, 1], got 1.5").

#include <initializer_list>
#include <string>

#include "vilc/util/status.h"

namespace vilc {

// The first error of `checks`, in order, or ok.
Status FirstError(std::initializer_list<Status> checks);

// `status` with `path` before its message, the code kept; ok stays ok.
Status WithPath(const Status& status, const std::string& path);

}  // namespace vilc
