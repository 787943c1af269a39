#pragma once

// `vilc calibrate camera | hand-eye` and `vilc camera limits`: intrinsic
// calibration from chessboard images, eye-in-hand calibration of the camera
// on the flange (the hand-eye file the rig description reads), and the
// camera-selection limits of thesis section 3.1.2.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

// The callbacks write results to `out`, progress and diagnostics to `err`,
// and their exit code to `*exit_code` (codes in cli.h).
void RegisterCameraCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
