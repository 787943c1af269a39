#include "vilc/experiment/trial_summary.h"

#include <algorithm>
#include <filesystem>
#include <optional>

#include <fmt/format.h>

#include "vilc/experiment/run_metrics.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/metrics/trajectory_metrics.h"
#include "vilc/report/run_result.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// Final ATE: mean and standard deviation over the last runs (thesis Table 4.6).
constexpr int kFinalRuns = 5;
// The convergence thresholds of thesis Table 4.6 (whatever the stop criteria).
constexpr double kConvergedPosition = 3e-3;  // m
constexpr double kConvergedRotation = 4e-3;  // rad

report::AteStats FinalAte(const std::vector<double>& position,
                          const std::vector<double>& rotation) {
  const size_t k = std::min<size_t>(kFinalRuns, position.size());
  const auto [p, ps] = MeanAndStd(std::vector<double>(position.end() - k, position.end()));
  const auto [r, rs] = MeanAndStd(std::vector<double>(rotation.end() - k, rotation.end()));
  return {p, r, ps, rs};
}

report::ConvergedRun Converged(const std::vector<double>& position,
                               const std::vector<double>& rotation) {
  return {ConvergenceIteration(position, kConvergedPosition),
          ConvergenceIteration(rotation, kConvergedRotation)};
}

// The flange's |a| at the high-acceleration waypoints of the reference run (the
// waypoints of the dynamic ATE), by forward kinematics of a run's reported
// joints and central differences (thesis Sec. 4.2: "numerical differentiation
// of the end-effector's position, derived from forward kinematics").
class PeakTcpAcceleration {
 public:
  // nullopt: no reference joint log yet, or one without times (nothing to
  // differentiate).
  static StatusOr<std::optional<PeakTcpAcceleration>> Of(const Session& session,
                                                         const CellModel& cell) {
    const std::string path = session.RunDir(0) + "/joints.csv";
    if (!fs::exists(path)) {
      return std::optional<PeakTcpAcceleration>();
    }
    StatusOr<JointTable> reference = ReadJointTable(path, cell.rig.robot.num_joints());
    if (!reference.ok()) {
      return reference.status();
    }
    if (!reference->has_times() || reference->joints.size() < 2) {
      return std::optional<PeakTcpAcceleration>();
    }
    std::vector<Pose> cameras;
    for (const JointVector& q : reference->joints) {
      cameras.push_back(cell.rig.WorldFromCamera(q));
    }
    StatusOr<std::vector<double>> a = FiniteDifferenceAccelerations(cameras, reference->times);
    if (!a.ok()) {
      return std::optional<PeakTcpAcceleration>();  // times that do not increase
    }
    const double threshold = HighAccelerationThreshold(*a);
    std::vector<size_t> peaks;
    for (size_t i = 0; i < a->size(); ++i) {
      if ((*a)[i] >= threshold) {
        peaks.push_back(i);
      }
    }
    return std::optional<PeakTcpAcceleration>(PeakTcpAcceleration(cell, std::move(peaks)));
  }

  // Mean |a| of the flange over the peak waypoints in `run` (m/s^2); nullopt
  // when the run's joint log has no times or too few rows.
  StatusOr<std::optional<double>> InRun(const Session& session, int run) const {
    const std::string path = session.RunDir(run) + "/joints.csv";
    StatusOr<JointTable> table = ReadJointTable(path, cell_.rig.robot.num_joints());
    if (!table.ok()) {
      return table.status();
    }
    if (!table->has_times() || table->joints.size() <= peaks_.back()) {
      return std::optional<double>();
    }
    std::vector<Pose> flange;
    for (const JointVector& q : table->joints) {
      flange.push_back(cell_.rig.robot.FlangePose(q));
    }
    StatusOr<std::vector<double>> a = FiniteDifferenceAccelerations(flange, table->times);
    if (!a.ok()) {
      return std::optional<double>();  // times that do not increase
    }
    double sum = 0.0;
    for (const size_t i : peaks_) {
      sum += (*a)[i];
    }
    return std::optional<double>(sum / static_cast<double>(peaks_.size()));
  }

 private:
  PeakTcpAcceleration(const CellModel& cell, std::vector<size_t> peaks)
      : cell_(cell), peaks_(std::move(peaks)) {}

  const CellModel& cell_;
  std::vector<size_t> peaks_;  // never empty
};

// The camera poses of one run at the waypoints, estimated
// (T_W_Cj = T_W_Cgt T_Cj_Cgt^-1, M37; nullopt where the odometry failed) and,
// when the simulator recorded them, true.
struct RunCameraPoses {
  std::vector<std::optional<Pose>> estimated;
  std::vector<Pose> truth;  // empty for a real cell
};

StatusOr<RunCameraPoses> ReadRunCameraPoses(const Session& session, int run,
                                            const std::vector<Pose>& reference) {
  StatusOr<std::vector<CameraDeviation>> deviations =
      session.ReadDeviations(run, static_cast<int>(reference.size()));
  if (!deviations.ok()) {
    return deviations.status();
  }
  RunCameraPoses poses;
  for (size_t i = 0; i < reference.size(); ++i) {
    const CameraDeviation& d = (*deviations)[i];
    poses.estimated.push_back(
        d.usable() ? std::optional<Pose>(reference[i] * d.current_from_reference.inverse())
                   : std::nullopt);
  }
  StatusOr<std::vector<Pose>> truth = ReadTruePoses(session, run, reference.size());
  if (!truth.ok()) {
    return truth.status();
  }
  poses.truth = std::move(truth).value();
  return poses;
}

// ATE (eqs. 2.39-2.40) of the estimated poses of `later` against those of
// `first`, over the waypoints estimated in both.
StatusOr<TrajectoryError> EstimatedAteBetween(const RunCameraPoses& first,
                                              const RunCameraPoses& later) {
  std::vector<Pose> a;
  std::vector<Pose> b;
  for (size_t i = 0; i < first.estimated.size(); ++i) {
    if (first.estimated[i] && later.estimated[i]) {
      a.push_back(*first.estimated[i]);
      b.push_back(*later.estimated[i]);
    }
  }
  return ComputeTrajectoryError(a, b);
}

// Thesis Fig. 4.9: how far each run of a trial without learning has drifted
// from run 1, as the ATE of run j's camera poses against run 1's (estimated;
// true when recorded). Run 1 is 0 by definition; the ATE against the reference
// run (the runs' `ate_*`) adds the deviation that run 1 already had.
StatusOr<std::vector<report::DriftEntry>> DriftFromFirstRun(const Session& session,
                                                            const CellModel& cell,
                                                            const std::vector<int>& runs) {
  StatusOr<JointTable> reference_joints =
      ReadJointTable(session.RunDir(0) + "/joints.csv", cell.rig.robot.num_joints());
  if (!reference_joints.ok()) {
    return reference_joints.status();
  }
  std::vector<Pose> reference;
  for (const JointVector& q : reference_joints->joints) {
    reference.push_back(cell.rig.WorldFromCamera(q));
  }
  std::vector<report::DriftEntry> drift;
  std::optional<RunCameraPoses> first;
  for (const int run : runs) {
    StatusOr<RunCameraPoses> poses = ReadRunCameraPoses(session, run, reference);
    if (!poses.ok()) {
      return poses.status();
    }
    if (!first) {
      first = *poses;
    }
    StatusOr<TrajectoryError> estimated = EstimatedAteBetween(*first, *poses);
    if (!estimated.ok()) {
      return InvalidArgument("run {}: no waypoint estimated in both it and run {}", run, runs[0]);
    }
    report::DriftEntry entry{run, {estimated->ate_position, estimated->ate_rotation}, {}};
    if (!first->truth.empty() && !poses->truth.empty()) {
      StatusOr<TrajectoryError> truth = ComputeTrajectoryError(first->truth, poses->truth);
      if (!truth.ok()) {
        return truth.status();
      }
      entry.ate_true = report::AtePair{truth->ate_position, truth->ate_rotation};
    }
    drift.push_back(entry);
  }
  return drift;
}
// The runs whose update is complete, in order, as recorded.
StatusOr<std::vector<report::RunResult>> ReadCompletedRuns(const Session& session) {
  std::vector<report::RunResult> results;
  for (int run : session.ExistingRuns()) {
    StatusOr<RunStatus> status = session.ReadStatus(run);
    if (!status.ok()) {
      return status.status();
    }
    if (!status->Has(RunStep::kUpdated)) {
      break;
    }
    const std::string path = session.RunDir(run) + "/result.json";
    StatusOr<Json> json = ReadJson(path);
    if (!json.ok()) {
      return json.status();
    }
    StatusOr<report::RunResult> result = report::RunResultFromJson(*json, path);
    if (!result.ok()) {
      return result.status();
    }
    results.push_back(std::move(result).value());
  }
  if (results.empty()) {
    return InvalidArgument("{} has no completed run yet", session.dir());
  }
  return results;
}

// The counts over all runs: clamps, rollbacks, fallbacks, failed waypoints,
// and the waypoints whose joint error was not "ok", by status (an arm
// configuration change or an IK failure keeps the waypoint's command).
report::TrialCounts Counts(const std::vector<report::RunResult>& results) {
  report::TrialCounts counts;
  auto& statuses = counts.waypoint_status;
  for (const report::RunResult& r : results) {
    counts.clamps += r.clamps;
    counts.rollbacks += r.rolled_back ? 1 : 0;
    counts.fallbacks += r.fallbacks;
    counts.failed_waypoints += r.failed_waypoints;
    for (const auto& run_status : r.waypoint_status) {
      if (run_status.first == "ok") {
        continue;
      }
      const auto it = std::find_if(statuses.begin(), statuses.end(), [&run_status](const auto& s) {
        return s.first == run_status.first;
      });
      if (it == statuses.end()) {
        statuses.push_back(run_status);
      } else {
        it->second += run_status.second;
      }
    }
  }
  return counts;
}

// Table 4.7 over the runs: the mean dynamic ATE and, where the reference run
// has times, the mean peak acceleration of the flange and the inertial force
// m a of the payload on it ("theoretical inertia"); null without a dynamic
// ATE.
StatusOr<std::optional<report::DynamicAte>> DynamicAteOfTrial(
    const Session& session, const CellModel& cell, const std::vector<report::RunResult>& results) {
  std::vector<double> dyn_p, dyn_r;
  for (const report::RunResult& r : results) {
    if (r.dynamic_ate_estimated) {
      dyn_p.push_back(r.dynamic_ate_estimated->position_m);
      dyn_r.push_back(r.dynamic_ate_estimated->rotation_rad);
    }
  }
  if (dyn_p.empty()) {
    return std::optional<report::DynamicAte>();
  }
  const auto [p, ps] = MeanAndStd(dyn_p);
  const auto [r, rs] = MeanAndStd(dyn_r);
  report::DynamicAte dynamic{std::nullopt, std::nullopt, {p, r, ps, rs}};
  StatusOr<std::optional<PeakTcpAcceleration>> peak = PeakTcpAcceleration::Of(session, cell);
  if (!peak.ok()) {
    return peak.status();
  }
  std::vector<double> tcp_acceleration;
  for (const report::RunResult& result : results) {
    if (!peak->has_value()) {
      break;
    }
    StatusOr<std::optional<double>> a = (*peak)->InRun(session, result.run);
    if (!a.ok()) {
      return a.status();
    }
    if (a->has_value()) {
      tcp_acceleration.push_back(**a);
    }
  }
  if (!tcp_acceleration.empty()) {
    const double a = MeanAndStd(tcp_acceleration).first;
    dynamic.tcp_acceleration_mps2 = a;
    if (cell.payload_mass_kg > 0.0) {
      dynamic.inertia_n = cell.payload_mass_kg * a;
    }
  }
  return std::optional<report::DynamicAte>(dynamic);
}

// The ATE series of Table 4.6: convergence run and final ATE, estimated and
// (with the truth) true.
void AddConvergence(const std::vector<report::RunResult>& results, report::TrialRecord* trial) {
  std::vector<double> est_p, est_r, true_p, true_r;
  for (const report::RunResult& r : results) {
    est_p.push_back(r.ate_estimated.position_m);
    est_r.push_back(r.ate_estimated.rotation_rad);
    if (r.ate_true) {
      true_p.push_back(r.ate_true->position_m);
      true_r.push_back(r.ate_true->rotation_rad);
    }
  }
  trial->converged_run = Converged(est_p, est_r);
  trial->final_ate_estimated = FinalAte(est_p, est_r);
  if (!true_p.empty()) {
    trial->converged_run_true = Converged(true_p, true_r);
    trial->final_ate_true = FinalAte(true_p, true_r);
  }
}

// The trial's identity and its first run (thesis Table 4.8 "Initial": the
// reference run's execution time).
report::TrialRecord TrialHead(const Session& session, double speed,
                              const report::RunResult& first) {
  report::TrialRecord trial;
  trial.law = LawLabel(session.config());
  trial.name = fmt::format("{}@{:.0f}%", trial.law, 100.0 * speed);
  trial.speed = speed;
  trial.session = session.dir();
  trial.tcp_velocity_mps = {first.tcp_velocity_mean_mps, first.tcp_velocity_std_mps};
  trial.initial_ate = first.ate_true ? *first.ate_true : first.ate_estimated;
  const StatusOr<JointTable> reference = ReadJointTable(session.RunDir(0) + "/joints.csv");
  trial.initial_execution_time_s =
      reference.ok() && reference->has_times() ? reference->times.back() : first.execution_time_s;
  return trial;
}

}  // namespace

StatusOr<report::TrialRecord> TrialSummary(const Session& session, double speed,
                                           const CellModel& cell) {
  StatusOr<std::vector<report::RunResult>> results = ReadCompletedRuns(session);
  if (!results.ok()) {
    return results.status();
  }
  report::TrialRecord trial = TrialHead(session, speed, results->front());
  trial.runs = *results;
  AddConvergence(*results, &trial);
  StatusOr<std::optional<report::DynamicAte>> dynamic = DynamicAteOfTrial(session, cell, *results);
  if (!dynamic.ok()) {
    return dynamic.status();
  }
  trial.dynamic_ate = *dynamic;
  const auto at = [&results](size_t run) {
    return run <= results->size() ? std::optional<double>((*results)[run - 1].execution_time_s)
                                  : std::nullopt;
  };
  trial.execution_time_s = {trial.initial_execution_time_s, at(1), at(50), at(100)};
  trial.counts = Counts(*results);
  if (!session.config().learning) {
    std::vector<int> completed;
    for (const report::RunResult& r : *results) {
      completed.push_back(r.run);
    }
    StatusOr<std::vector<report::DriftEntry>> drift = DriftFromFirstRun(session, cell, completed);
    if (!drift.ok()) {
      return drift.status();
    }
    trial.drift_from_first_run = std::move(drift).value();
  }
  return trial;
}

}  // namespace vilc
