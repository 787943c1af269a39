#pragma once

// The camera-selection limits of thesis section 3.1.2 (camera_limits.h) as
// a person reads them (mm, degrees, Hz, with the equation numbers) and as
// JSON in SI units (`vilc camera limits [--json]`).

#include <string>

#include "vilc/camera/camera_limits.h"

namespace vilc {

// The spec's name, working distance and overlap, then every limit; keys as
// the CameraLimits fields; 2-space indented.
std::string CameraLimitsJson(const CameraSpec& spec, const CameraLimits& limits);

// A header line with the spec, then one line per limit.
std::string CameraLimitsText(const CameraSpec& spec, const CameraLimits& limits);

}  // namespace vilc
