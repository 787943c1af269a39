#pragma once

// Sessions to and from ROS 1 bags (drivers/ros_bag.h, docs/bags.md):
//
//   vilc bag export SESSION OUT.bag [--compression none|lz4|bz2]
//   vilc bag import BAG --out SESSION [--image-topic T] [--joint-topic J]
//       [--camera-info-topic C] [--commanded-topic K] [--waypoints FILE]
//       [--rig FILE] [--tolerance RAD] [--run-gap S]
//
// Warnings (image conversions, joint names taken in order) go to stderr with
// their counts.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

void RegisterBagCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
