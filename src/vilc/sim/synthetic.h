#pragma once

// Synthetic two-view feature sets for the SNR study (thesis 4.1.4) and tests: random
// 3-D points in a box in reference-camera coordinates, projected without and with
// the displacement (R, t) = T_Cj_Cgt, Gaussian pixel noise on both projections, points
// outside either image dropped, and a share of the features given their depth.

#include <vector>

#include <Eigen/Core>

#include "vilc/camera/camera_model.h"
#include "vilc/geometry/se3.h"
#include "vilc/odometry/crlb.h"
#include "vilc/odometry/pose_solver.h"
#include "vilc/sim/random.h"

namespace vilc {

struct SyntheticOptions {
  int num_points = 1000;
  // Thesis Table 4.3: X, Y in [-5, 5] m, Z in [0, 10] m.
  Eigen::Vector3d box_min{-5.0, -5.0, 0.0};
  Eigen::Vector3d box_max{5.0, 5.0, 10.0};
  double depth_ratio = 1.0;  // share of the projected features with depth, [0, 1]
  double pixel_sigma = 0.0;  // px, on both images
  // num_points >= 0, a finite box with min <= max, depth_ratio in [0, 1] and a
  // finite pixel_sigma >= 0.
  Status Validate() const;
};

struct SyntheticFeatures {
  Correspondences matches;
  // The true points in the order of matches (with depth first), for the bound.
  std::vector<CrlbFeature> truth;
  int projected = 0;  // features visible in both images
};

// A feature with depth gets the point z K^-1 [u_ref; 1]: its true depth on the observed
// (noisy) reference ray, as a map built from the reference image has (docs/method.md M25).
// Throws ContractViolation on invalid options (call Validate first).
SyntheticFeatures MakeSyntheticFeatures(const CameraModel& camera,
                                        const Pose& current_from_reference,
                                        const SyntheticOptions& options,
                                        DeterministicRandom* random);

}  // namespace vilc
