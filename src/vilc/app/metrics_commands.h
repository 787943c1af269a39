#pragma once

// `vilc metrics ate`: the absolute trajectory error between two TUM
// trajectories (thesis eqs. 2.36-2.41), associated by timestamp, optionally
// after a rigid (Umeyama) alignment as `evo_ape --align` does.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

void RegisterMetricsCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
