#include "vilc/ilc/drift_prediction.h"

#include <cmath>
#include <tuple>

#include "vilc/ilc/q_filter.h"

namespace vilc {
namespace {

// Filtered mask weights below this: no waypoint nearby has a rate (M49i).
constexpr double kMinWeight = 1e-12;

}  // namespace

Status DriftPredictionOptions::Validate() const {
  for (const auto& [name, value, range] :
       {std::tuple{"drift prediction gain", gain, kDriftGainRange},
        {"drift prediction run_smoothing", run_smoothing, kRunSmoothingRange},
        {"drift prediction waypoint_sigma", waypoint_sigma, kWaypointSigmaRange}}) {
    if (Status s = CheckRange(name, value, range); !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

DriftPredictor::DriftPredictor(const KinematicModel& model, const Pose& flange_from_camera,
                               DriftPredictionOptions options)
    : model_(model), flange_from_camera_(flange_from_camera), options_(options) {
  const Status status = options_.Validate();
  VILC_CHECK(status.ok(), "invalid drift prediction options: {}", status.message());
  VILC_CHECK(IsValidPose(flange_from_camera_), "flange_from_camera must be a rigid transform");
}

Status DriftPredictor::CheckInput(int run, const std::vector<JointVector>& reference_joints,
                                  const std::vector<CameraDeviation>& deviations,
                                  const std::vector<JointVector>& run_joints) const {
  if (reference_joints.empty() || reference_joints.size() != deviations.size() ||
      run_joints.size() != deviations.size()) {
    return InvalidArgument(
        "drift prediction: {} reference waypoints, {} odometry results and {} run waypoints",
        reference_joints.size(), deviations.size(), run_joints.size());
  }
  if (!state_.empty() && state_.size() != deviations.size()) {
    return InvalidArgument("drift prediction: {} waypoints, earlier runs had {}", deviations.size(),
                           state_.size());
  }
  if (run < 1 || run < last_run_) {
    return InvalidArgument("drift prediction: run {} after run {}", run, last_run_);
  }
  for (size_t i = 0; i < deviations.size(); ++i) {
    for (const JointVector* q : {&reference_joints[i], &run_joints[i]}) {
      if (Status status = model_.CheckJoints(*q); !status.ok()) {
        return InvalidArgument("drift prediction, waypoint {}: {}", i, status.message());
      }
    }
  }
  return Status::Ok();
}

StatusOr<std::vector<CameraDeviation>> DriftPredictor::Predict(
    int run, const std::vector<JointVector>& reference_joints,
    const std::vector<CameraDeviation>& deviations, const std::vector<JointVector>& run_joints) {
  if (Status status = CheckInput(run, reference_joints, deviations, run_joints); !status.ok()) {
    return status;
  }
  if (!options_.enabled()) {
    return deviations;
  }
  if (run == last_run_) {
    state_ = previous_;  // the same run again replaces it
  } else {
    previous_ = state_;
  }
  state_.resize(deviations.size());
  last_run_ = run;
  std::vector<CameraDeviation> predicted = deviations;
  std::vector<Pose> world_from_flange(deviations.size());
  std::vector<Pose> world_from_reference(deviations.size());
  for (size_t i = 0; i < deviations.size(); ++i) {
    world_from_flange[i] = model_.FlangePose(run_joints[i]);
    world_from_reference[i] = model_.FlangePose(reference_joints[i]) * flange_from_camera_;
    const CameraDeviation& seen = deviations[i];
    if (seen.status == DeviationStatus::kFailed ||
        !seen.current_from_reference.linear().allFinite() ||
        !seen.current_from_reference.translation().allFinite()) {
      continue;
    }
    // M49g: the flange_from_camera this run showed.
    const Pose mount = world_from_flange[i].inverse() * world_from_reference[i] *
                       seen.current_from_reference.inverse();
    Waypoint& w = state_[i];
    if (w.run > 0) {
      // M49h: change per run, averaged over runs with weight gamma.
      const Vector6d change = LogSE3(w.mount.inverse() * mount) / static_cast<double>(run - w.run);
      w.rate =
          w.has_rate
              ? Vector6d(options_.run_smoothing * change + (1.0 - options_.run_smoothing) * w.rate)
              : change;
      w.has_rate = true;
    }
    w.mount = mount;
    w.run = run;
  }
  Smooth();
  for (size_t i = 0; i < deviations.size(); ++i) {
    const CameraDeviation& seen = deviations[i];
    if (state_[i].run != run || seen.status == DeviationStatus::kFailed) {
      continue;
    }
    // M49j: the deviation the expected mount would show at the same joints.
    const Pose expected_mount = state_[i].mount * ExpSE3(options_.gain * smoothed_[i]);
    const Pose current_from_reference =
        (world_from_flange[i] * expected_mount).inverse() * world_from_reference[i];
    predicted[i].current_from_reference = current_from_reference;
  }
  return predicted;
}

// M49i: normalised convolution, Q(m r) / Q(m), so that waypoints without a
// rate (never seen twice) neither count as zero drift nor get one of their own
// unless a neighbour has one.
void DriftPredictor::Smooth() {
  const Eigen::Index count = static_cast<Eigen::Index>(state_.size());
  Eigen::MatrixXd masked = Eigen::MatrixXd::Zero(count, 7);
  for (Eigen::Index i = 0; i < count; ++i) {
    const Waypoint& w = state_[static_cast<size_t>(i)];
    if (w.has_rate) {
      masked.block<1, 6>(i, 0) = w.rate.transpose();
      masked(i, 6) = 1.0;
    }
  }
  QFilterOptions filter;
  filter.enabled = true;
  filter.sigma = options_.waypoint_sigma;
  const Eigen::MatrixXd filtered = ApplyQFilter(filter, masked);
  smoothed_.assign(state_.size(), Vector6d::Zero());
  for (Eigen::Index i = 0; i < count; ++i) {
    const double weight = filtered(i, 6);
    if (weight > kMinWeight) {
      smoothed_[static_cast<size_t>(i)] = filtered.block<1, 6>(i, 0).transpose() / weight;
    }
  }
}

}  // namespace vilc
