#pragma once

// `vilc robot fk | ik | ik-report`: forward and inverse kinematics of the
// built-in IRB 120 or any URDF chain, and a success/timing report of the IK
// solver for choosing its settings.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

// The callbacks write their result to `out`, diagnostics to `err`, and
// their exit code to `*exit_code` (codes in cli.h).
void RegisterRobotCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
