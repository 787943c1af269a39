#pragma once

// The absolute trajectory error between two TUM trajectory files (`vilc
// metrics ate`; thesis eqs. 2.36-2.41), associated by timestamp, optionally
// after a rigid (Umeyama) alignment as `evo_ape --align` does, and its text
// and JSON forms.

#include <string>

#include "vilc/metrics/trajectory_metrics.h"
#include "vilc/util/status.h"

namespace vilc {

struct AteFilesRequest {
  std::string reference;              // TUM trajectory
  std::string estimate;               // TUM trajectory
  std::string align = "none";         // none (thesis definition) or se3 (Umeyama, as evo)
  double max_time_difference = 0.01;  // s, of an associated pair; >= 0
};

StatusOr<StampedTrajectoryError> ComputeAteOfFiles(const AteFilesRequest& request);

// ate_position_m, ate_rotation_rad, ate_velocity_mps, pairs, the plain
// position RMS |p_i - p^_i| (evo_ape's translation APE) and the alignment;
// keys sorted, 2-space indented. An error naming the field when a figure is
// not a finite number (JSON has none).
StatusOr<std::string> AteJson(const StampedTrajectoryError& result, const std::string& align);
// The same figures on one line.
std::string AteText(const StampedTrajectoryError& result, const std::string& align);

}  // namespace vilc
