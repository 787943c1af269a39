#pragma once

// One covariance convention from the odometry to the learning loop.
//
// The pose solver (pose_solver.h) estimates R on the SO(3) manifold with
// updates R <- Exp(delta) R, so PoseEstimate::covariance is that of
// [t; delta], delta a rotation perturbation on the left. Everything after
// the odometry (the session's deviations.csv, ilc/joint_error.h) uses the
// coordinates x = [t; theta] with R = Exp(theta). The two differ by the left
// Jacobian (docs/method.md M4): Exp(theta + d) ~= Exp(J_l(theta) d) Exp(theta),
// so delta = J_l(theta) d theta and
//
//   Sigma_x = A Sigma_[t;delta] A^T,   A = diag(I_3, J_l(theta)^-1).
//
// For |theta| = 0.3 rad, J_l^-1 differs from I by about |theta| / 2 = 15 %.
//
// DeviationFromEstimate is where an estimate leaves the odometry: the one
// place that turns the solver's PoseEstimate into the CameraDeviation
// (geometry/deviation.h) that the session stores and the ILC consumes.

#include <Eigen/Core>

#include "vilc/geometry/deviation.h"
#include "vilc/geometry/se3.h"
#include "vilc/odometry/pose_solver.h"

namespace vilc {

// Sigma_[t;theta] from Sigma_[t;delta] at the estimate's rotation vector theta.
Matrix6d RotationVectorCovariance(const Matrix6d& left_perturbation_covariance,
                                  const Eigen::Vector3d& rotation_vector);

// The deviation of a waypoint from the solver's estimate and the number of
// features matched for it: ok for a regular estimate, fallback when the
// run-level fallback replaced it (ApplyFallback), else failed; the estimate's
// status is kept as the reason. A usable one gets the estimate's T_Cj_Cgt and
// the covariance of [t; theta] (RotationVectorCovariance at theta =
// Log(R)); a failed one the identity and a zero covariance. The inliers are
// those with and without depth.
CameraDeviation DeviationFromEstimate(const PoseEstimate& estimate, int matches);

}  // namespace vilc
