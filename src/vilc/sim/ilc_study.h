#pragma once

// The kinematic-only convergence study of the learning laws (`vilc bench
// ilc`; issue "learning control", acceptance 5). The simulator's truth model
// (sim/robot_truth.h) with kinematic errors executes the commanded waypoints
// of the thesis path; a perfect sensor reports the camera deviation from the
// reference run of the nominal robot (no images); the joint errors come from
// IK (ilc/joint_error.h) and every law learns from them, the thesis law
// being the baseline of the same run.

#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vilc/ilc/controller.h"
#include "vilc/util/status.h"

namespace vilc {

struct IlcStudyOptions {
  std::vector<LearningLawKind> laws = {LearningLawKind::kThesis, LearningLawKind::kNormOptimal,
                                       LearningLawKind::kAdaptive};
  int runs = 40;                // runs per law
  double speed_override = 0.1;  // time parameterization of the path (thesis 10 % trial)
  // Kinematic errors of the true arm in the later runs (the reference run is
  // the nominal arm): DH joint offsets (rad) and link length errors (m).
  // Chosen so the first run starts at about 0.25 m / 0.35 rad camera ATE
  // (thesis eqs. 2.39-2.40): the joint offsets give the rotation and, through
  // the lever arm of eq. 2.37, most of the position error; a base height
  // error d1 of 6 cm adds the rest and, with the millimetre link errors, makes
  // the plant differ from the identity the laws assume. (d1 >= 9 cm puts
  // corner C out of the nominal arm's reach.)
  std::vector<double> joint_offset = {0.1, -0.1, 0.12, 0.2, -0.08, 0.18};
  std::vector<double> a_error = {0.002, -0.003, 0.0015, 0.0, 0.0, 0.0};
  std::vector<double> d_error = {0.06, 0.0, 0.0, -0.002, 0.001, 0.0015};
  double max_step = 0.2;  // rad per waypoint and run
  StopCriteria stop;      // 3 mm / 4 mrad (Table 4.6)
};

struct IlcStudyRun {
  double ate_position = 0.0;  // m, thesis eq. 2.40, reference vs observed camera poses
  double ate_rotation = 0.0;  // rad
  double joint_error_rms = 0.0;
  int waypoints_not_usable = 0;
  int waypoints_clamped = 0;
  bool rolled_back = false;
  std::map<std::string, int> flags;  // waypoints per SafetyFlag name
};

struct IlcStudyLaw {
  LearningLawKind law = LearningLawKind::kThesis;
  std::vector<IlcStudyRun> runs;            // runs[j - 1] = run j (u_1 = q_gt)
  int runs_to_threshold = -1;               // first run below both thresholds, -1 if none
  int convergence_iteration_position = -1;  // Table 4.6 (+-5-run window), -1 if none
  int convergence_iteration_rotation = -1;
};

struct IlcStudy {
  std::vector<IlcStudyLaw> laws;
  // Per law: the convergence figures, the runs-to-threshold ratio against
  // the thesis law, the ATE and joint error curves and the safety counts;
  // 2-space indented. An error naming the field when a figure is not a
  // finite number (a law that diverged).
  StatusOr<std::string> ToJson() const;
};

// Errors: no run, no law, not 6 values per DH error.
StatusOr<IlcStudy> RunIlcStudy(const IlcStudyOptions& options);

// "thesis,adaptive" -> {"thesis", "adaptive"}; empty names are dropped.
std::vector<std::string> SplitLawNames(std::string_view text);

// Study settings given as text (`vilc bench ilc`): comma-separated laws and,
// when not empty, the 6 values of each DH error.
struct IlcStudyText {
  std::string laws = "thesis,norm-optimal,adaptive";
  std::string joint_offset;
  std::string a_error;
  std::string d_error;
};

// `options` with the settings of `text`, the laws parsed; errors name the
// flag ("--a-error: ...", "--laws: unknown learning law 'p-type' (thesis, ...)").
StatusOr<IlcStudyOptions> ApplyStudyText(IlcStudyOptions options, const IlcStudyText& text);

}  // namespace vilc
