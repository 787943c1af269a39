#pragma once

// `vilc bench ilc`: the kinematic-only convergence study of the learning
// laws (sim/ilc_study.h). Prints JSON.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

void RegisterIlcCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
