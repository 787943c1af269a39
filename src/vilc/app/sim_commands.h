#pragma once

// `vilc sim render`: one image (and optionally its metric depth) of the
// simulated cell from a camera pose or from a waypoint of the thesis path.

#include <CLI/CLI.hpp>

#include <ostream>
#include <string>

#include "vilc/sim/scenario.h"
#include "vilc/util/config_dir.h"
#include "vilc/util/status.h"

namespace vilc {

void RegisterSimCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
