#pragma once

// Shared helpers for the robot tests: random joint vectors within limits and
// a numerical Jacobian.

#include <random>

#include "vilc/geometry/so3.h"
#include "vilc/robot/kinematic_model.h"

namespace vilc::testing {

inline JointVector RandomJoints(const KinematicModel& model, std::mt19937_64& rng,
                                double margin = 0.0) {
  JointVector q(model.num_joints());
  for (int i = 0; i < q.size(); ++i) {
    q[i] = std::uniform_real_distribution<double>(model.lower_limits()[i] + margin,
                                                  model.upper_limits()[i] - margin)(rng);
  }
  return q;
}

// Central differences of the tool position and of the world-frame rotation
// vector Log(R(q + h e_i) R(q - h e_i)^T) / 2h.
inline Jacobian NumericalJacobian(const KinematicModel& model, const JointVector& q,
                                  const Pose& flange_from_tool, double h = 1e-6) {
  Jacobian J(6, model.num_joints());
  for (int i = 0; i < model.num_joints(); ++i) {
    JointVector plus = q;
    JointVector minus = q;
    plus[i] += h;
    minus[i] -= h;
    const Pose a = model.FlangePose(plus) * flange_from_tool;
    const Pose b = model.FlangePose(minus) * flange_from_tool;
    J.col(i) << (a.translation() - b.translation()) / (2.0 * h),
        LogSO3(a.linear() * b.linear().transpose()) / (2.0 * h);
  }
  return J;
}

}  // namespace vilc::testing
