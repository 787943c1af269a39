#pragma once

// Prediction of a drifting camera mount for the next run (docs/ilc.md,
// "Drift prediction"; docs/method.md M49g-M49j).
//
// A law that corrects the error of run j lags a disturbance that changes
// from run to run by about its change per run divided by the gain (a creeping
// mount, thesis Fig. 4.9). The predictor estimates that change in the frame
// where it happens, the camera mount, and hands the law the deviation expected
// in run j + 1 instead of the one seen in run j:
//
//   X_j[i]    = FK(q_j[i])^-1 T_W_Cgt[i] T_Cj_Cgt[i]^-1        mount seen (M49g)
//   xi_j[i]   = Log(X_{j-1}[i]^-1 X_j[i]) / (runs between)    change per run
//   r_j[i]    = gamma xi_j[i] + (1 - gamma) r_{j-1}[i]        over runs (M49h)
//   rbar_j    = Q(m r_j) / Q(m)                               along the path (M49i)
//   X^_{j+1}  = X_j Exp(beta rbar_j)                          expected mount
//   T_C^_Cgt  = (FK(q_j) X^_{j+1})^-1 T_W_Cgt                 expected deviation (M49j)
//
// q_j are the joints the run reached, Q the Gaussian filter along the
// waypoints (q_filter.h) and m the mask of waypoints with a rate. The
// smoothing along the path is what keeps the prediction stable near a wrist
// singularity: there the exact joint error of a waypoint swings the wrist
// (J4 against J6) by up to 0.25 rad per run, the measured mount then changes
// with the correction itself, and a per-waypoint rate extrapolation feeds
// that back (docs/ilc.md). The mount of a real cell creeps or warms up
// smoothly along the path, so the filter keeps the drift and drops the
// waypoint-to-waypoint part.

#include <vector>

#include "vilc/geometry/deviation.h"
#include "vilc/geometry/se3.h"
#include "vilc/ilc/joint_error.h"
#include "vilc/robot/kinematic_model.h"
#include "vilc/util/range_check.h"
#include "vilc/util/status.h"

namespace vilc {

// The accepted ranges (docs/ilc.md, "Ranges"): a gain above 2 predicts more
// than twice the change of the last run.
inline constexpr ValueRange kDriftGainRange = ClosedRange(0.0, 2.0);
inline constexpr ValueRange kRunSmoothingRange = PositiveRange(1.0);
inline constexpr ValueRange kWaypointSigmaRange = PositiveRange(1e3, "waypoints");

struct DriftPredictionOptions {
  // beta: the share of the estimated change per run that is predicted; 0 = off.
  double gain = 0.0;
  // gamma in (0, 1]: weight of the newest change in the rate (1 = the last
  // change only). Averaging damps the part of the change that the last
  // correction caused; a creep's rate changes by a few % per run, so the lag
  // of (1 - gamma) / gamma runs costs little.
  double run_smoothing = 0.5;
  // Standard deviation of the Gaussian along the path, in waypoints (> 0).
  double waypoint_sigma = 2.0;

  bool enabled() const { return gain > 0.0; }
  Status Validate() const;
};

class DriftPredictor {
 public:
  // `model` (the nominal kinematics) must outlive the predictor. Throws
  // ContractViolation on invalid options.
  DriftPredictor(const KinematicModel& model, const Pose& flange_from_camera,
                 DriftPredictionOptions options = {});

  // Feeds run `run` (>= 1, increasing; the same run again replaces it) and
  // returns the deviations expected in run + 1 at the same command (the
  // deviations themselves when the gain is 0; a prediction keeps the
  // status and covariance of the deviation it replaces). Failed
  // deviations pass through unchanged and do not update their waypoint.
  // Invalid input (a Status): different numbers of waypoints, deviations
  // and joints, a joint vector of the wrong size, a run that goes back.
  StatusOr<std::vector<CameraDeviation>> Predict(int run,
                                                 const std::vector<JointVector>& reference_joints,
                                                 const std::vector<CameraDeviation>& deviations,
                                                 const std::vector<JointVector>& run_joints);

  // The smoothed rate rbar of the last Predict (twist [rho; phi] per run, in
  // the camera frame), zero where no waypoint nearby has one.
  const std::vector<Vector6d>& rate() const { return smoothed_; }

 private:
  struct Waypoint {
    Pose mount = Pose::Identity();  // X of the last run that saw it
    int run = 0;                    // that run, 0 = never seen
    Vector6d rate = Vector6d::Zero();
    bool has_rate = false;
  };
  Status CheckInput(int run, const std::vector<JointVector>& reference_joints,
                    const std::vector<CameraDeviation>& deviations,
                    const std::vector<JointVector>& run_joints) const;
  void Smooth();

  const KinematicModel& model_;
  Pose flange_from_camera_;
  DriftPredictionOptions options_;
  std::vector<Waypoint> state_;     // after the last run fed
  std::vector<Waypoint> previous_;  // before it
  int last_run_ = 0;
  std::vector<Vector6d> smoothed_;
};

}  // namespace vilc
