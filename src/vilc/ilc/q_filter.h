#pragma once

// Zero-phase Q-filter along the trajectory (thesis 2.4.2, docs/method.md M50):
// a Gaussian FIR over the waypoint index, applied to each joint, with the
// kernel renormalised where it runs past either end. The kernel is
// symmetric, so the filter has no phase lag along the trajectory. It is
// applied to the accumulated correction, c_{j+1} = Q(c_j + delta_j); the
// nominal trajectory itself is never smoothed.

#include <Eigen/Core>

#include "vilc/util/range_check.h"
#include "vilc/util/status.h"

namespace vilc {

// The accepted ranges, in waypoints (docs/ilc.md, "Ranges").
inline constexpr ValueRange kQFilterSigmaRange = PositiveRange(1e3, "waypoints");
inline constexpr ValueRange kQFilterRadiusRange = ClosedRange(0.0, 1e4, "waypoints");

struct QFilterOptions {
  bool enabled = false;
  double sigma = 1.0;  // standard deviation of the kernel, in waypoints
  int radius = 0;      // half width in waypoints; 0 = ceil(3 sigma)
  Status Validate() const;
};

// Rows are waypoints, columns joints. Returns `signal` unchanged when disabled.
Eigen::MatrixXd ApplyQFilter(const QFilterOptions& options, const Eigen::MatrixXd& signal);

}  // namespace vilc
