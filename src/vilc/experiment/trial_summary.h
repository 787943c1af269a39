#pragma once

// The session's completed runs as one trial of summary.json (docs/report.md):
// per run the estimated and true ATE, joint errors, counts; the convergence
// run (thesis Table 4.6), the final ATE over the last 5 runs, the dynamic ATE
// (Table 4.7, with the mean flange acceleration at the high-acceleration
// waypoints and, with a payload mass, its inertial force) and the execution
// times (Table 4.8), and for a trial without learning the ATE of every run
// against run 1 (Fig. 4.9).

#include "vilc/drivers/cell.h"
#include "vilc/report/trial_record.h"
#include "vilc/session/session.h"
#include "vilc/util/status.h"

namespace vilc {

// `speed` is the speed override the runs were made with; `cell` gives the
// kinematics of the accelerations and camera poses.
StatusOr<report::TrialRecord> TrialSummary(const Session& session, double speed,
                                           const CellModel& cell);

}  // namespace vilc
