#pragma once

// `vilc sim render | run | path | report`: one image (and optionally its
// metric depth) of the simulated cell, a recorded run, the thesis path's
// commands, and a scenario's camera error without learning.

#include <CLI/CLI.hpp>

#include <ostream>

#include "vilc/util/config_dir.h"

namespace vilc {

void RegisterSimCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
