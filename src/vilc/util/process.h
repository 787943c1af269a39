#pragma once

// Running an external program (gnuplot for the plots) without a shell: the
// program and its arguments are passed as an argument vector, so no path or
// argument is ever parsed by a shell (a quote in a path is just a quote).

#include <string>
#include <vector>

#include "vilc/util/status.h"

namespace vilc {

// Runs `program` (looked up in PATH) with `args` in directory `dir`, stdin
// from /dev/null, stdout and stderr into the file `log`, and waits for it.
// Returns its exit code; an error when it cannot be started or is killed.
StatusOr<int> RunProgram(const std::string& program, const std::vector<std::string>& args,
                         const std::string& dir, const std::string& log);

}  // namespace vilc
