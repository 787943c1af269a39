#pragma once

// A success and timing report of the IK solver on random reachable poses,
// for choosing its settings (`vilc robot ik-report`). Each sample draws
// joints uniformly within the limits (+-pi for an unlimited joint), takes
// their flange pose as the target and solves it twice: from a seed near the
// generating joints (within +-near_radius per joint, clamped to the limits;
// default settings: the seed's branch preferred) and from an independent
// random seed (branch policy "any"). A solve succeeds when the solution's
// own FK is within 1e-6 m and 1e-6 rad of the target and within the limits.

#include <cstdint>
#include <string>
#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

// A report of a million samples takes minutes; a radius over a full turn
// draws nothing a full turn does not.
inline constexpr int kMaxIkReportSamples = 1000000;
inline constexpr double kMaxNearRadius = 6.283185307179586;  // rad

struct IkReportOptions {
  int samples = 1000;
  uint64_t seed = 1;         // of the random joints and seeds
  double near_radius = 0.1;  // rad per joint
};

// The solves of one seeding scenario.
struct IkScenarioStats {
  int solved = 0;
  int same_branch = 0;  // solution on the generating joints' arm branch
  long iterations = 0;
  int max_restarts = 0;
  std::vector<double> microseconds;  // wall time of every solve
};

struct IkReport {
  std::string robot;
  IkReportOptions options;
  IkScenarioStats near_seed;
  IkScenarioStats random_seed;

  // Rates, median/p95/max/mean time and mean iterations of both scenarios
  // (the near one with its same-branch rate), 2-space indented; an error
  // naming the figure when one is not a finite number.
  StatusOr<std::string> ToJson() const;
  std::string Text() const;
};

// Errors: samples < 1 or near_radius <= 0.
StatusOr<IkReport> RunIkReport(const KinematicModel& model, const IkReportOptions& options);

}  // namespace vilc
