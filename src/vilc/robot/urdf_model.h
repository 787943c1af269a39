#pragma once

// Serial chains from URDF (parsed with urdfdom): the joints from `base_link`
// down to `tip_link`; revolute, continuous and prismatic joints become
// movable joints with their position and velocity limits, fixed joints are
// folded into the neighbouring transforms. The flange of the model is the tip
// link's frame.
//
// Before urdfdom (TinyXML) sees the text, its size and element nesting are
// checked (util/input_limits.h): TinyXML recurses per element and a file
// nested 50,000 deep would overflow the stack. The limits of the chain must
// be plausible: position limits finite within kMaxJointMagnitude (joint
// tables refuse more) with lower < upper, velocity limits in (0, max] (0 is
// URDF's "unknown"), joint origins within kMaxUrdfLinkOffset of their parent.

#include <string>

#include "vilc/robot/kinematic_model.h"

namespace vilc {

// No joint of an industrial arm turns faster than about 50 rad/s (SCARA axis
// 4: 2600 deg/s); linear axes and gantries move below 10 m/s.
inline constexpr double kMaxUrdfRevoluteVelocity = 100.0;  // rad/s
inline constexpr double kMaxUrdfPrismaticVelocity = 20.0;  // m/s
// The largest arms reach 4 m, gantries and tracks some tens of metres.
inline constexpr double kMaxUrdfLinkOffset = 100.0;  // m

// Empty `base_link` selects the URDF root; empty `tip_link` selects the only
// leaf link, or `tool0` when there are several leaves and one is named so
// (otherwise an error listing them).
StatusOr<KinematicModel> ParseUrdfModel(const std::string& xml, const std::string& base_link = "",
                                        const std::string& tip_link = "");
StatusOr<KinematicModel> LoadUrdfModel(const std::string& path, const std::string& base_link = "",
                                       const std::string& tip_link = "");

}  // namespace vilc
