#include "vilc/metrics/trajectory_metrics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "vilc/geometry/so3.h"

namespace vilc {
namespace {

// Second singular value of the centred positions (m) below this: collinear.
constexpr double kCollinearTolerance = 1e-9;

double Rms(const std::vector<double>& values) {
  double sum = 0.0;
  for (double v : values) {
    sum += v * v;
  }
  return values.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(values.size()));
}

double Median(std::vector<double> values) {
  if (values.empty()) {
    return 0.0;
  }
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) {
    return upper;
  }
  const double lower =
      *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

void MeanAndStd(const std::vector<double>& values, double* mean, double* deviation) {
  double sum = 0.0;
  for (double v : values) {
    sum += v;
  }
  *mean = sum / static_cast<double>(values.size());
  double sq = 0.0;
  for (double v : values) {
    sq += (v - *mean) * (v - *mean);
  }
  *deviation = std::sqrt(sq / static_cast<double>(values.size()));
}

}  // namespace

StatusOr<std::vector<Eigen::Vector3d>> FiniteDifferenceVelocities(
    const std::vector<Pose>& poses, const std::vector<double>& times) {
  const size_t n = poses.size();
  if (n < 2 || times.size() != n) {
    return InvalidArgument("velocities need >= 2 poses with one time each, got {} and {}", n,
                           times.size());
  }
  for (size_t i = 1; i < n; ++i) {
    if (!(times[i] > times[i - 1])) {
      return InvalidArgument("times must increase (index {})", i);
    }
  }
  std::vector<Eigen::Vector3d> velocity(n);
  velocity[0] = (poses[1].translation() - poses[0].translation()) / (times[1] - times[0]);
  velocity[n - 1] =
      (poses[n - 1].translation() - poses[n - 2].translation()) / (times[n - 1] - times[n - 2]);
  for (size_t i = 1; i + 1 < n; ++i) {
    velocity[i] =
        (poses[i + 1].translation() - poses[i - 1].translation()) / (times[i + 1] - times[i - 1]);
  }
  return velocity;
}

StatusOr<std::vector<double>> FiniteDifferenceAccelerations(const std::vector<Pose>& poses,
                                                            const std::vector<double>& times) {
  StatusOr<std::vector<Eigen::Vector3d>> v = FiniteDifferenceVelocities(poses, times);
  if (!v.ok()) {
    return v.status();
  }
  const size_t n = poses.size();
  std::vector<double> a(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t lo = i == 0 ? 0 : i - 1;
    const size_t hi = i + 1 == n ? n - 1 : i + 1;
    a[i] = ((*v)[hi] - (*v)[lo]).norm() / (times[hi] - times[lo]);
  }
  return a;
}

StatusOr<RelativeError> ComputeRelativeError(const std::vector<Pose>& truth,
                                             const std::vector<Pose>& estimate, int delta) {
  const int n = static_cast<int>(truth.size());
  if (truth.size() != estimate.size() || delta < 1 || delta >= n) {
    return InvalidArgument(
        "relative error needs equally many poses and 1 <= delta < N, got {} and {} poses, delta "
        "{}",
        truth.size(), estimate.size(), delta);
  }
  std::vector<double> position;
  std::vector<double> rotation;
  for (int i = 0; i + delta < n; ++i) {
    const Pose true_motion = truth[i].inverse() * truth[i + delta];
    const Pose estimated_motion = estimate[i].inverse() * estimate[i + delta];
    const Pose E = estimated_motion.inverse() * true_motion;  // M57
    position.push_back(E.translation().norm());
    rotation.push_back(RotationAngle(E.linear()));
  }
  RelativeError error;
  error.delta = delta;
  error.pairs = static_cast<int>(position.size());
  error.rms_position = Rms(position);
  error.rms_rotation = Rms(rotation);
  error.median_position = Median(position);
  error.median_rotation = Median(rotation);
  error.max_position = *std::max_element(position.begin(), position.end());
  error.max_rotation = *std::max_element(rotation.begin(), rotation.end());
  return error;
}

StatusOr<JointErrorStatistics> ComputeJointErrorStatistics(const std::vector<JointVector>& errors) {
  if (errors.empty()) {
    return InvalidArgument("joint error statistics need at least one waypoint");
  }
  const Eigen::Index n = errors.front().size();
  JointErrorStatistics stats;
  stats.rms = Eigen::VectorXd::Zero(n);
  stats.mean = Eigen::VectorXd::Zero(n);
  stats.max_abs = Eigen::VectorXd::Zero(n);
  for (size_t i = 0; i < errors.size(); ++i) {
    if (errors[i].size() != n || !errors[i].allFinite()) {
      return InvalidArgument("waypoint {} has {} (finite) joints, expected {}", i, errors[i].size(),
                             n);
    }
    stats.rms += errors[i].cwiseAbs2();
    stats.mean += errors[i];
    stats.max_abs = stats.max_abs.cwiseMax(errors[i].cwiseAbs());
  }
  const double count = static_cast<double>(errors.size());
  stats.rms = (stats.rms / count).cwiseSqrt();
  stats.mean /= count;
  return stats;
}

std::optional<int> ConvergenceIteration(const std::vector<double>& error_per_run, double threshold,
                                        int half_window) {
  const int runs = static_cast<int>(error_per_run.size());
  for (int r = 0; r < runs; ++r) {
    const int first = std::max(0, r - half_window);
    const int last = std::min(runs - 1, r + half_window);
    double sum = 0.0;
    for (int k = first; k <= last; ++k) {
      sum += error_per_run[static_cast<size_t>(k)];
    }
    if (sum / (last - first + 1) < threshold) {
      return r + 1;
    }
  }
  return std::nullopt;
}

StatusOr<DynamicAte> ComputeDynamicAte(const std::vector<Pose>& truth,
                                       const std::vector<Pose>& estimate,
                                       const std::vector<double>& acceleration, double threshold) {
  const size_t n = truth.size();
  if (estimate.size() != n || acceleration.size() != n) {
    return InvalidArgument("dynamic ATE needs one pose pair and one acceleration per waypoint");
  }
  std::vector<Eigen::Vector3d> dp(n);
  std::vector<Eigen::Vector3d> dphi(n);
  Eigen::Vector3d low_dp = Eigen::Vector3d::Zero();
  Eigen::Vector3d low_dphi = Eigen::Vector3d::Zero();
  DynamicAte result;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d delta_R = truth[i].linear() * estimate[i].linear().transpose();  // M52
    dp[i] = truth[i].translation() - delta_R * estimate[i].translation();                  // M53
    dphi[i] = LogSO3(delta_R);
    if (acceleration[i] >= threshold) {
      ++result.high_count;
    } else {
      ++result.low_count;
      low_dp += dp[i];
      low_dphi += dphi[i];
    }
  }
  if (result.high_count == 0 || result.low_count == 0) {
    return InvalidArgument("dynamic ATE needs waypoints above and below {} m/s^2 ({} and {})",
                           threshold, result.high_count, result.low_count);
  }
  low_dp /= result.low_count;
  low_dphi /= result.low_count;
  std::vector<double> position;
  std::vector<double> rotation;
  for (size_t i = 0; i < n; ++i) {
    if (acceleration[i] >= threshold) {
      position.push_back((dp[i] - low_dp).norm());
      rotation.push_back((dphi[i] - low_dphi).norm());
    }
  }
  result.ate_position = Rms(position);
  result.ate_rotation = Rms(rotation);
  MeanAndStd(position, &result.mean_position, &result.std_position);
  MeanAndStd(rotation, &result.mean_rotation, &result.std_rotation);
  return result;
}

StatusOr<SignalToNoise> ComputeSignalToNoise(const std::vector<Pose>& true_deviation,
                                             const std::vector<Pose>& estimated_deviation) {
  if (true_deviation.empty() || true_deviation.size() != estimated_deviation.size()) {
    return InvalidArgument("SNR needs equally many (>= 1) true and estimated deviations");
  }
  std::vector<double> signal_t;
  std::vector<double> signal_r;
  std::vector<double> noise_t;
  std::vector<double> noise_r;
  for (size_t k = 0; k < true_deviation.size(); ++k) {
    const Pose& truth = true_deviation[k];
    const Pose& estimate = estimated_deviation[k];
    signal_t.push_back(truth.translation().norm());
    signal_r.push_back(RotationAngle(truth.linear()));
    noise_t.push_back((estimate.translation() - truth.translation()).norm());
    noise_r.push_back(RotationAngle(estimate.linear().transpose() * truth.linear()));
  }
  SignalToNoise snr;
  snr.signal_position = Rms(signal_t);
  snr.signal_rotation = Rms(signal_r);
  snr.noise_position = Rms(noise_t);
  snr.noise_rotation = Rms(noise_r);
  const double inf = std::numeric_limits<double>::infinity();
  snr.snr_position = snr.noise_position > 0.0 ? snr.signal_position / snr.noise_position : inf;
  snr.snr_rotation = snr.noise_rotation > 0.0 ? snr.signal_rotation / snr.noise_rotation : inf;
  return snr;
}

std::vector<std::pair<size_t, size_t>> AssociateByTimestamp(
    const std::vector<StampedPose>& reference, const std::vector<StampedPose>& estimate,
    double max_difference) {
  std::vector<size_t> order(estimate.size());
  for (size_t k = 0; k < order.size(); ++k) {
    order[k] = k;
  }
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return estimate[a].time < estimate[b].time; });
  std::vector<bool> used(estimate.size(), false);
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t r = 0; r < reference.size(); ++r) {
    const double t = reference[r].time;
    const auto it = std::lower_bound(order.begin(), order.end(), t, [&](size_t k, double value) {
      return estimate[k].time < value;
    });
    size_t best = estimate.size();
    double best_difference = max_difference;
    for (auto candidate : {it, it == order.begin() ? it : it - 1}) {
      if (candidate == order.end()) {
        continue;
      }
      const double difference = std::abs(estimate[*candidate].time - t);
      if (!used[*candidate] && difference <= best_difference) {
        best = *candidate;
        best_difference = difference;
      }
    }
    if (best < estimate.size()) {
      used[best] = true;
      pairs.emplace_back(r, best);
    }
  }
  return pairs;
}

StatusOr<Pose> AlignRigid(const std::vector<Pose>& truth, const std::vector<Pose>& estimate) {
  if (truth.size() < 3 || truth.size() != estimate.size()) {
    return InvalidArgument("rigid alignment needs >= 3 position pairs, got {} and {}", truth.size(),
                           estimate.size());
  }
  Eigen::Matrix3Xd source(3, static_cast<Eigen::Index>(truth.size()));
  Eigen::Matrix3Xd target(3, static_cast<Eigen::Index>(truth.size()));
  for (size_t i = 0; i < truth.size(); ++i) {
    source.col(static_cast<Eigen::Index>(i)) = estimate[i].translation();
    target.col(static_cast<Eigen::Index>(i)) = truth[i].translation();
  }
  const Eigen::Matrix3Xd centred = source.colwise() - source.rowwise().mean();
  if (Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues()(1) < kCollinearTolerance) {
    return InvalidArgument("rigid alignment: the estimated positions are collinear");
  }
  const Eigen::Matrix4d A = Eigen::umeyama(source, target, false);
  Pose alignment = Pose::Identity();
  alignment.matrix() = A;
  return alignment;
}

StatusOr<StampedTrajectoryError> ComputeStampedTrajectoryError(
    const std::vector<StampedPose>& reference, const std::vector<StampedPose>& estimate,
    Alignment alignment, double max_difference) {
  const auto pairs = AssociateByTimestamp(reference, estimate, max_difference);
  const size_t needed = alignment == Alignment::kSe3 ? 3 : 2;
  if (pairs.size() < needed) {
    return InvalidArgument("only {} poses associated within {} s (need {})", pairs.size(),
                           max_difference, needed);
  }
  std::vector<Pose> truth;
  std::vector<Pose> est;
  std::vector<double> truth_times;
  std::vector<double> est_times;
  for (const auto& [r, e] : pairs) {
    truth.push_back(reference[r].pose);
    est.push_back(estimate[e].pose);
    truth_times.push_back(reference[r].time);
    est_times.push_back(estimate[e].time);
  }
  StampedTrajectoryError result;
  result.pairs = static_cast<int>(pairs.size());
  if (alignment == Alignment::kSe3) {
    StatusOr<Pose> aligned = AlignRigid(truth, est);
    if (!aligned.ok()) {
      return aligned.status();
    }
    result.alignment = *aligned;
    for (Pose& pose : est) {
      pose = result.alignment * pose;
    }
  }
  StatusOr<std::vector<Eigen::Vector3d>> true_velocity =
      FiniteDifferenceVelocities(truth, truth_times);
  StatusOr<std::vector<Eigen::Vector3d>> est_velocity = FiniteDifferenceVelocities(est, est_times);
  if (!true_velocity.ok() || !est_velocity.ok()) {
    return !true_velocity.ok() ? true_velocity.status() : est_velocity.status();
  }
  StatusOr<TrajectoryError> error =
      ComputeTrajectoryError(truth, est, *true_velocity, *est_velocity);
  if (!error.ok()) {
    return error.status();
  }
  result.error = *error;
  return result;
}

}  // namespace vilc
