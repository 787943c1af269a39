#pragma once

// The path of the thesis experiment (4.1.5, Fig. 4.3): a closed triangle
// A -> B -> C -> A of flange positions in front of the IRB 120, 23 waypoints
// evenly spaced along the perimeter with the corners B and C as waypoints
// (the two sharp turning points where the thesis measured the largest
// accelerations, around waypoints 7-8 and 14-15). The flange keeps one
// orientation: its z axis (the camera's viewing direction with the shipped
// rig) points forward, away from the robot, tilted 30 degrees down, which
// keeps the wrist (q5) well away from its singularity along the whole path.

#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

struct ThesisPath {
  std::vector<Pose> base_from_flange;  // 23 poses
  std::vector<JointVector> joints;     // IK of each pose, one continuous arm branch
  int corner_b = 0;                    // waypoint index of corner B
  int corner_c = 0;                    // waypoint index of corner C
};

inline constexpr int kThesisWaypoints = 23;

// Corner positions of the triangle in the base frame (m): a vertical
// triangle 0.30 m in front of axis 1, sides 0.24, 0.20, 0.20 m (perimeter
// 0.64 m, which the thesis' 10 % trial covers at its measured 0.049 m/s in
// about 13 s).
Eigen::Vector3d ThesisCornerA();
Eigen::Vector3d ThesisCornerB();
Eigen::Vector3d ThesisCornerC();

// Fails if a pose is not reachable on one branch from the first solution.
StatusOr<ThesisPath> MakeThesisPath(const KinematicModel& robot);

// Joint acceleration limits assumed for the IRB 120 (rad/s^2); ABB does not
// publish them. Chosen so the thesis trajectory at 100 % speed is
// velocity-limited on most segments, as an industrial arm of this size is.
JointVector Irb120NominalAccelerationLimits();

}  // namespace vilc
