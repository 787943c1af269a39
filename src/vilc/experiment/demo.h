#pragma once

// `vilc demo`: the thesis experiment in simulation (docs/session.md, "The
// demo"). The trials come from a plan (configs/demo/plan.yaml): each is a
// session of the simulated cell under OUT/sessions/NAME, and each finished
// trial leaves its record OUT/trials/NAME.json; OUT/summary.json and the
// report page are assembled from the records. OUT/demo.json keeps the
// options the demo was started with and its compute time, so that an
// interrupted demo continues with `--resume` and trials run elsewhere
// (`--trials`) are assembled by copying their records.

#include <ostream>
#include <string>
#include <vector>

#include "vilc/ilc/learning_law.h"
#include "vilc/util/status.h"

namespace vilc {

// One trial of the plan.
struct DemoTrial {
  std::string kind = "learning";  // learning | static | drift
  LearningLawKind law = LearningLawKind::kThesis;
  double speed = 0.4;
  int runs = 0;
  bool drift_prediction = false;  // the law learns the mount's drift too

  bool learning() const { return kind == "learning"; }
  bool static_mount() const { return kind == "static"; }
};

struct DemoMode {
  std::string camera;  // camera file, relative to the plan's directory
  std::vector<DemoTrial> trials;
};

// The plan: the scenario, the settings every trial shares and the trials of
// the two modes (`default`, `full`).
struct DemoPlan {
  std::string scenario = "thesis";
  double max_step = 0.5;            // rad per run (safety.max_step)
  double stop_position_ate = 1e-9;  // m
  double stop_rotation_ate = 1e-9;  // rad
  double drift_gain = 1.0;          // drift_prediction.gain of trials that predict
  DemoMode default_mode;
  DemoMode full_mode;

  Status Validate() const;
};

// Reads and validates a plan; camera paths become absolute.
StatusOr<DemoPlan> LoadDemoPlan(const std::string& path);
// configs/demo/plan.yaml of the shipped configuration.
std::string ShippedDemoPlanPath();

struct DemoOptions {
  std::string out = "vilc_demo";
  std::string plan;    // empty: the shipped plan
  std::string camera;  // empty: the mode's camera of the plan
  bool full = false;
  int runs = 0;         // > 0: the runs of every trial, instead of the plan's
  bool resume = false;  // continue the demo in `out`, with the options it was started with
  std::vector<std::string> trials;  // non-empty: run only these trials now
  bool quiet = false;               // no progress lines
};

struct DemoOutcome {
  Status status;                     // ok, or why the demo stopped
  bool step_failed = false;          // a trial's step failed (not the demo's input)
  std::string message;               // the closing line
  int trials = 0;                    // of the mode
  std::vector<std::string> pending;  // trials not run yet
  double compute_time_s = 0.0;

  bool ok() const { return status.ok(); }
};

// Runs (or continues) the demo; progress lines go to `progress`.
DemoOutcome RunDemo(const DemoOptions& options, std::ostream& progress);

}  // namespace vilc
