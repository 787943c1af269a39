#pragma once

// TUM trajectory format: one pose per line, "t tx ty tz qx qy qz qw"
// (seconds, metres, unit quaternion x y z w), '#' starts a comment. It is the
// format of the TUM RGB-D benchmark, read by evo and most SLAM tools. vilc
// writes camera trajectories as `world_from_camera`.

#include <cstddef>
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
// Times are seconds, from a run's start or Unix time (TUM RGB-D's), so at
// most 1e10 s (the year 2286), and strictly increasing; positions are of a
// robot cell, at most 1000 m from its origin.
inline constexpr double kMaxTumTime = 1e10;
inline constexpr double kMaxTumPosition = 1000.0;
// A trajectory file of other tools may be long (2 million poses at about
// 130 bytes); larger files are refused before they are read.
inline constexpr std::size_t kMaxTumFileBytes = std::size_t{256} << 20;

StatusOr<std::vector<StampedPose>> ParseTumTrajectory(const std::string& text);
StatusOr<std::vector<StampedPose>> ReadTumTrajectory(const std::string& path);

// Full double precision, one line per pose; the quaternion has w >= 0.
std::string FormatTumTrajectory(const std::vector<StampedPose>& poses);
// Atomic: the file is complete or untouched. Poses the reader would refuse
// (non-finite, out of range, times not increasing) are an error and write
// nothing.
Status WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses);

}  // namespace vilc
