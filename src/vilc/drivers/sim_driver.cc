#include "vilc/drivers/sim_driver.h"

#include <utility>

#include <fmt/format.h>

namespace vilc {

StatusOr<std::shared_ptr<SimulatedStage>> SimulatedStage::Create(const Scenario& scenario) {
  StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(scenario);
  if (!cell.ok()) {
    return cell.status();
  }
  return std::shared_ptr<SimulatedStage>(new SimulatedStage(std::move(cell).value()));
}

StatusOr<SimulatedRun> SimulatedStage::Execute(const std::vector<JointVector>& commanded, int run,
                                               bool images) {
  RunRequest request;
  request.images = images;
  StatusOr<SimulatedRun> executed = cell_->Execute(commanded, run, request);
  if (!executed.ok()) {
    return executed.status();
  }
  images_ = std::move(executed->images);
  images_run_ = run;
  executed->images.clear();
  return executed;
}

std::vector<cv::Mat> SimulatedStage::TakeImages(int run) {
  if (run != images_run_) {
    return {};
  }
  images_run_ = -1;
  return std::move(images_);
}

cv::Mat SimulatedStage::View(int waypoint) const {
  if (images_run_ < 0 || waypoint < 0 || static_cast<size_t>(waypoint) >= images_.size()) {
    return {};
  }
  return images_[static_cast<size_t>(waypoint)];
}

RobotMotion MotionOf(const SimulatedRun& run) {
  RobotMotion motion;
  for (const SimulatedWaypoint& w : run.waypoints) {
    motion.measured.joints.push_back(w.measured_joints);
    motion.measured.times.push_back(w.time);
    motion.true_camera_poses.push_back({w.time, w.world_from_camera});
  }
  return motion;
}

StatusOr<std::optional<RobotMotion>> SimRobotDriver::Execute(const RunPlan& plan) {
  StatusOr<SimulatedRun> executed = stage_->Execute(
      plan.commanded, plan.run, stage_->camera_attached || static_cast<bool>(view_sink_));
  if (!executed.ok()) {
    return executed.status();
  }
  for (int w = 0; w < static_cast<int>(executed->waypoints.size()); ++w) {
    if (view_sink_) {
      view_sink_(w, stage_->View(w));
    }
    if (Status s = NotifyWaypointReached(w); !s.ok()) {
      return Status(s.code(), fmt::format("run {}: waypoint {}: {}", plan.run, w, s.message()));
    }
  }
  return std::optional<RobotMotion>(MotionOf(*executed));
}

SimCameraDriver::SimCameraDriver(std::shared_ptr<SimulatedStage> stage) : stage_(std::move(stage)) {
  stage_->camera_attached = true;
}

StatusOr<std::optional<std::vector<cv::Mat>>> SimCameraDriver::Collect(
    const RunPlan& plan, const RobotMotion& /*motion*/) {
  std::vector<cv::Mat> images = stage_->TakeImages(plan.run);
  if (images.empty()) {
    // Another robot driver ran the command: the same run of the
    // deterministic cell gives the images its camera takes.
    StatusOr<SimulatedRun> executed = stage_->Execute(plan.commanded, plan.run, true);
    if (!executed.ok()) {
      return executed.status();
    }
    images = stage_->TakeImages(plan.run);
    truth_run_ = plan.run;
    truth_ = MotionOf(*executed).true_camera_poses;
  }
  if (images.size() != plan.commanded.size()) {
    return InvalidArgument(
        "the simulated camera took {} images of run {}, the command has {} "
        "waypoints",
        images.size(), plan.run, plan.commanded.size());
  }
  return std::optional<std::vector<cv::Mat>>(std::move(images));
}

std::vector<StampedPose> SimCameraDriver::TrueCameraPoses(int run) const {
  return run == truth_run_ ? truth_ : std::vector<StampedPose>{};
}

}  // namespace vilc
