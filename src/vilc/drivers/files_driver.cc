#include "vilc/drivers/files_driver.h"

#include <filesystem>

#include "vilc/session/session.h"

namespace vilc {

namespace fs = std::filesystem;

StatusOr<std::optional<RobotMotion>> FilesRobotDriver::Execute(const RunPlan& plan) {
  if (plan.commanded.empty()) {
    return InvalidArgument("run {}: the command has no waypoints", plan.run);
  }
  if (!fs::exists(plan.run_dir + "/joints.csv")) {
    return std::optional<RobotMotion>();
  }
  const int joints = static_cast<int>(plan.commanded.front().size());
  StatusOr<RunRecord> record =
      ReadRunMotion(plan.run_dir, static_cast<int>(plan.commanded.size()), joints);
  if (!record.ok()) {
    return record.status();
  }
  return std::optional<RobotMotion>(
      RobotMotion{std::move(record->joints), std::move(record->true_camera_poses)});
}

StatusOr<std::optional<std::vector<cv::Mat>>> FilesCameraDriver::Collect(
    const RunPlan& plan, const RobotMotion& /*motion*/) {
  if (!fs::exists(plan.run_dir + "/images")) {
    return std::optional<std::vector<cv::Mat>>();
  }
  StatusOr<std::vector<cv::Mat>> images =
      ReadRunImages(plan.run_dir, static_cast<int>(plan.commanded.size()));
  if (!images.ok()) {
    return images.status();
  }
  return std::optional<std::vector<cv::Mat>>(std::move(images).value());
}

}  // namespace vilc
