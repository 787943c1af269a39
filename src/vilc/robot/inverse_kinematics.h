#pragma once

// Inverse kinematics by damped least squares (Levenberg-Marquardt) on the
// full 6-D pose error, with joint limits, a seed, an optional search window
// around the seed (thesis eq. 3.20) and random restarts (docs/method.md M15-M19).
//
// Problem: find q in the box B = [lower, upper] ∩ [seed - w, seed + w] with
//   e(q) = [ p* - p(q) ; Log(R* R(q)^T) ] = 0,
// where (R*, p*) is the target tool pose in the base frame.
// Iteration k solves the damped normal equations
//   (J^T J + lambda_k I) dq = J^T e(q_k),        J = geometric Jacobian,
// scales dq so that max_i |dq_i| <= max_step, projects q_k + dq onto B and
// accepts the step only if |e| decreases; lambda follows the gain ratio of
// actual to predicted decrease (Nielsen's update, Madsen/Nielsen/Tingleff
// "Methods for non-linear least squares problems", 2004, sec. 3.2). The step limit keeps a solve
// from a near seed on the seed's branch: it cannot jump across a singularity to another arm
// configuration in one step. If the seeded attempt fails, the solver restarts from pseudo-random
// configurations in B (deterministic for a given `random_seed`).

#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "vilc/robot/arm_configuration.h"
#include "vilc/robot/kinematic_model.h"

namespace vilc {

// How the solver treats the arm branch of the seed (arm_configuration.h). On
// the seed's branch, steps that would change a shoulder/elbow/wrist sign of
// the seed are rejected (a sign that is 0 at the seed is free).
enum class IkBranchPolicy {
  kAny,          // plain descent from the seed, then random restarts
  kPreferSeed,   // first a descent kept on the seed's branch; if that fails (the
                 // solution near the seed lies across a singularity) a plain
                 // descent from the seed, then random restarts
  kRequireSeed,  // only solutions on the seed's branch; restarts start on it
};

// Bounds of the iteration counts: a solve stays within seconds even when
// every attempt fails (and attempts + restarts cannot overflow an int).
inline constexpr int kMaxIkIterations = 100000;
inline constexpr int kMaxIkRestarts = 100000;

struct IkOptions {
  int max_iterations = 200;           // per attempt
  double position_tolerance = 1e-10;  // m: success when |p* - p| is below this ...
  double rotation_tolerance = 1e-10;  // rad: ... and the rotation error angle is below this
  double max_step = 0.25;             // rad (m for prismatic joints) per iteration, per joint
  double initial_damping = 1e-4;      // lambda_0, in the units of J^T J
  int max_restarts = 200;             // random restarts after a failed seeded attempt
  uint64_t random_seed = 1;           // restarts are reproducible
  double search_window = 0.0;         // > 0: half width of the box around the seed (rad / m)
  double limit_margin = 0.0;          // keep this far inside the joint limits
  // Arm branch (shoulder/elbow/wrist signs) for 6R arms with a spherical
  // wrist, see IkBranchPolicy.
  IkBranchPolicy branch_policy = IkBranchPolicy::kPreferSeed;

  Status Validate() const;
};

// The search window of thesis eq. 3.20 for ILC iteration n: pi / (1 + 0.2 n).
double ShrinkingSearchWindow(int iteration);

enum class IkStatus {
  kOk,
  kInvalidInput,       // wrong joint count, NaN/Inf, invalid target or options
  kSeedOutsideLimits,  // the seed is outside the joint limits
  kUnreachable,        // the target is farther than the arm can reach
  kNotConverged,       // no attempt met the tolerances (pose may be unreachable)
};
const char* IkStatusName(IkStatus status);  // "ok", "invalid_input", ...

struct IkResult {
  IkStatus status = IkStatus::kInvalidInput;
  JointVector q;                // solution, or the best attempt when not ok
  double position_error = 0.0;  // m
  double rotation_error = 0.0;  // rad
  int iterations = 0;           // over all attempts
  int restarts = 0;             // attempts after the seeded one
  std::string message;

  bool ok() const { return status == IkStatus::kOk; }
};

class IkSolver {
 public:
  // The solver solves for the tool frame base_from_flange * flange_from_tool.
  // The model must outlive the solver. Throws ContractViolation on invalid options.
  explicit IkSolver(const KinematicModel& model, IkOptions options = {},
                    const Pose& flange_from_tool = Pose::Identity());

  IkResult Solve(const Pose& base_from_tool, const JointVector& seed) const;

  const IkOptions& options() const { return options_; }

 private:
  struct Box {
    JointVector lower;
    JointVector upper;
  };
  struct Attempt {
    JointVector q;
    double position_error = 0.0;
    double rotation_error = 0.0;
    int iterations = 0;
    bool converged = false;
  };

  Status ValidateInput(const Pose& base_from_tool, const JointVector& seed) const;
  Box SearchBox(const JointVector& seed) const;
  JointVector NearestEquivalent(JointVector q, const JointVector& seed, const Box& box) const;
  Attempt Descend(const Pose& target, JointVector q, const Box& box,
                  const std::optional<ArmConfiguration>& branch) const;
  bool OnBranch(const JointVector& q, const std::optional<ArmConfiguration>& branch) const;
  // A uniform start in the box on `branch` (rejection sampling).
  JointVector RandomStart(const Box& box, const JointVector& seed, int restart,
                          const std::optional<ArmConfiguration>& branch,
                          std::mt19937_64* rng) const;
  bool Converged(double position_error, double rotation_error) const;

  const KinematicModel& model_;
  IkOptions options_;
  Pose flange_from_tool_;
};

}  // namespace vilc
