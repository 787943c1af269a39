#pragma once

// Trajectory metrics beyond the ATE of trajectory_error.h (thesis 2.7.2,
// 4.1.4, 4.1.5; docs/method.md §7):
//  - velocities by finite differences over the waypoint times (M56);
//  - relative error over sub-trajectories of `delta` waypoints (M57);
//  - per-joint error statistics over the waypoints;
//  - the convergence iteration of thesis Table 4.6: the first run whose
//    error, averaged over the runs within +-5 of it, is below a threshold;
//  - the dynamic ATE of thesis Table 4.7: the errors at high-acceleration
//    waypoints minus the mean (static) error of the low-acceleration ones;
//  - signal-to-noise ratio of pose deviation estimates (M58);
//  - association of two stamped trajectories by timestamp and the rigid
//    (Umeyama, no scale) alignment used by evo's `evo_ape --align`.

#include <optional>
#include <vector>

#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/se3.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

// M56: central differences inside, one-sided at the ends. Invalid input:
// fewer than 2 poses, a length mismatch, or times that do not increase.
StatusOr<std::vector<Eigen::Vector3d>> FiniteDifferenceVelocities(const std::vector<Pose>& poses,
                                                                  const std::vector<double>& times);

// |a_i| of the positions of `poses`: central differences of the M56
// velocities (one-sided at the ends), the numerical differentiation of the
// end-effector position behind thesis Fig. 4.4 and Table 4.7. Exact inside
// (indices 2..N-3) for a path quadratic in time sampled uniformly. Same
// invalid input as FiniteDifferenceVelocities.
StatusOr<std::vector<double>> FiniteDifferenceAccelerations(const std::vector<Pose>& poses,
                                                            const std::vector<double>& times);

struct RelativeError {
  int delta = 0;            // waypoints per sub-trajectory
  int pairs = 0;            // number of sub-trajectories (N - delta)
  double rms_position = 0;  // m
  double rms_rotation = 0;  // rad
  double median_position = 0;
  double median_rotation = 0;
  double max_position = 0;
  double max_rotation = 0;
};
// M57: E_i = (T^_i^-1 T^_{i+delta})^-1 (T_i^-1 T_{i+delta}). Invalid input:
// mismatched lengths, delta < 1 or delta >= N.
StatusOr<RelativeError> ComputeRelativeError(const std::vector<Pose>& truth,
                                             const std::vector<Pose>& estimate, int delta);

struct JointErrorStatistics {
  Eigen::VectorXd rms;      // per joint, over the waypoints (rad)
  Eigen::VectorXd mean;     // signed mean per joint
  Eigen::VectorXd max_abs;  // largest |e| per joint
};
// Invalid input: no waypoints, or waypoints of different joint counts.
StatusOr<JointErrorStatistics> ComputeJointErrorStatistics(const std::vector<JointVector>& errors);

// Thesis Table 4.6: the first run r (1-based) with
// mean(error[max(1, r - h) .. min(R, r + h)]) < threshold, h = half_window;
// empty if there is none. Runs near the end average over the runs that exist.
std::optional<int> ConvergenceIteration(const std::vector<double>& error_per_run, double threshold,
                                        int half_window = 5);

struct DynamicAte {
  int high_count = 0;  // waypoints with |a| >= threshold
  int low_count = 0;
  double ate_position = 0.0;   // m, RMS of |dp_i - mean_low(dp)| over the high waypoints
  double ate_rotation = 0.0;   // rad, RMS of |dphi_i - mean_low(dphi)|
  double mean_position = 0.0;  // mean and standard deviation of the same norms
  double std_position = 0.0;   // (Table 4.7 reports mean +- std)
  double mean_rotation = 0.0;
  double std_rotation = 0.0;
};
// Per-waypoint errors dp_i (M53) and dphi_i = Log(dR_i) (M52); `acceleration`
// is the magnitude of the TCP acceleration at each waypoint (m/s^2).
// Invalid input: mismatched lengths, or no high or no low waypoint.
StatusOr<DynamicAte> ComputeDynamicAte(const std::vector<Pose>& truth,
                                       const std::vector<Pose>& estimate,
                                       const std::vector<double>& acceleration, double threshold);

struct SignalToNoise {
  double snr_position = 0.0;  // signal / RMS translation error
  double snr_rotation = 0.0;
  double signal_position = 0.0;  // RMS |t_k| (m)
  double signal_rotation = 0.0;  // RMS angle(R_k) (rad)
  double noise_position = 0.0;   // RMS |t^_k - t_k| (m)
  double noise_rotation = 0.0;   // RMS angle(R^_k^T R_k) (rad)
};
// M58 over K trials of true deviations (R_k, t_k) and their estimates. A
// noise of 0 gives an infinite ratio. Invalid input: mismatched or empty.
StatusOr<SignalToNoise> ComputeSignalToNoise(const std::vector<Pose>& true_deviation,
                                             const std::vector<Pose>& estimated_deviation);

// Pairs (reference index, estimate index) whose stamps differ by at most
// `max_difference` seconds: each reference pose takes the nearest estimate,
// each estimate is used once (as evo's `associate`).
std::vector<std::pair<size_t, size_t>> AssociateByTimestamp(
    const std::vector<StampedPose>& reference, const std::vector<StampedPose>& estimate,
    double max_difference);

// The rigid transform A minimising sum |p_i - A p^_i|^2 (Umeyama 1991,
// without scale; Eigen::umeyama). Invalid input: fewer than 3 pairs or a
// mismatch; degenerate (collinear) positions fail.
StatusOr<Pose> AlignRigid(const std::vector<Pose>& truth, const std::vector<Pose>& estimate);

enum class Alignment { kNone, kSe3 };

struct StampedTrajectoryError {
  TrajectoryError error;  // thesis eqs. 2.36-2.41 after the alignment, velocities by M56
  int pairs = 0;
  Pose alignment = Pose::Identity();  // applied to the estimate
};
// Associates, aligns (optionally) and evaluates two TUM trajectories.
// Invalid input: fewer than 2 associated pairs (3 for kSe3).
StatusOr<StampedTrajectoryError> ComputeStampedTrajectoryError(
    const std::vector<StampedPose>& reference, const std::vector<StampedPose>& estimate,
    Alignment alignment, double max_difference = 0.01);

}  // namespace vilc
