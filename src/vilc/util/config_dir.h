#pragma once

// Where the shipped configuration files (configs/: cameras, rigs, scenes,
// scenarios, the demo plan) are found at run time.

#include <string>

namespace vilc {

// The directory of the shipped configuration files.
std::string ShippedConfigDir();

}  // namespace vilc
