#pragma once

// Cramer-Rao lower bound of the odometry estimate (docs/odometry.md, "Lower bound").
//
// Measurement model: every feature i is a true point X_i in reference-camera
// coordinates, seen in both images with independent isotropic Gaussian pixel noise:
//   u_ref,i = pi_K(X_i) + n,        n ~ N(0, sigma_ref^2 I)
//   u_cur,i = pi_K(R X_i + t) + n', n' ~ N(0, sigma_cur^2 I).
// Unknowns: the pose (t, delta) with R <- Exp(delta) R, and per feature nuisance
// parameters: for a feature with depth, the true reference pixel a_i (its depth z_i is
// known, X_i = z_i K^-1 [a_i; 1]); for a feature without depth, the whole point X_i (its
// ray and its unknown depth). The Fisher information of the pose is the Schur complement
// of the nuisance block, summed over features:
//   I = sum_i (A_i - B_i C_i^-1 B_i^T),   [A B; B^T C] = J_i^T W J_i,
// and every unbiased estimator has Cov >= I^-1.

#include <vector>

#include <Eigen/Core>

#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

struct CrlbFeature {
  Eigen::Vector3d point;  // true point, reference-camera coordinates
  bool has_depth = false;
};

// The bound I^-1 on the covariance of [t; delta]. Fails when the information is
// singular (e.g. no feature with depth: the scale of t is not observable).
StatusOr<Matrix6d> CramerRaoBound(const Eigen::Matrix3d& camera_matrix,
                                  const Pose& current_from_reference,
                                  const std::vector<CrlbFeature>& features, double sigma_current,
                                  double sigma_reference);

// The Fisher information itself (may be singular).
Matrix6d PoseFisherInformation(const Eigen::Matrix3d& camera_matrix,
                               const Pose& current_from_reference,
                               const std::vector<CrlbFeature>& features, double sigma_current,
                               double sigma_reference);

}  // namespace vilc
