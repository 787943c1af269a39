#pragma once

// The built-in ABB IRB 120 (3 kg / 0.58 m): standard DH model whose flange
// frame equals ROS-Industrial's `tool0` (z out of the mounting flange, x
// pointing down at q = 0), joint ranges and maximum speeds from the product
// specification (thesis Table 4.2).
//
// Link dimensions (product manual, mm): base to axis 2 = 290, upper arm 270,
// axis 3 to forearm axis offset 70, forearm 302, wrist centre to flange 72.
// At q = 0 the arm points up with the forearm horizontal and the flange is at
// [0.374, 0, 0.630] m.

#include <vector>

#include "vilc/robot/kinematic_model.h"

namespace vilc {

// Standard DH table (a, alpha, d, theta offset) of the IRB 120.
std::vector<DhRow> Irb120DhTable();
// Joint ranges (rad) and maximum joint speeds (rad/s) of thesis Table 4.2.
std::vector<JointLimit> Irb120JointLimits();
KinematicModel Irb120Model();

}  // namespace vilc
