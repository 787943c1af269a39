#include "vilc/experiment/run_metrics.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>

#include "vilc/geometry/pose_io.h"
#include "vilc/metrics/trajectory_metrics.h"
#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/json_check.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::vector<Pose> Poses(const std::vector<StampedPose>& stamped) {
  std::vector<Pose> poses;
  poses.reserve(stamped.size());
  for (const StampedPose& p : stamped) {
    poses.push_back(p.pose);
  }
  return poses;
}

}  // namespace

Json AteJson(double position, double rotation) {
  return {{"position_m", position}, {"rotation_rad", rotation}};
}

StatusOr<std::vector<Pose>> ReadTruePoses(const Session& session, int run, size_t waypoints) {
  const std::string path = session.RunDir(run) + "/truth/camera_poses.tum";
  if (!fs::exists(path)) {
    return std::vector<Pose>{};
  }
  StatusOr<std::vector<StampedPose>> stamped = ReadTumTrajectory(path);
  if (!stamped.ok()) {
    return stamped.status();
  }
  if (stamped->size() != waypoints) {
    return InvalidArgument("{} has {} poses, the task {} waypoints", path, stamped->size(),
                           waypoints);
  }
  return Poses(*stamped);
}

std::vector<double> Accelerations(const std::vector<Pose>& poses,
                                  const std::vector<double>& times) {
  StatusOr<std::vector<double>> a = FiniteDifferenceAccelerations(poses, times);
  return a.ok() ? *a : std::vector<double>(poses.size(), 0.0);
}

double HighAccelerationThreshold(std::vector<double> a) {
  if (a.empty()) {
    return 0.0;
  }
  std::sort(a.rbegin(), a.rend());
  return a[std::min<size_t>(kHighAccelerationWaypoints, a.size()) - 1];
}

std::pair<double, double> MeanAndStd(const std::vector<double>& values) {
  if (values.empty()) {
    return {0.0, 0.0};
  }
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
  double sq = 0.0;
  for (double v : values) {
    sq += (v - mean) * (v - mean);
  }
  return {mean, values.size() > 1 ? std::sqrt(sq / (values.size() - 1)) : 0.0};
}

Status WriteJson(const std::string& path, const Json& json, int indent) {
  // JSON writes NaN as null: a result that is not a number is an error.
  StatusOr<std::string> text = DumpFinite(json, path, indent);
  if (!text.ok()) {
    return text.status();
  }
  return WriteFileAtomic(path, *text + "\n");
}

StatusOr<Json> ReadJson(const std::string& path) {
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  try {
    return Json::parse(*text);
  } catch (const nlohmann::json::exception& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line L, ...".
    const std::string what = e.what();
    const size_t id_end = what.find("] ");
    return ParseError("{}: not valid JSON: {}", path,
                      id_end == std::string::npos ? what : what.substr(id_end + 2));
  }
}

}  // namespace vilc
