#include "vilc/sim/robot_truth.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>

#include "vilc/geometry/so3.h"
#include "vilc/util/status_path.h"

namespace vilc {
namespace {

// Step of the finite differences for accelerations and potential gradients.
constexpr double kAccelerationStep = 1e-3;  // s
constexpr double kGradientStep = 1e-6;      // rad

// Largest deviation of the mount offset from a rigid transform.
constexpr double kMountOffsetTolerance = 1e-9;

// An empty vector (= none) or one value per joint.
Status CheckSize(const JointVector& v, size_t n, const char* what) {
  if (v.size() != 0 && static_cast<size_t>(v.size()) != n) {
    return InvalidArgument("{} has {} values for {} joints", what, v.size(), n);
  }
  return Status::Ok();
}

std::vector<DhRow> Perturb(std::vector<DhRow> table, const DhErrors& errors) {
  for (size_t i = 0; i < table.size(); ++i) {
    const int k = static_cast<int>(i);
    table[i].theta_offset += errors.joint_offset.size() > 0 ? errors.joint_offset[k] : 0.0;
    table[i].a += errors.a.size() > 0 ? errors.a[k] : 0.0;
    table[i].d += errors.d.size() > 0 ? errors.d[k] : 0.0;
  }
  return table;
}

}  // namespace

Status DhErrors::Validate() const {
  for (const auto& [vector, field] :
       {std::pair{&joint_offset, "joint_offset"}, {&a, "a"}, {&d, "d"}}) {
    if (!vector->allFinite()) {
      return InvalidArgument("{} must be finite", field);
    }
  }
  return Status::Ok();
}

Status MountCompliance::Validate() const {
  if (!(camera_mass >= 0.0)) {
    return InvalidArgument("camera_mass must be >= 0, got {}", camera_mass);
  }
  if (!std::isfinite(lever)) {
    return InvalidArgument("lever must be finite, got {}", lever);
  }
  for (const auto& [value, field] : {std::pair{linear_stiffness, "linear_stiffness"},
                                     {rotational_stiffness, "rotational_stiffness"},
                                     {creep_time_constant, "creep_time_constant"}}) {
    if (!(value > 0.0)) {
      return InvalidArgument("{} must be > 0, got {}", field, value);
    }
  }
  if (!(creep >= 0.0)) {
    return InvalidArgument("creep must be >= 0, got {}", creep);
  }
  if (!IsValidPose(offset, kMountOffsetTolerance)) {
    return InvalidArgument("offset must be a rigid transform");
  }
  return Status::Ok();
}

Status RobotTruthOptions::Validate() const {
  if (Status status = dh.Validate(); !status.ok()) {
    return WithPath(status, "dh: ");
  }
  for (const auto& [vector, field] :
       {std::pair{&joint_stiffness, "joint_stiffness"}, {&link_masses, "link_masses"}}) {
    if (!vector->allFinite()) {
      return InvalidArgument("{} must be finite", field);
    }
  }
  // Elasticity needs both vectors (of the same joint count, checked with the
  // DH table), positive stiffnesses and masses >= 0.
  if ((joint_stiffness.size() == 0) != (link_masses.size() == 0) ||
      (joint_stiffness.array() <= 0.0).any() || (link_masses.array() < 0.0).any()) {
    return InvalidArgument(
        "joint elasticity needs positive joint_stiffness and link_masses >= 0, both or neither");
  }
  if (Status status = mount.Validate(); !status.ok()) {
    return WithPath(status, "mount: ");
  }
  if (!std::isfinite(trigger_latency)) {
    return InvalidArgument("trigger_latency must be finite, got {}", trigger_latency);
  }
  for (const auto& [value, field] :
       {std::pair{trigger_jitter, "trigger_jitter"}, {encoder_noise, "encoder_noise"}}) {
    if (!(value >= 0.0)) {
      return InvalidArgument("{} must be >= 0, got {}", field, value);
    }
  }
  return Status::Ok();
}

StatusOr<RobotTruth> RobotTruth::Create(const std::vector<DhRow>& dh_table,
                                        const std::vector<JointLimit>& limits,
                                        const Pose& flange_from_camera, RobotTruthOptions options) {
  if (Status status = options.Validate(); !status.ok()) {
    return status;
  }
  const size_t n = dh_table.size();
  for (const auto& [vector, what] : {std::pair{&options.dh.joint_offset, "dh.joint_offset"},
                                     {&options.dh.a, "dh.a"},
                                     {&options.dh.d, "dh.d"},
                                     {&options.joint_stiffness, "joint_stiffness"},
                                     {&options.link_masses, "link_masses"}}) {
    if (Status status = CheckSize(*vector, n, what); !status.ok()) {
      return status;
    }
  }
  StatusOr<KinematicModel> model = KinematicModel::FromDh("true_arm", Perturb(dh_table, options.dh),
                                                          DhConvention::kStandard, limits);
  if (!model.ok()) {
    return model.status();
  }
  return RobotTruth(std::move(model).value(), flange_from_camera, std::move(options));
}

// Gravity potential U(q) = sum_k m_k g z_k(q), with link k's mass at the
// origin of link frame k; the joints settle where k_i dq_i = -dU/dq_i
// (first order, evaluated at the commanded joints).
JointVector RobotTruth::JointDeflection(const JointVector& q) const {
  JointVector deflection = JointVector::Zero(q.size());
  if (options_.joint_stiffness.size() == 0) {
    return deflection;
  }
  const auto potential = [&](const JointVector& x) {
    const std::vector<Pose> links = true_model_.LinkPoses(x);
    double u = 0.0;
    for (int k = 0; k < x.size(); ++k) {
      u += options_.link_masses[k] * kGravity * links[k].translation().z();
    }
    return u;
  };
  for (int i = 0; i < q.size(); ++i) {
    JointVector plus = q;
    JointVector minus = q;
    plus[i] += kGradientStep;
    minus[i] -= kGradientStep;
    const double gradient = (potential(plus) - potential(minus)) / (2.0 * kGradientStep);
    deflection[i] = -gradient / options_.joint_stiffness[i];
  }
  return deflection;
}

Pose RobotTruth::TrueFlangePose(const JointVector& commanded) const {
  return true_model_.FlangePose(commanded + JointDeflection(commanded));
}

double RobotTruth::CreepFactor(int run) const {
  const MountCompliance& m = options_.mount;
  return 1.0 + m.creep * std::log1p(std::max(run, 0) / m.creep_time_constant);
}

// The camera on a lever of length L along the mount's z axis (the flange z
// axis, turned by the static mount offset): the specific force f = g - a
// (g alone for the static case) has the component f_perp across the lever;
// the mount yields by dt = (m / k_lin) f_perp and turns by
// dphi = (m L / k_rot) (z x f_perp), both in the mount frame, scaled by creep.
Pose RobotTruth::WorldFromCamera(const Pose& world_from_flange, const Eigen::Vector3d& acceleration,
                                 int run) const {
  const MountCompliance& m = options_.mount;
  const Pose world_from_mount = world_from_flange * m.offset;
  if (m.camera_mass == 0.0) {
    return world_from_mount * flange_from_camera_;
  }
  Eigen::Vector3d force_in_world(0.0, 0.0, -kGravity);
  if (m.dynamic) {
    force_in_world -= acceleration;
  }
  const Eigen::Vector3d f = world_from_mount.linear().transpose() * force_in_world;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d f_perp = f - f.dot(z) * z;
  const double creep = CreepFactor(run);
  const Eigen::Vector3d dt = creep * m.camera_mass / m.linear_stiffness * f_perp;
  const Eigen::Vector3d dphi =
      creep * m.camera_mass * m.lever / m.rotational_stiffness * z.cross(f_perp);
  return world_from_mount * MakePose(ExpSO3(dphi), dt) * flange_from_camera_;
}

Eigen::Vector3d RobotTruth::CameraAcceleration(const JointTrajectory& trajectory, double t) const {
  // (Returns a Vector3d: translation() of the temporary pose would dangle.)
  const auto position = [&](double time) -> Eigen::Vector3d {
    const double clamped = std::clamp(time, 0.0, trajectory.duration());
    return (TrueFlangePose(trajectory.Sample(clamped).position) * flange_from_camera_)
        .translation();
  };
  const double h = kAccelerationStep;
  return (position(t + h) - 2.0 * position(t) + position(t - h)) / (h * h);
}

Pose RobotTruth::CameraPoseAt(const JointTrajectory& trajectory, double t, int run) const {
  const double clamped = std::clamp(t, 0.0, trajectory.duration());
  const Eigen::Vector3d acceleration =
      options_.mount.dynamic ? CameraAcceleration(trajectory, clamped) : Eigen::Vector3d::Zero();
  return WorldFromCamera(TrueFlangePose(trajectory.Sample(clamped).position), acceleration, run);
}

std::vector<SimulatedWaypoint> RobotTruth::Execute(const JointTrajectory& trajectory,
                                                   int run) const {
  // One stream per (seed, run) so runs are reproducible and independent.
  std::mt19937_64 rng(options_.seed * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(run));
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<SimulatedWaypoint> recorded;
  for (const JointState& waypoint : trajectory.waypoints()) {
    const double jitter =
        options_.trigger_jitter > 0.0 ? options_.trigger_jitter * normal(rng) : 0.0;
    const double t =
        std::clamp(waypoint.time + options_.trigger_latency + jitter, 0.0, trajectory.duration());
    const JointVector commanded = trajectory.Sample(t).position;
    SimulatedWaypoint out;
    out.time = t;
    out.measured_joints = commanded;
    if (options_.encoder_noise > 0.0) {
      for (int i = 0; i < commanded.size(); ++i) {
        out.measured_joints[i] += options_.encoder_noise * normal(rng);
      }
    }
    out.world_from_camera = CameraPoseAt(trajectory, t, run);
    recorded.push_back(out);
  }
  return recorded;
}

}  // namespace vilc
