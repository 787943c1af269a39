#pragma once

// The `vilc` command line: one CLI11 application whose subcommands are
// registered by each command group (robot_commands.h, ...).
//
// Exit codes: 0 success; 2 invalid input or usage; 3 the computation ran
// but did not succeed (e.g. IK did not converge; the JSON still says why).

#include <ostream>
#include <string>
#include <vector>

#include "vilc/util/status.h"

namespace vilc {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInvalidInput = 2;
inline constexpr int kExitNotSolved = 3;

// Parses and runs one command line, writing results to `out` and
// diagnostics to `err`. Never throws.
int RunVilc(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

// For the commands: writes "error: <message>" to `err` and returns `code`.
int ReportError(std::ostream& err, const Status& status, int code = kExitInvalidInput);
// Writes the JSON result and a newline to `out` and returns kExitOk; a
// result that could not be given (a figure that is not a finite number,
// util/json_check.h) is written to `err` as ReportError does, with kExitNotSolved.
int PrintJson(std::ostream& out, std::ostream& err, const StatusOr<std::string>& json);
// Writes "warning: <w>" for each warning.
void ReportWarnings(std::ostream& err, const std::vector<std::string>& warnings);

}  // namespace vilc
