#pragma once

// Joint waypoints as CSV, the table format of a session (docs/design.md):
//
//   waypoint,time,q1,q2,q3,q4,q5,q6
//   0,0.000000,0.1,-0.2,...
//
// One row per waypoint, numbered 0, 1, ... in order; angles in radians
// (metres for prismatic joints), time in seconds. The `time` column is
// optional (commanded waypoints have none; recorded joints carry the time each
// image was taken). Values are written with 17 significant digits, so a table
// reads back bit-identical. Lines starting with '#' are comments.

#include <string>
#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

struct JointTable {
  std::vector<JointVector> joints;
  std::vector<double> times;  // empty, or one per row

  bool has_times() const { return !times.empty(); }
  int joint_count() const { return joints.empty() ? 0 : static_cast<int>(joints.front().size()); }
};

// No robot joint turns more than 16 times, nor slides 100 m: a larger value
// in a joint table is a corrupt file, not a position.
inline constexpr double kMaxJointMagnitude = 100.0;  // rad or m

// Rejects a missing or unknown header, rows of the wrong width, waypoint
// numbers out of sequence, non-finite values, joint values beyond
// kMaxJointMagnitude, and times that are negative or not increasing, naming
// the line.
// `expected_joints` > 0 also checks the joint count.
StatusOr<JointTable> ParseJointTable(const std::string& text, int expected_joints = -1);
StatusOr<JointTable> ReadJointTable(const std::string& path, int expected_joints = -1);

// Contract: all rows have the same size, and times is empty or one per row.
std::string FormatJointTable(const JointTable& table);
// Atomic: the file is complete or untouched.
Status WriteJointTable(const std::string& path, const JointTable& table);

}  // namespace vilc
