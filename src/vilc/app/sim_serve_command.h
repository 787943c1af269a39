#pragma once

// `vilc sim serve --protocol abb|ur --port N`: the simulated cell behind a
// robot controller's protocol on loopback (drivers/controller_standin.h),
// until SIGINT or SIGTERM. A session with `robot: {driver: abb, host:
// 127.0.0.1, port: N}` (or ur) and the simulated camera then runs through
// the real driver (configs/experiments/loopback_abb.yaml, loopback_ur.yaml).
//
// `vilc sim serve --protocol ros [--master URI]`: the simulated cell on ROS 1
// topics (drivers/ros_standin.h) as node /vilc_cell of the master (default
// ROS_MASTER_URI), for vilc's ROS node; --port does not apply.

#include <CLI/CLI.hpp>

#include <ostream>

namespace vilc {

void RegisterSimServeCommand(CLI::App* sim, std::ostream& out, std::ostream& err, int* exit_code);

}  // namespace vilc
