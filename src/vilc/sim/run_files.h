#pragma once

// Runs of the simulated cell on disk (`vilc sim run | path | report`,
// docs/sim.md): the scenario chosen by name with command-line overrides,
// the run directory (images/NNNN.png, joints.csv with the image times,
// commanded.csv, run.yaml, and truth/ for metrics only), and the text and
// JSON forms of a run and of a scenario's errors without learning.

#include <memory>
#include <string>
#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/sim/scenario.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/util/file_io.h"
#include "vilc/util/status.h"

namespace vilc {

// A scenario preset name (thesis, cobot) or scenario YAML, with overrides.
struct ScenarioChoice {
  std::string scenario = "thesis";
  std::string camera;  // overrides the scenario's camera file when set
  double speed = 0.0;  // overrides the scenario's speed when != 0; must be in (0, 1]
};

StatusOr<Scenario> ResolveScenario(const ScenarioChoice& choice);

// The simulated cell of the chosen scenario (its scenario() has the overrides applied).
StatusOr<std::unique_ptr<SimulatedCell>> CreateCell(const ScenarioChoice& choice, bool render);

// Writes the commanded waypoints of the chosen scenario's nominal path
// (robot/joint_table.h) to `out`; returns their number.
StatusOr<size_t> WriteNominalPath(const ScenarioChoice& choice, const std::string& out);

struct SimRunRequest {
  ScenarioChoice scenario;
  std::string commanded;  // waypoints CSV (robot/joint_table.h); empty: the nominal path
  int run = 1;            // 0 = the reference run
  std::string out;        // the run directory to create (must not exist or be empty)
  bool truth_depth = false;
};

// What a run needs before it executes: the staged output directory (an
// existing run is refused before any work), the cell and the commands.
struct SimRunSetup {
  StagedDirectory staged;
  std::unique_ptr<SimulatedCell> cell;
  std::vector<JointVector> commanded;
};

StatusOr<SimRunSetup> PrepareSimRun(const SimRunRequest& request);

// run.yaml: scenario, file, seed, run, waypoints, speed, profile, duration,
// gain, blur samples and warnings.
std::string RunYaml(const Scenario& scenario, const SimulatedRun& run, size_t commanded);

// Writes the run directory into setup.staged and commits it.
Status WriteRunDirectory(SimRunSetup& setup, const SimulatedRun& run);

// The run as one line of JSON (out, scenario, run, waypoints, duration_s, gain) or one line of
// text. The JSON is an error naming the field when a figure is not a finite number.
StatusOr<std::string> SimulatedRunJson(const SimRunSetup& setup, const SimulatedRun& run);
std::string SimulatedRunText(const SimRunSetup& setup, const SimulatedRun& run);

// The errors as one line of JSON (scenario, speed, initial_ate, drift_end,
// the drift curve; ATEs as {position_m, rotation_rad}) or three lines of text.
// The JSON is an error naming the field when a figure is not a finite number.
StatusOr<std::string> ScenarioErrorsJson(const Scenario& scenario, const ScenarioErrors& errors);
std::string ScenarioErrorsText(const Scenario& scenario, const ScenarioErrors& errors);

}  // namespace vilc
