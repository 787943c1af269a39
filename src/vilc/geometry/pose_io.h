#pragma once

// TUM trajectory format: one pose per line, "t tx ty tz qx qy qz qw"
// (seconds, metres, unit quaternion x y z w), '#' starts a comment. It is the
// format of the TUM RGB-D benchmark, read by evo and most SLAM tools. vilc
// writes camera trajectories as `world_from_camera`.

#include <string>
#include <vector>

#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

struct StampedPose {
  double time = 0.0;  // s
  Pose pose = Pose::Identity();
};

// Quaternions whose norm differs from 1 by more than this are rejected
// rather than silently normalised (they indicate a corrupt or non-TUM file).
inline constexpr double kTumQuaternionNormTolerance = 1e-3;

StatusOr<std::vector<StampedPose>> ParseTumTrajectory(const std::string& text);
StatusOr<std::vector<StampedPose>> ReadTumTrajectory(const std::string& path);

// Full double precision, one line per pose; the quaternion has w >= 0.
std::string FormatTumTrajectory(const std::vector<StampedPose>& poses);
// Atomic: the file is complete or untouched.
Status WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses);

}  // namespace vilc
