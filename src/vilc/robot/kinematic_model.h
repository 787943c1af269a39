#pragma once

// Serial-chain kinematic model: forward kinematics of every link and of the
// flange, and the geometric Jacobian. Standard DH, modified DH, product of
// exponentials and URDF descriptions are all converted to one representation
// (docs/method.md, "Kinematics", M10-M14):
//
//   base_from_flange(q) = prod_i [ parent_from_joint_i * Motion_i(q_i) * joint_from_link_i ]
//                         * link_from_flange,
//
// where Motion_i is a rotation about (revolute) or a translation along
// (prismatic) the unit `axis` of joint i, expressed in the joint frame, and
// joint offsets are folded into the fixed transforms. The joint frame's origin
// lies on the joint axis.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/geometry/se3.h"
#include "vilc/util/status.h"

namespace vilc {

// Joint vectors and Jacobians have a compile-time maximum size so the hot
// loops (FK, Jacobian, IK) never allocate.
inline constexpr int kMaxJoints = 12;
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxJoints>;

enum class JointType { kRevolute, kPrismatic };

struct Joint {
  std::string name;
  JointType type = JointType::kRevolute;
  Pose parent_from_joint = Pose::Identity();        // previous link frame -> this joint at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the joint frame
  Pose joint_from_link = Pose::Identity();          // joint frame after motion -> link frame
  double lower = -1.0;                              // rad or m; may be -inf (continuous joint)
  double upper = 1.0;                               // rad or m; may be +inf
  double max_velocity = 1.0;                        // rad/s or m/s; +inf when unknown
};

// One row of a Denavit-Hartenberg table. For the standard convention the row
// of joint i holds (a_i, alpha_i, d_i, theta_i offset) with
// T = Rz(theta) Tz(d) Tx(a) Rx(alpha) (thesis eq. 2.2); for the modified
// (Craig) convention it holds (a_{i-1}, alpha_{i-1}, d_i, theta_i offset) with
// T = Rx(alpha) Tx(a) Rz(theta) Tz(d). theta = q + theta_offset for revolute
// joints, d = q + d for prismatic joints.
struct DhRow {
  double a = 0.0;
  double alpha = 0.0;
  double d = 0.0;
  double theta_offset = 0.0;
  JointType type = JointType::kRevolute;
};
enum class DhConvention { kStandard, kModified };

struct JointLimit {
  double lower = 0.0;
  double upper = 0.0;
  double max_velocity = 0.0;
};

// A screw axis of the space-form product of exponentials (thesis eq. 2.4):
// a revolute joint has |omega| = 1 and v = -omega x p for a point p on the
// axis; a prismatic joint has omega = 0 and |v| = 1.
struct ScrewAxis {
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
};

class KinematicModel {
 public:
  // Validates the description: joint count in [1, kMaxJoints], unit axes,
  // lower <= upper, positive velocity limits, valid rigid transforms.
  static StatusOr<KinematicModel> Create(std::string name, std::vector<Joint> joints,
                                         const Pose& link_from_flange);
  // `last_from_flange` is appended after the last DH frame (e.g. to match a
  // vendor flange frame).
  static StatusOr<KinematicModel> FromDh(std::string name, const std::vector<DhRow>& rows,
                                         DhConvention convention,
                                         const std::vector<JointLimit>& limits,
                                         const Pose& last_from_flange = Pose::Identity());
  // base_from_flange(q) = exp([S_1] q_1) ... exp([S_n] q_n) M (thesis eq. 2.4).
  static StatusOr<KinematicModel> FromProductOfExponentials(std::string name,
                                                            const std::vector<ScrewAxis>& screws,
                                                            const Pose& home_base_from_flange,
                                                            const std::vector<JointLimit>& limits);

  const std::string& name() const { return name_; }
  int num_joints() const { return static_cast<int>(joints_.size()); }
  const std::vector<Joint>& joints() const { return joints_; }
  const Pose& link_from_flange() const { return link_from_flange_; }
  const JointVector& lower_limits() const { return lower_; }
  const JointVector& upper_limits() const { return upper_; }
  const JointVector& max_velocities() const { return max_velocity_; }

  // Invalid input: wrong size or a non-finite entry.
  Status CheckJoints(const JointVector& q) const;
  // Each q_i within [lower_i + margin, upper_i - margin].
  bool WithinLimits(const JointVector& q, double margin = 0.0) const;
  // The first joint outside its limits as a readable message, or ok.
  Status CheckLimits(const JointVector& q, double margin = 0.0) const;

  // Preconditions (contract): q.size() == num_joints().
  Pose FlangePose(const JointVector& q) const;  // base_from_flange
  // base_from_link_i for i = 1..n, then base_from_flange (n + 1 poses).
  std::vector<Pose> LinkPoses(const JointVector& q) const;
  // Geometric Jacobian of the tool frame (base_from_flange * flange_from_tool)
  // in the base frame, rows [v; w] (M14): v_tool = J.topRows<3>() dq,
  // w = J.bottomRows<3>() dq.
  Jacobian GeometricJacobian(const JointVector& q,
                             const Pose& flange_from_tool = Pose::Identity()) const;
  // Tool pose and its Jacobian in one pass (the IK's inner loop).
  void ToolPoseAndJacobian(const JointVector& q, const Pose& flange_from_tool, Pose* base_from_tool,
                           Jacobian* jacobian) const;

  // World-frame axis direction and a point on the axis of every joint at q.
  struct JointAxes {
    std::vector<Eigen::Vector3d> direction;
    std::vector<Eigen::Vector3d> point;
  };
  JointAxes JointAxesAt(const JointVector& q) const;

  // Upper bound on the distance from joint 1's axis point to any reachable
  // flange origin (sum of the link offsets plus prismatic travel).
  double ReachBound() const;

 private:
  KinematicModel() = default;
  void RequireJointCount(const JointVector& q) const;

  std::string name_;
  std::vector<Joint> joints_;
  Pose link_from_flange_ = Pose::Identity();
  JointVector lower_;
  JointVector upper_;
  JointVector max_velocity_;
};

// The motion of a joint by q along/about `axis` (a rigid transform).
Pose JointMotion(JointType type, const Eigen::Vector3d& axis, double q);

}  // namespace vilc
