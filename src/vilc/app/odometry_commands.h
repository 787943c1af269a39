#pragma once

// `vilc estimate-pair`: the pose deviation between a reference image with depth and a
// current image (docs/odometry.md). `vilc snr-study`: the SNR study of thesis 4.1.4.

#include <ostream>

#include <CLI/CLI.hpp>

namespace vilc {

void RegisterOdometryCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
