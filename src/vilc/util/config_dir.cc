#include "vilc/util/config_dir.h"

namespace vilc {

// configs/ of the source tree this library was built from.
std::string ShippedConfigDir() { return VILC_CONFIG_DIR; }

}  // namespace vilc
