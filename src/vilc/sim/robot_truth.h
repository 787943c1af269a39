#pragma once

// The "real" robot of the simulator: commanded joint waypoints go in, the
// true camera pose at each image and the joint values the controller reports
// come out. The estimator never sees this model (issue "simulated robot cell";
// docs/sim.md lists every parameter). Error sources, each independently on or off:
//
//  1. kinematic errors: the true arm has a perturbed DH table (joint offsets
//     and link lengths) - separately for the reference run and later runs;
//  2. joint elasticity: each joint deflects by tau_g(q) / k_joint under the
//     gravity torque of the links (motor encoders read the commanded angle);
//  3. compliant camera mount, static: the camera (mass m on a lever L along
//     the flange z axis) sags under the gravity component across the lever,
//     translation (m / k_lin) g_perp and rotation (m L / k_rot) (z x g_perp);
//  4. creep of that sag across runs: compliance * (1 + c ln(1 + j / tau_j))
//     for run j (the logarithmic drift of thesis Fig. 4.9);
//  5. dynamic deflection: the same mount loaded by the inertial force
//     -m a_camera at the trigger instant (thesis Table 4.7);
//  6. trigger jitter: the image is taken at t_i + latency + N(0, sigma_t)
//     along the executed trajectory.

#include <cstdint>
#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/sim/trajectory.h"

namespace vilc {

struct DhErrors {
  JointVector joint_offset;  // rad, added to theta offsets (empty = none)
  JointVector a;             // m, added to a_i (empty = none)
  JointVector d;             // m, added to d_i (empty = none)
  // Finite values; the joint count is checked by RobotTruth::Create.
  Status Validate() const;
};

struct MountCompliance {
  // Static change of the mount's geometry (kinematic): the mounted camera
  // sits at flange_from_mount * flange_from_camera before any sag. Identity
  // for the nominal (e.g. rigid reference) mount.
  Pose offset = Pose::Identity();
  double camera_mass = 0.0;           // kg; 0 = no sag
  double lever = 0.05;                // m, from the flange along its z axis
  double linear_stiffness = 1e9;      // N/m
  double rotational_stiffness = 1e9;  // N m / rad
  double creep = 0.0;                 // c of the creep law (0 = none)
  double creep_time_constant = 10.0;  // tau_j, in runs
  bool dynamic = false;               // include -m a_camera
  // Mass and creep >= 0, stiffnesses and creep time constant > 0, a finite
  // lever, a rigid offset.
  Status Validate() const;
};

struct RobotTruthOptions {
  DhErrors dh;
  JointVector joint_stiffness;  // N m / rad per joint (empty = rigid joints)
  JointVector link_masses;      // kg, point mass at each link frame's origin side (see .cc)
  MountCompliance mount;
  double trigger_latency = 0.0;  // s
  double trigger_jitter = 0.0;   // s, standard deviation
  double encoder_noise = 0.0;    // rad, standard deviation of reported joints
  uint64_t seed = 1;
  // Everything but the joint counts (RobotTruth::Create checks them against
  // the DH table); a bad field of `dh` or `mount` is named with its path
  // ("mount: ...").
  Status Validate() const;
};

// One recorded waypoint of a simulated run.
struct SimulatedWaypoint {
  double time = 0.0;                          // image time, s
  JointVector measured_joints;                // what the controller reports
  Pose world_from_camera = Pose::Identity();  // truth, for metrics only
};

class RobotTruth {
 public:
  // `dh_table` is the nominal table of `nominal` (e.g. Irb120DhTable()).
  static StatusOr<RobotTruth> Create(const std::vector<DhRow>& dh_table,
                                     const std::vector<JointLimit>& limits,
                                     const Pose& flange_from_camera, RobotTruthOptions options);

  // Executes `trajectory` and records each waypoint of run `run` (0 = the
  // reference run; creep uses it). Deterministic for (options.seed, run).
  std::vector<SimulatedWaypoint> Execute(const JointTrajectory& trajectory, int run) const;

  // The true camera pose at time t of run `run` along the executed
  // trajectory (the pose an image exposed at t sees; motion blur samples it
  // over the exposure). Execute() records it at each trigger instant.
  Pose CameraPoseAt(const JointTrajectory& trajectory, double t, int run) const;

  // Parts, exposed for tests and reports:
  Pose TrueFlangePose(const JointVector& commanded) const;  // with 1 and 2
  JointVector JointDeflection(const JointVector& q) const;  // 2
  // Camera pose with the mount deflection (3-5) for a flange pose and the
  // camera's linear acceleration in the world frame.
  Pose WorldFromCamera(const Pose& world_from_flange, const Eigen::Vector3d& acceleration,
                       int run) const;
  const KinematicModel& true_model() const { return true_model_; }

 private:
  RobotTruth(KinematicModel model, const Pose& flange_from_camera, RobotTruthOptions options)
      : true_model_(std::move(model)),
        flange_from_camera_(flange_from_camera),
        options_(std::move(options)) {}
  double CreepFactor(int run) const;
  Eigen::Vector3d CameraAcceleration(const JointTrajectory& trajectory, double t) const;

  KinematicModel true_model_;
  Pose flange_from_camera_;
  RobotTruthOptions options_;
};

inline constexpr double kGravity = 9.80665;  // m/s^2, along -z of the base frame

}  // namespace vilc
