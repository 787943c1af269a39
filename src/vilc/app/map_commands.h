#pragma once

// `vilc map`: the reference feature map (thesis 3.2.1) from any list of
// images with known camera poses (TUM, world_from_camera), written as a
// binary map, a PLY point cloud and a JSON summary.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

void RegisterMapCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
