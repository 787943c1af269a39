#pragma once

// The iterative learning controller over the runs of one task (thesis 3.3,
// DESIGN.md): from the joint errors of run j (joint_error.h) it computes the
// command of run j + 1,
//
//   delta     = law(e_j)                                  (learning_law.h)
//   c'        = Q(c_j + delta),   c_j = u_j - u_1          (q_filter.h, M50)
//   u_{j+1}   = Project(u_j, u_1 + c')                     (safety.h, M51)
//
// and reports per waypoint what happened (safety.h SafetyFlag). A waypoint
// without a usable error (failed estimate, NaN, wrong joint count) keeps its
// command. Divergence: when the error grew in `growth_runs` consecutive runs
// by `growth_factor` in all, or jumped above `jump_factor` times the best
// error by more than `jump_sigmas` measurement standard deviations, the next
// command is the best one so far (the command whose run had the smallest
// error), the law forgets its memory, its gain is multiplied by
// `gain_reduction`, and the run after the rollback is the new baseline. The
// error is the RMS of the joint errors whitened by their covariances when all
// have one (`whiten`), else the plain RMS.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vilc/ilc/joint_error.h"
#include "vilc/ilc/learning_law.h"
#include "vilc/ilc/q_filter.h"
#include "vilc/ilc/safety.h"

namespace vilc {

// The accepted ranges (docs/ilc.md, "Ranges").
inline constexpr ValueRange kGrowthRunsRange = ClosedRange(1.0, 1e3, "runs");
inline constexpr ValueRange kGrowthFactorRange = ClosedRange(1.0, 1e3);
inline constexpr ValueRange kJumpFactorRange = {1.0, 1e3, true, false, ""};  // (1, 1000]
inline constexpr ValueRange kJumpSigmasRange = ClosedRange(0.0, 1e3);
inline constexpr ValueRange kGainReductionRange = PositiveRange(1.0);
inline constexpr ValueRange kErrorFloorRange = ClosedRange(0.0, 1.0, "rad");
// A threshold of 1 m or 1 rad stops at once; 10000 runs is days of a cell.
inline constexpr ValueRange kPositionAteRange = ClosedRange(0.0, 1.0, "m");
inline constexpr ValueRange kRotationAteRange = ClosedRange(0.0, 1.0, "rad");
inline constexpr ValueRange kMaxRunsRange = ClosedRange(1.0, 1e4, "runs");

struct DivergenceOptions {
  bool enabled = true;
  int growth_runs = 2;  // consecutive runs with a growing error ...
  // ... that grew to at least this factor times the error before them: at
  // the noise floor the error also grows twice in a row now and then, and a
  // rollback to an old command there would undo the correction of a drift.
  double growth_factor = 1.5;
  double jump_factor = 3.0;     // error / best error that counts as a jump ...
  double jump_sigmas = 5.0;     // ... if also this many noise standard deviations above it
  double gain_reduction = 0.5;  // gain factor after a rollback
  // Measure the error in units of its noise, sqrt(e^T Sigma^-1 e) per
  // waypoint, when every usable waypoint has a covariance; else the RMS.
  bool whiten = true;
  // Errors below this (rad, RMS) never count as growing or jumping: the
  // numerical floor of a perfect sensor.
  double error_floor = 1e-9;
  Status Validate() const;
};

// Learning stops when both ATE thresholds are met or after max_runs runs.
struct StopCriteria {
  double position_ate = 3e-3;  // m (thesis Table 4.6)
  double rotation_ate = 4e-3;  // rad
  int max_runs = 100;
  Status Validate() const;
};
enum class StopReason { kContinue, kConverged, kMaxRuns };
const char* StopReasonName(StopReason reason);
// `run` is the number of the run that produced the ATE values (>= 1).
// Throws ContractViolation on invalid criteria (call Validate first).
StopReason CheckStop(const StopCriteria& criteria, double position_ate, double rotation_ate,
                     int run);

struct IlcOptions {
  LearningLawKind law = LearningLawKind::kThesis;
  LearningLawOptions laws;
  QFilterOptions q_filter;
  SafetyOptions safety;
  DivergenceOptions divergence;
  Status Validate() const;
};

// The outcome of one update.
struct IlcUpdate {
  std::vector<JointVector> command;   // u_{j+1}
  std::vector<uint32_t> flags;        // SafetyFlag bits per waypoint
  std::vector<std::string> messages;  // why, per waypoint (empty when nothing happened)
  bool refused = false;               // the input was unusable: command unchanged
  bool rolled_back = false;
  double error_rms = 0.0;   // RMS of the usable joint errors of run j (rad)
  double gain_scale = 1.0;  // product of the gain reductions so far
  std::string message;      // summary
};

class IlcController {
 public:
  // `reference_joints` = q_gt = u_1; `waypoint_times` t_i (s, increasing);
  // joint limits from the model. Invalid input: sizes, non-finite values,
  // references outside the limits or invalid options.
  static StatusOr<IlcController> Create(const std::vector<JointVector>& reference_joints,
                                        const std::vector<double>& waypoint_times,
                                        const JointVector& lower_limits,
                                        const JointVector& upper_limits, IlcOptions options);

  // The command of the current run (u_1 before the first update).
  std::vector<JointVector> command() const;
  int run() const { return run_; }  // the run the current command is for (1-based)

  // Learns from the errors of the current run and moves to the next.
  // Wrong waypoint counts refuse the update (command unchanged, every
  // waypoint flagged refused); per-waypoint problems keep that waypoint's
  // command. Never throws on bad error values.
  IlcUpdate Update(const JointErrors& errors);

 private:
  IlcController(Eigen::MatrixXd reference, Eigen::VectorXd dt, std::unique_ptr<LearningLaw> law,
                SafetyProjector projector, IlcOptions options)
      : reference_(std::move(reference)),
        current_(reference_),
        best_(reference_),
        law_(std::move(law)),
        projector_(std::move(projector)),
        options_(std::move(options)),
        dt_(std::move(dt)) {}
  // Sums over the usable waypoints of one run's errors.
  struct ErrorSums {
    double error_sq = 0.0;     // sum |e_i|^2
    double noise_sq = 0.0;     // sum tr(Sigma_i) over the waypoints with a covariance
    double whitened_sq = 0.0;  // sum e_i^T Sigma_i^-1 e_i over the positive definite Sigma_i
    int usable = 0;
    int with_covariance = 0;
    int whitened = 0;
  };
  // The run's error as measured for divergence, and its noise.
  struct ErrorMeasure {
    double error = 0.0;
    double noise_rms = 0.0;
  };

  std::vector<JointVector> ToVectors(const Eigen::MatrixXd& m) const;
  // `joint_rms` the plain RMS (for the floor), `error_rms` and `noise_rms`
  // the error and noise as measured for divergence.
  bool Diverging(double joint_rms, double error_rms, double noise_rms) const;
  // The steps of Update().
  IlcUpdate RefusedUpdate(IlcUpdate update, std::string message) const;
  LawInput CollectErrors(const JointErrors& errors, IlcUpdate* update, ErrorSums* sums) const;
  void AddCovariance(const JointErrors& errors, size_t i, LawInput* input, ErrorSums* sums) const;
  ErrorMeasure MeasureError(const ErrorSums& sums, IlcUpdate* update) const;
  Eigen::MatrixXd RollBack(double error, IlcUpdate* update);
  Eigen::MatrixXd Learn(const LawInput& input, double error);
  IlcUpdate ProjectAndAdvance(const Eigen::MatrixXd& candidate, int usable, IlcUpdate update);

  Eigen::MatrixXd reference_;    // u_1 = q_gt (N x n)
  Eigen::MatrixXd current_;      // u_j
  Eigen::MatrixXd best_;         // the command with the smallest error so far
  double best_error_ = -1.0;     // its error for divergence (< 0: none yet, or after a rollback)
  std::vector<double> history_;  // error for divergence per run
  int run_ = 1;
  double gain_scale_ = 1.0;
  std::unique_ptr<LearningLaw> law_;
  SafetyProjector projector_;
  IlcOptions options_;
  Eigen::VectorXd dt_;
};

}  // namespace vilc
