#include "vilc/ilc/controller.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <utility>

#include <Eigen/Cholesky>

#include "vilc/util/status_path.h"

namespace vilc {

Status DivergenceOptions::Validate() const {
  return FirstError({CheckRange("growth_runs", growth_runs, kGrowthRunsRange),
                     CheckRange("growth_factor", growth_factor, kGrowthFactorRange),
                     CheckRange("jump_factor", jump_factor, kJumpFactorRange),
                     CheckRange("jump_sigmas", jump_sigmas, kJumpSigmasRange),
                     CheckRange("gain_reduction", gain_reduction, kGainReductionRange),
                     CheckRange("error_floor", error_floor, kErrorFloorRange)});
}

Status StopCriteria::Validate() const {
  return WithPath(FirstError({CheckRange("position_ate", position_ate, kPositionAteRange),
                              CheckRange("rotation_ate", rotation_ate, kRotationAteRange),
                              CheckRange("max_runs", max_runs, kMaxRunsRange)}),
                  "stop criteria: ");
}

const char* StopReasonName(StopReason reason) {
  switch (reason) {
    case StopReason::kContinue:
      return "continue";
    case StopReason::kConverged:
      return "converged";
    case StopReason::kMaxRuns:
      return "max_runs";
  }
  return "unknown";
}

StopReason CheckStop(const StopCriteria& criteria, double position_ate, double rotation_ate,
                     int run) {
  const Status valid = criteria.Validate();
  VILC_CHECK(valid.ok(), "invalid stop criteria: {}", valid.message());
  if (position_ate < criteria.position_ate && rotation_ate < criteria.rotation_ate) {
    return StopReason::kConverged;
  }
  return run >= criteria.max_runs ? StopReason::kMaxRuns : StopReason::kContinue;
}

Status IlcOptions::Validate() const {
  return FirstError(
      {WithPath(laws.Validate(), "laws."), WithPath(q_filter.Validate(), "q_filter: "),
       WithPath(safety.Validate(), "safety."), WithPath(divergence.Validate(), "divergence.")});
}

StatusOr<IlcController> IlcController::Create(const std::vector<JointVector>& reference_joints,
                                              const std::vector<double>& waypoint_times,
                                              const JointVector& lower_limits,
                                              const JointVector& upper_limits, IlcOptions options) {
  if (Status status = options.Validate(); !status.ok()) {
    return status;
  }
  const size_t count = reference_joints.size();
  const Eigen::Index n = lower_limits.size();
  if (count == 0 || waypoint_times.size() != count) {
    return InvalidArgument("{} reference waypoints but {} waypoint times", count,
                           waypoint_times.size());
  }
  Eigen::MatrixXd reference(static_cast<Eigen::Index>(count), n);
  Eigen::VectorXd dt = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(count));
  for (size_t i = 0; i < count; ++i) {
    const JointVector& q = reference_joints[i];
    if (q.size() != n || !q.allFinite() || !std::isfinite(waypoint_times[i])) {
      return InvalidArgument("reference waypoint {} must have {} finite joints and a finite time",
                             i, n);
    }
    if ((q.array() < lower_limits.array()).any() || (q.array() > upper_limits.array()).any()) {
      return InvalidArgument("reference waypoint {} is outside the joint limits", i);
    }
    reference.row(static_cast<Eigen::Index>(i)) = q.transpose();
    if (i > 0) {
      dt[static_cast<Eigen::Index>(i)] = waypoint_times[i] - waypoint_times[i - 1];
    }
  }
  StatusOr<SafetyProjector> projector =
      SafetyProjector::Create(lower_limits, upper_limits, dt, options.safety);
  if (!projector.ok()) {
    return projector.status();
  }
  StatusOr<std::unique_ptr<LearningLaw>> law = MakeLearningLaw(options.law, options.laws);
  if (!law.ok()) {
    return law.status();
  }
  return IlcController(std::move(reference), std::move(dt), std::move(law).value(),
                       std::move(projector).value(), std::move(options));
}

std::vector<JointVector> IlcController::ToVectors(const Eigen::MatrixXd& m) const {
  std::vector<JointVector> out;
  out.reserve(static_cast<size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    out.emplace_back(m.row(i).transpose());
  }
  return out;
}

std::vector<JointVector> IlcController::command() const { return ToVectors(current_); }

bool IlcController::Diverging(double joint_rms, double error_rms, double noise_rms) const {
  const DivergenceOptions& d = options_.divergence;
  if (!d.enabled || joint_rms <= d.error_floor || best_error_ < 0.0) {
    return false;
  }
  const bool jump = error_rms > d.jump_factor * best_error_ + d.jump_sigmas * noise_rms;
  const size_t runs = static_cast<size_t>(d.growth_runs);
  bool growing = history_.size() > runs &&
                 history_.back() >= d.growth_factor * history_[history_.size() - 1 - runs];
  for (size_t r = history_.size() - std::min(history_.size(), runs); growing && r < history_.size();
       ++r) {
    growing = history_[r] > history_[r - 1];
  }
  return jump || growing;
}

IlcUpdate IlcController::RefusedUpdate(IlcUpdate update, std::string message) const {
  update.refused = true;
  update.command = command();
  update.message = std::move(message);
  for (uint32_t& f : update.flags) {
    f = kFlagRefused;
  }
  for (std::string& m : update.messages) {
    m = update.message;
  }
  return update;
}

// The covariance Sigma_i of waypoint i, when it has one of the right size:
// its trace counts for the noise, and e_i^T Sigma_i^-1 e_i for the whitened
// error where Sigma_i is positive definite (LDL^T with D > 0).
void IlcController::AddCovariance(const JointErrors& errors, size_t i, LawInput* input,
                                  ErrorSums* sums) const {
  const Eigen::Index n = reference_.cols();
  const JointVector& e = errors.error[i];
  if (!errors.covariance.empty() && errors.covariance[i] && errors.covariance[i]->rows() == n &&
      errors.covariance[i]->cols() == n && errors.covariance[i]->allFinite()) {
    input->covariance[i] = errors.covariance[i];
    sums->noise_sq += errors.covariance[i]->trace();
    ++sums->with_covariance;
    // e^T Sigma^-1 e, where Sigma is positive definite.
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(*errors.covariance[i]);
    if (ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 0.0).all()) {
      sums->whitened_sq += e.dot(ldlt.solve(e));
      ++sums->whitened;
    }
  }
}

// The law's input e_j, c_j = u_j - u_1 (M50) and the covariances: which
// waypoints have an error that may drive the update, and why not.
LawInput IlcController::CollectErrors(const JointErrors& errors, IlcUpdate* update,
                                      ErrorSums* sums) const {
  const Eigen::Index count = reference_.rows();
  const Eigen::Index n = reference_.cols();
  const size_t expected = static_cast<size_t>(count);
  LawInput input;
  input.error = Eigen::MatrixXd::Zero(count, n);
  input.usable.assign(expected, false);
  input.dt = dt_;
  input.correction = current_ - reference_;
  input.covariance.assign(expected, std::nullopt);
  for (size_t i = 0; i < expected; ++i) {
    const Eigen::Index r = static_cast<Eigen::Index>(i);
    const JointVector& e = errors.error[i];
    const WaypointErrorStatus status = errors.status[i];
    std::string why;
    if (!errors.usable[i]) {
      why =
          std::string(WaypointErrorStatusName(status)) +
          (i < errors.message.size() && !errors.message[i].empty() ? ": " + errors.message[i] : "");
    } else if (e.size() != n) {
      why = fmt::format("error has {} joints, expected {}", e.size(), n);
    } else if (!e.allFinite()) {
      why = "error is not finite";
    }
    if (!why.empty()) {
      update->flags[i] |= kFlagKeptCommand;
      update->messages[i] = why;
      continue;
    }
    if (status == WaypointErrorStatus::kOdometryFallback) {
      update->flags[i] |= kFlagFallbackEstimate;
    } else if (status == WaypointErrorStatus::kPreviousWaypointError) {
      update->flags[i] |= kFlagPreviousWaypointError;
    }
    if (status != WaypointErrorStatus::kOk && i < errors.message.size()) {
      update->messages[i] = errors.message[i];
    }
    input.usable[i] = true;
    input.error.row(r) = e.transpose();
    sums->error_sq += e.squaredNorm();
    ++sums->usable;
    AddCovariance(errors, i, &input, sums);
  }
  return input;
}

// error_rms = sqrt(sum |e_i|^2 / N_usable); the error for divergence is that
// RMS, or sqrt(sum e_i^T Sigma_i^-1 e_i / N_usable) when every usable
// waypoint has a positive definite covariance (`whiten`). The noise is
// sqrt(mean tr(Sigma_i)), or sqrt(n) in whitened units.
IlcController::ErrorMeasure IlcController::MeasureError(const ErrorSums& sums,
                                                        IlcUpdate* update) const {
  const Eigen::Index n = reference_.cols();
  update->error_rms = sums.usable > 0 ? std::sqrt(sums.error_sq / sums.usable) : 0.0;
  ErrorMeasure measure;
  measure.error = update->error_rms;
  measure.noise_rms =
      sums.with_covariance > 0 ? std::sqrt(sums.noise_sq / sums.with_covariance) : 0.0;
  if (options_.divergence.whiten && sums.usable > 0 && sums.whitened == sums.usable) {
    // In units of the noise: near a wrist singularity the joint error swings
    // along the direction the camera hardly sees, and the plain RMS is then
    // mostly that swing (docs/ilc.md "Safety"). Pure noise gives sqrt(n).
    measure.error = std::sqrt(sums.whitened_sq / sums.usable);
    measure.noise_rms = std::sqrt(static_cast<double>(n));
  }
  return measure;
}

// Divergence: the candidate is the best command so far (the projection
// still limits the step), the law forgets its memory and its gain drops by
// gain_reduction.
Eigen::MatrixXd IlcController::RollBack(double error, IlcUpdate* update) {
  // Back to the best command, at most max_step per run (the projection).
  law_->Reset();
  law_->ScaleGain(options_.divergence.gain_reduction);
  gain_scale_ *= options_.divergence.gain_reduction;
  history_.clear();
  update->rolled_back = true;
  for (uint32_t& f : update->flags) {
    f |= kFlagRolledBack;
  }
  update->message =
      fmt::format("error {:.3g} diverging from the best {:.3g}: rolled back", error, best_error_);
  // The run after the rollback is the new baseline. A disturbance that
  // drifts makes the old best error unreachable, and comparing with it
  // would roll back run after run while the command stands still.
  best_error_ = -1.0;
  return best_;
}

// The learning step: delta = law(e_j), c' = Q(c_j + delta) (M50) and the
// candidate u' = u_1 + c'; waypoints without a usable error keep u_j.
Eigen::MatrixXd IlcController::Learn(const LawInput& input, double error) {
  if (best_error_ < 0.0 || error < best_error_) {
    best_error_ = error;
    best_ = current_;
  }
  Eigen::MatrixXd delta = law_->Update(input);
  const Eigen::MatrixXd correction =
      ApplyQFilter(options_.q_filter, input.correction + delta);  // M50
  Eigen::MatrixXd candidate = reference_ + correction;
  for (Eigen::Index i = 0; i < candidate.rows(); ++i) {
    if (!input.usable[static_cast<size_t>(i)]) {
      candidate.row(i) = current_.row(i);  // the waypoint keeps its command
    }
  }
  return candidate;
}

// u_{j+1} = Project(u_j, u') (M51), and on to the next run.
IlcUpdate IlcController::ProjectAndAdvance(const Eigen::MatrixXd& candidate, int usable,
                                           IlcUpdate update) {
  std::vector<uint32_t> projection_flags;
  StatusOr<Eigen::MatrixXd> next = projector_.Project(current_, candidate, &projection_flags);
  if (!next.ok()) {
    // Cannot happen for a command this controller produced; keep it.
    update.refused = true;
    update.command = command();
    update.message = "safety projection refused: " + next.status().message();
    return update;
  }
  for (size_t i = 0; i < projection_flags.size(); ++i) {
    update.flags[i] |= projection_flags[i];
  }
  current_ = std::move(next).value();
  ++run_;
  update.gain_scale = gain_scale_;
  update.command = command();
  if (update.message.empty()) {
    update.message = fmt::format("run {}: {} of {} waypoints learned, error {:.3g} rad", run_ - 1,
                                 usable, reference_.rows(), update.error_rms);
  }
  return update;
}

IlcUpdate IlcController::Update(const JointErrors& errors) {
  const Eigen::Index count = reference_.rows();
  IlcUpdate update;
  update.flags.assign(static_cast<size_t>(count), kFlagNone);
  update.messages.assign(static_cast<size_t>(count), "");
  update.gain_scale = gain_scale_;
  const size_t expected = static_cast<size_t>(count);
  if (errors.error.size() != expected || errors.usable.size() != expected ||
      errors.status.size() != expected ||
      (!errors.covariance.empty() && errors.covariance.size() != expected)) {
    return RefusedUpdate(std::move(update),
                         fmt::format("errors for {} waypoints, expected {}: update refused",
                                     errors.error.size(), count));
  }
  ErrorSums sums;
  const LawInput input = CollectErrors(errors, &update, &sums);
  const ErrorMeasure measure = MeasureError(sums, &update);
  Eigen::MatrixXd candidate = current_;
  if (sums.usable > 0) {
    history_.push_back(measure.error);
    candidate = Diverging(update.error_rms, measure.error, measure.noise_rms)
                    ? RollBack(measure.error, &update)
                    : Learn(input, measure.error);
  }
  return ProjectAndAdvance(candidate, sums.usable, std::move(update));
}

}  // namespace vilc
