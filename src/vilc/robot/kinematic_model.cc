#include "vilc/robot/kinematic_model.h"

#include <cmath>
#include <limits>
#include <utility>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

constexpr double kAxisNormTolerance = 1e-9;
// A revolute screw must have zero pitch: |omega . v| below this.
constexpr double kScrewPitchTolerance = 1e-9;

Pose RotX(double angle) {
  return MakePose(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                  Eigen::Vector3d::Zero());
}
Pose RotZ(double angle) {
  return MakePose(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                  Eigen::Vector3d::Zero());
}
Pose Trans(double x, double y, double z) {
  return MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x, y, z));
}

Status CheckLimitsList(size_t joint_count, const std::vector<JointLimit>& limits) {
  if (limits.size() != joint_count) {
    return InvalidArgument("{} joint limits given for {} joints", limits.size(), joint_count);
  }
  return Status::Ok();
}

Joint JointFrom(const JointLimit& limit, JointType type, int index) {
  Joint joint;
  joint.name = "joint_" + std::to_string(index + 1);
  joint.type = type;
  joint.lower = limit.lower;
  joint.upper = limit.upper;
  joint.max_velocity = limit.max_velocity;
  return joint;
}

Status ValidateJoint(const Joint& joint, int index) {
  const std::string label =
      joint.name.empty() ? "joint " + std::to_string(index + 1) : "joint '" + joint.name + "'";
  if (!joint.axis.allFinite() || std::abs(joint.axis.norm() - 1.0) > kAxisNormTolerance) {
    return InvalidArgument("{}: axis must be a unit vector", label);
  }
  if (std::isnan(joint.lower) || std::isnan(joint.upper) || !(joint.lower <= joint.upper)) {
    return InvalidArgument("{}: lower limit {} must not exceed upper limit {}", label, joint.lower,
                           joint.upper);
  }
  if (std::isnan(joint.max_velocity) || joint.max_velocity <= 0.0) {
    return InvalidArgument("{}: maximum velocity {} must be positive", label, joint.max_velocity);
  }
  if (!IsValidPose(joint.parent_from_joint) || !IsValidPose(joint.joint_from_link)) {
    return InvalidArgument("{}: fixed transforms must be rigid motions", label);
  }
  return Status::Ok();
}

}  // namespace

Pose JointMotion(JointType type, const Eigen::Vector3d& axis, double q) {
  if (type == JointType::kPrismatic) {
    return MakePose(Eigen::Matrix3d::Identity(), q * axis);
  }
  return MakePose(ExpSO3(q * axis), Eigen::Vector3d::Zero());
}

StatusOr<KinematicModel> KinematicModel::Create(std::string name, std::vector<Joint> joints,
                                                const Pose& link_from_flange) {
  if (joints.empty() || joints.size() > static_cast<size_t>(kMaxJoints)) {
    return InvalidArgument("a chain needs 1 to {} movable joints, got {}", kMaxJoints,
                           joints.size());
  }
  for (size_t i = 0; i < joints.size(); ++i) {
    Status status = ValidateJoint(joints[i], static_cast<int>(i));
    if (!status.ok()) {
      return status;
    }
  }
  if (!IsValidPose(link_from_flange)) {
    return InvalidArgument("the flange transform must be a rigid motion");
  }
  KinematicModel model;
  model.name_ = std::move(name);
  model.joints_ = std::move(joints);
  model.link_from_flange_ = link_from_flange;
  const int n = model.num_joints();
  model.lower_.resize(n);
  model.upper_.resize(n);
  model.max_velocity_.resize(n);
  for (int i = 0; i < n; ++i) {
    model.lower_[i] = model.joints_[i].lower;
    model.upper_[i] = model.joints_[i].upper;
    model.max_velocity_[i] = model.joints_[i].max_velocity;
  }
  return model;
}

// Standard DH: link i = Rz(q + off) Tz(d) Tx(a) Rx(alpha) about the z axis of
// frame i-1; Rz(off) Tz(d) Tx(a) Rx(alpha) becomes joint_from_link.
// Modified DH: link i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q + off) Tz(d_i); the
// part before the joint rotation becomes parent_from_joint.
StatusOr<KinematicModel> KinematicModel::FromDh(std::string name, const std::vector<DhRow>& rows,
                                                DhConvention convention,
                                                const std::vector<JointLimit>& limits,
                                                const Pose& last_from_flange) {
  Status status = CheckLimitsList(rows.size(), limits);
  if (!status.ok()) {
    return status;
  }
  std::vector<Joint> joints;
  for (size_t i = 0; i < rows.size(); ++i) {
    const DhRow& r = rows[i];
    Joint joint = JointFrom(limits[i], r.type, static_cast<int>(i));
    const Pose rz_tz = RotZ(r.theta_offset) * Trans(0.0, 0.0, r.d);
    if (convention == DhConvention::kStandard) {
      joint.joint_from_link = rz_tz * Trans(r.a, 0.0, 0.0) * RotX(r.alpha);
    } else {
      joint.parent_from_joint = RotX(r.alpha) * Trans(r.a, 0.0, 0.0);
      joint.joint_from_link = rz_tz;
    }
    joints.push_back(std::move(joint));
  }
  return Create(std::move(name), std::move(joints), last_from_flange);
}

// exp([S_i] q) = Z_i Motion(q) Z_i^-1 with Z_i a frame at a point of the axis
// (identity rotation); the product telescopes into
// (Z_1) M(q_1) (Z_1^-1 Z_2) M(q_2) ... (Z_n^-1 M).
StatusOr<KinematicModel> KinematicModel::FromProductOfExponentials(
    std::string name, const std::vector<ScrewAxis>& screws, const Pose& home_base_from_flange,
    const std::vector<JointLimit>& limits) {
  Status status = CheckLimitsList(screws.size(), limits);
  if (!status.ok()) {
    return status;
  }
  std::vector<Joint> joints;
  Pose base_from_previous = Pose::Identity();
  for (size_t i = 0; i < screws.size(); ++i) {
    const ScrewAxis& s = screws[i];
    const bool revolute = s.omega.norm() > 0.5;
    Joint joint = JointFrom(limits[i], revolute ? JointType::kRevolute : JointType::kPrismatic,
                            static_cast<int>(i));
    Pose base_from_axis = Pose::Identity();
    if (revolute) {
      if (std::abs(s.omega.dot(s.v)) > kScrewPitchTolerance) {
        return InvalidArgument(
            "screw {} has non-zero pitch (omega . v = {}); only revolute and "
            "prismatic joints are supported",
            i + 1, s.omega.dot(s.v));
      }
      joint.axis = s.omega;
      base_from_axis.translation() = s.omega.cross(s.v);  // closest axis point to the origin
    } else {
      joint.axis = s.v;
    }
    joint.parent_from_joint = base_from_previous.inverse() * base_from_axis;
    base_from_previous = base_from_axis;
    joints.push_back(std::move(joint));
  }
  return Create(std::move(name), std::move(joints),
                base_from_previous.inverse() * home_base_from_flange);
}

Status KinematicModel::CheckJoints(const JointVector& q) const {
  if (q.size() != num_joints()) {
    return InvalidArgument("{} joint values given, the model '{}' has {} joints", q.size(), name_,
                           num_joints());
  }
  for (int i = 0; i < q.size(); ++i) {
    if (!std::isfinite(q[i])) {
      return InvalidArgument("joint {} ('{}') is not finite: {}", i + 1, joints_[i].name, q[i]);
    }
  }
  return Status::Ok();
}

bool KinematicModel::WithinLimits(const JointVector& q, double margin) const {
  return CheckLimits(q, margin).ok();
}

Status KinematicModel::CheckLimits(const JointVector& q, double margin) const {
  Status status = CheckJoints(q);
  if (!status.ok()) {
    return status;
  }
  for (int i = 0; i < q.size(); ++i) {
    if (q[i] < lower_[i] + margin || q[i] > upper_[i] - margin) {
      return InvalidArgument("joint {} ('{}') = {:.6g} is outside its limits [{:.6g}, {:.6g}]",
                             i + 1, joints_[i].name, q[i], lower_[i] + margin, upper_[i] - margin);
    }
  }
  return Status::Ok();
}

void KinematicModel::RequireJointCount(const JointVector& q) const {
  VILC_CHECK(q.size() == num_joints(), "{} joint values for a {}-joint model", q.size(),
             num_joints());
}

Pose KinematicModel::FlangePose(const JointVector& q) const {
  RequireJointCount(q);
  Pose base_from_link = Pose::Identity();
  for (int i = 0; i < num_joints(); ++i) {
    const Joint& j = joints_[i];
    base_from_link = base_from_link * j.parent_from_joint * JointMotion(j.type, j.axis, q[i]) *
                     j.joint_from_link;
  }
  return base_from_link * link_from_flange_;
}

std::vector<Pose> KinematicModel::LinkPoses(const JointVector& q) const {
  RequireJointCount(q);
  std::vector<Pose> poses;
  poses.reserve(joints_.size() + 1);
  Pose base_from_link = Pose::Identity();
  for (int i = 0; i < num_joints(); ++i) {
    const Joint& j = joints_[i];
    base_from_link = base_from_link * j.parent_from_joint * JointMotion(j.type, j.axis, q[i]) *
                     j.joint_from_link;
    poses.push_back(base_from_link);
  }
  poses.push_back(base_from_link * link_from_flange_);
  return poses;
}

void KinematicModel::ToolPoseAndJacobian(const JointVector& q, const Pose& flange_from_tool,
                                         Pose* base_from_tool, Jacobian* jacobian) const {
  RequireJointCount(q);
  const int n = num_joints();
  // First pass: every joint's world axis z_i and axis point o_i; second pass:
  // columns [z_i x (p - o_i); z_i] (revolute) or [z_i; 0] (prismatic), M14.
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxJoints> axis_dirs(3, n);
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxJoints> axis_points(3, n);
  Pose base_from_link = Pose::Identity();
  for (int i = 0; i < n; ++i) {
    const Joint& j = joints_[i];
    const Pose base_from_joint = base_from_link * j.parent_from_joint;
    axis_dirs.col(i) = base_from_joint.linear() * j.axis;
    axis_points.col(i) = base_from_joint.translation();
    base_from_link = base_from_joint * JointMotion(j.type, j.axis, q[i]) * j.joint_from_link;
  }
  *base_from_tool = base_from_link * link_from_flange_ * flange_from_tool;
  const Eigen::Vector3d p = base_from_tool->translation();
  jacobian->resize(6, n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d z = axis_dirs.col(i);
    if (joints_[i].type == JointType::kRevolute) {
      jacobian->col(i) << z.cross(p - axis_points.col(i)), z;
    } else {
      jacobian->col(i) << z, Eigen::Vector3d::Zero();
    }
  }
}

Jacobian KinematicModel::GeometricJacobian(const JointVector& q,
                                           const Pose& flange_from_tool) const {
  Pose base_from_tool;
  Jacobian jacobian;
  ToolPoseAndJacobian(q, flange_from_tool, &base_from_tool, &jacobian);
  return jacobian;
}

KinematicModel::JointAxes KinematicModel::JointAxesAt(const JointVector& q) const {
  RequireJointCount(q);
  JointAxes axes;
  Pose base_from_link = Pose::Identity();
  for (int i = 0; i < num_joints(); ++i) {
    const Joint& j = joints_[i];
    const Pose base_from_joint = base_from_link * j.parent_from_joint;
    axes.direction.push_back(base_from_joint.linear() * j.axis);
    axes.point.push_back(base_from_joint.translation());
    base_from_link = base_from_joint * JointMotion(j.type, j.axis, q[i]) * j.joint_from_link;
  }
  return axes;
}

double KinematicModel::ReachBound() const {
  // Joint 1's axis point is fixed in the base; every later offset and the
  // flange offset can at best line up.
  double reach = joints_.front().joint_from_link.translation().norm();
  for (size_t i = 1; i < joints_.size(); ++i) {
    const Joint& j = joints_[i];
    reach += j.parent_from_joint.translation().norm() + j.joint_from_link.translation().norm();
    if (j.type == JointType::kPrismatic) {
      reach += std::max(std::abs(j.lower), std::abs(j.upper));
    }
  }
  if (joints_.front().type == JointType::kPrismatic) {
    reach += std::max(std::abs(joints_.front().lower), std::abs(joints_.front().upper));
  }
  return reach + link_from_flange_.translation().norm();
}

}  // namespace vilc
