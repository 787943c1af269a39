#pragma once

// Serial chains from URDF (parsed with urdfdom): the joints from `base_link`
// down to `tip_link`; revolute, continuous and prismatic joints become
// movable joints with their position and velocity limits, fixed joints are
// folded into the neighbouring transforms. The flange of the model is the tip
// link's frame.

#include <string>

#include "vilc/robot/kinematic_model.h"

namespace vilc {

// Empty `base_link` selects the URDF root; empty `tip_link` selects the only
// leaf link, or `tool0` when there are several leaves and one is named so
// (otherwise an error listing them).
StatusOr<KinematicModel> ParseUrdfModel(const std::string& xml, const std::string& base_link = "",
                                        const std::string& tip_link = "");
StatusOr<KinematicModel> LoadUrdfModel(const std::string& path, const std::string& base_link = "",
                                       const std::string& tip_link = "");

}  // namespace vilc
