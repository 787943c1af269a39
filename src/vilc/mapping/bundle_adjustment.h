#pragma once

// Bundle adjustment of a triangulated feature map with the known camera
// poses as priors (not in the thesis, which triangulates from the robot's
// poses as they are: thesis 3.2.1).
//
// The robot's poses of the reference run are FK(q) * flange_from_camera of
// the nominal model. The real arm differs from it (DH errors, joint
// elasticity, the camera mount's sag) by about a millimetre and a milliradian,
// and differently at every waypoint. Triangulated from those poses, the map's
// points are inconsistent with the images by a fraction of a pixel, and the
// depths the visual odometry takes from the map carry errors of a few
// percent. Then the odometry's estimate of a small deviation is off by
// several tenths of a millimetre, independent of the pixel noise
// (docs/mapping.md, measurements).
//
// The adjustment solves, over every usable image's pose and every
// triangulated point,
//
//   min  sum_obs rho(|| f * (pi(R_i X_t + t_i) - x_it) ||^2 / sigma_px^2)
//      + sum_i || log(R0_i^T R_i) ||^2 / sigma_r^2 + || c_i - c0_i ||^2 / sigma_c^2
//
// with pi the perspective division, x_it the undistorted normalised ray of
// the observation, f the focal lengths, rho Huber, c_i = -R_i^T t_i the
// camera centre and (R0_i, c0_i) the known pose. The priors fix the gauge
// (position, orientation and scale of the map). Afterwards every image's
// pose is the refined one, every point is refined, and every depth is that
// of the refined point in the refined camera; observations whose
// reprojection error exceeds max_reprojection_px lose their depth.
//
// Deterministic: one thread and a fixed order of residual blocks.

#include <string>

#include "vilc/util/status.h"

namespace vilc {

struct FeatureMap;  // feature_map.h, which holds these options in MapOptions

struct BundleAdjustmentOptions {
  bool enabled = true;
  double pixel_sigma = 1.0;            // keypoint noise, pixels
  double huber_sigmas = 3.0;           // Huber threshold in units of pixel_sigma
  double prior_position_sigma = 5e-3;  // m: how far the known camera centres may be off
  double prior_rotation_sigma = 5e-3;  // rad
  double max_reprojection_px = 2.0;    // after the adjustment, larger errors lose their depth
  int max_iterations = 50;
  // Positive, finite sigmas, huber_sigmas and max_reprojection_px;
  // max_iterations >= 1. The message names the field.
  Status Validate() const;
};

struct BundleAdjustmentReport {
  bool ran = false;
  int cameras = 0;
  int points = 0;
  int observations = 0;
  int iterations = 0;
  bool converged = false;
  double initial_rms_px = 0.0;  // reprojection error over the observations used
  double final_rms_px = 0.0;
  double largest_position_change = 0.0;  // m, over the cameras
  double largest_rotation_change = 0.0;  // rad
  // Depths removed: observations above max_reprojection_px afterwards, and
  // those of tracks left with fewer than two observations within it.
  int depths_removed = 0;
  std::string message;
};

// Refines `map` in place. Fails (map unchanged) with a message for invalid
// options (Validate), or when the solver fails or the problem is empty.
Status AdjustFeatureMap(const BundleAdjustmentOptions& options, FeatureMap* map,
                        BundleAdjustmentReport* report = nullptr);

}  // namespace vilc
