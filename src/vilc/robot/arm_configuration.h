#pragma once

// The arm configuration ("branch") of a 6R arm with a spherical wrist: the
// three binary choices that distinguish its up to eight IK solutions
// (docs/method.md M20). Each sign flips only when the arm passes through the
// matching singularity, so two joint vectors with equal signs lie on the same
// branch. The ILC uses this to make sure a correction never flips the arm.
//
//   shoulder = sign(z1 . (z2 x (c - o1)))   wrist centre in front of / behind axis 1
//   elbow    = sign(z2 . ((o3 - o2) x (c - o3)))   elbow up / down
//   wrist    = sign(z5 . (z4 x z6))   wrist flip (sign of sin q5 for most arms)
//
// with z_i, o_i the world axis direction and a point of joint i, and c the
// wrist centre (intersection of axes 4, 5, 6).

#include <optional>
#include <string>

#include "vilc/robot/kinematic_model.h"

namespace vilc {

struct ArmConfiguration {
  int shoulder = 0;  // +1 / -1, 0 within the singularity tolerance
  int elbow = 0;
  int wrist = 0;

  bool operator==(const ArmConfiguration&) const = default;
  std::string ToString() const;
};

// Quantities smaller than this (m^2 or dimensionless) count as singular (sign 0).
inline constexpr double kConfigurationSingularTolerance = 1e-9;

// Empty unless the model is a 6R chain whose last three axes meet in a point
// (within 1e-6 m) with parallel axes 2 and 3.
std::optional<ArmConfiguration> SphericalWristConfiguration(const KinematicModel& model,
                                                            const JointVector& q);

// Among the joint vectors that put the flange exactly where q does, the one
// nearest `seed` (Euclidean) that lies within the limits and, for a
// spherical wrist, on the seed's wrist branch (unless the seed's wrist is
// singular). The copies of q considered:
//   - every revolute joint shifted by a multiple of 2 pi;
//   - the wrist flip (q4 + pi, -q5, q6 + pi): Rot(z4, pi) Rot(z5, -q5)
//     Rot(z6, pi) = Rot(z5, q5) when z4 and z6 are parallel at q5 = 0 and z5
//     is perpendicular to them; used only if the flange pose agrees within
//     1e-9 m / rad, so other wrists keep their q.
// An IK from `seed` that needed random restarts may land on such a copy, a
// whole turn or the flipped wrist away from the motion the pose change asks
// for. Returns q when no copy qualifies.
// Preconditions (contract): q and seed have num_joints() entries.
JointVector NearestOnSeedBranch(const KinematicModel& model, const JointVector& q,
                                const JointVector& seed);

}  // namespace vilc
