#include "vilc/metrics/ate_files.h"

#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/geometry/pose_io.h"
#include "vilc/util/json_check.h"

namespace vilc {

StatusOr<StampedTrajectoryError> ComputeAteOfFiles(const AteFilesRequest& request) {
  if (request.align != "none" && request.align != "se3") {
    return InvalidArgument("--align must be none or se3, got '{}'", request.align);
  }
  if (!(request.max_time_difference >= 0.0)) {
    return InvalidArgument("--max-time-difference must be >= 0");
  }
  StatusOr<std::vector<StampedPose>> reference = ReadTumTrajectory(request.reference);
  if (!reference.ok()) {
    return reference.status();
  }
  StatusOr<std::vector<StampedPose>> estimate = ReadTumTrajectory(request.estimate);
  if (!estimate.ok()) {
    return estimate.status();
  }
  return ComputeStampedTrajectoryError(*reference, *estimate,
                                       request.align == "se3" ? Alignment::kSe3 : Alignment::kNone,
                                       request.max_time_difference);
}

StatusOr<std::string> AteJson(const StampedTrajectoryError& result, const std::string& align) {
  const TrajectoryError& e = result.error;
  nlohmann::json j;
  j["ate_position_m"] = e.ate_position;
  j["ate_rotation_rad"] = e.ate_rotation;
  j["ate_velocity_mps"] = e.ate_velocity;
  j["pairs"] = result.pairs;
  j["rms_position_difference_m"] = e.rms_position_difference;
  j["align"] = align;
  return DumpFinite(j, "the ATE", 2);
}

std::string AteText(const StampedTrajectoryError& result, const std::string& align) {
  const TrajectoryError& e = result.error;
  return fmt::format(
      "pairs {}  ATE position {:.6g} m  rotation {:.6g} rad  velocity {:.6g} m/s  "
      "(plain position RMS {:.6g} m, align {})\n",
      result.pairs, e.ate_position, e.ate_rotation, e.ate_velocity, e.rms_position_difference,
      align);
}

}  // namespace vilc
