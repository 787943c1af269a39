#pragma once

// Text and JSON forms of forward and inverse kinematics results (what
// `vilc robot fk | ik` print), and the parsing of their inputs: joint
// vectors, flange poses and IK settings given as text.

#include <string>

#include "vilc/robot/inverse_kinematics.h"
#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

// Comma-separated joint values, as many as `model` has joints, each within
// kMaxJointMagnitude (joint_table.h); errors are prefixed by `what` (e.g.
// "--q: expected 6 values, got 2", "--q: q3 = 1e+308 is outside [-100, 100]").
StatusOr<JointVector> ParseJointVector(const std::string& text, const KinematicModel& model,
                                       const char* what);

// An IK target farther than this from the base is a typo or a corrupt number.
inline constexpr double kMaxTargetDistance = 1000.0;  // m
// Every rotation has a rotation vector of norm <= pi; up to 2 pi (the same
// rotation the long way round) is accepted.
inline constexpr double kMaxRotationVectorNorm = 6.283185307179586;  // rad

// Ok when every entry of `pose` is finite; otherwise an error naming `what`
// (a result that would print as null).
Status CheckFinitePose(const Pose& pose, const char* what);

// "any" | "prefer" (the seed's branch) | "require".
StatusOr<IkBranchPolicy> ParseIkBranchPolicy(const std::string& text);

// A flange pose as JSON: position (m), rotation vector (rad) and the 4x4
// matrix by rows; one line. An error naming the entry when one is not a
// finite number (CheckFinitePose refuses such a pose first).
StatusOr<std::string> FlangePoseJson(const Pose& base_from_flange);
// Two lines: position [m] and rotation vector [rad], 6 decimals.
std::string FlangePoseText(const Pose& base_from_flange);

// One IK query given as text: the target flange pose tx,ty,tz,rx,ry,rz (m,
// rotation vector rad), the seed joints and the solver settings.
struct IkQuery {
  std::string pose;
  std::string seed;
  double window = 0.0;  // search window around the seed (rad); ...
  int iteration = -1;   // ... or, when >= 0, the shrinking window of thesis eq. 3.20
  std::string branch = "prefer";
  int max_restarts = IkOptions{}.max_restarts;
};

// Parses the query (pose, seed, then the settings) and solves it. A status
// for malformed input (a target beyond kMaxTargetDistance or a rotation
// vector longer than kMaxRotationVectorNorm included) and for a non-finite
// solution; the solver's own outcome is in the IkResult.
StatusOr<IkResult> SolveIkQuery(const KinematicModel& model, const IkQuery& query);

// The result as one line of JSON (status, q, errors, iterations, restarts,
// message when set), or as text. The JSON is an error naming the entry when
// one is not a finite number (SolveIkQuery refuses such a result first).
StatusOr<std::string> IkResultJson(const IkResult& result);
std::string IkResultText(const IkResult& result);

}  // namespace vilc
