#include "vilc/geometry/pose_io.h"

#include <array>
#include <cmath>
#include <limits>
#include <string_view>

#include <fmt/format.h>

#include "vilc/geometry/so3.h"
#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The checks of one pose beyond its syntax; `previous_time` is that of the
// pose before it, or -infinity for the first.
Status CheckTumPose(const StampedPose& p, double previous_time) {
  if (!(p.time >= 0.0 && p.time <= kMaxTumTime)) {
    return ParseError("time {} s is outside the accepted range [0, {}] s", p.time, kMaxTumTime);
  }
  if (p.time <= previous_time) {
    return ParseError("time {} s is not after the previous pose's ({} s)", p.time, previous_time);
  }
  const double distance = p.pose.translation().stableNorm();  // no overflow at 1e308
  if (!(distance <= kMaxTumPosition)) {
    return ParseError("position ({}, {}, {}) is {:.6g} m from the origin, beyond the accepted {} m",
                      p.pose.translation().x(), p.pose.translation().y(), p.pose.translation().z(),
                      distance, kMaxTumPosition);
  }
  if (!p.pose.linear().allFinite()) {
    return ParseError("rotation is not finite");
  }
  return Status::Ok();
}

StatusOr<StampedPose> ParseTumLine(std::string_view line, int line_number) {
  const std::vector<std::string_view> tokens = SplitWhitespace(line);
  if (tokens.size() != 8) {
    return ParseError("line {}: expected 8 values 't tx ty tz qx qy qz qw', found {}", line_number,
                      tokens.size());
  }
  std::array<double, 8> v{};
  for (size_t k = 0; k < tokens.size(); ++k) {
    StatusOr<double> value = ParseDouble(tokens[k]);
    if (!value.ok()) {
      return ParseError("line {}: value {}: {}", line_number, k + 1, value.status().message());
    }
    v[k] = *value;
  }
  const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
  if (std::abs(q.norm() - 1.0) > kTumQuaternionNormTolerance) {
    return ParseError("line {}: quaternion norm {:.6g} is not 1", line_number, q.norm());
  }
  return StampedPose{v[0], MakePose(MatrixFromQuaternion(q), Eigen::Vector3d(v[1], v[2], v[3]))};
}

}  // namespace

StatusOr<std::vector<StampedPose>> ParseTumTrajectory(const std::string& text) {
  std::vector<StampedPose> poses;
  int line_number = 0;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      end = text.size();
    }
    ++line_number;
    const std::string_view line = Trim(std::string_view(text).substr(start, end - start));
    start = end + 1;
    if (line.empty() || line.front() == '#') {
      continue;
    }
    StatusOr<StampedPose> pose = ParseTumLine(line, line_number);
    if (!pose.ok()) {
      return pose.status();
    }
    const double previous = poses.empty() ? -kInfinity : poses.back().time;
    if (Status s = CheckTumPose(*pose, previous); !s.ok()) {
      return ParseError("line {}: {}", line_number, s.message());
    }
    poses.push_back(*pose);
  }
  return poses;
}

StatusOr<std::vector<StampedPose>> ReadTumTrajectory(const std::string& path) {
  StatusOr<std::string> text = ReadBoundedTextFile(path, kMaxTumFileBytes);
  if (!text.ok()) {
    return text.status();
  }
  StatusOr<std::vector<StampedPose>> poses = ParseTumTrajectory(*text);
  if (!poses.ok()) {
    return ParseError("{}: {}", path, poses.status().message());
  }
  return poses;
}

std::string FormatTumTrajectory(const std::vector<StampedPose>& poses) {
  std::string out = "# timestamp tx ty tz qx qy qz qw\n";
  for (const StampedPose& p : poses) {
    const Eigen::Quaterniond q = QuaternionFromMatrix(p.pose.linear());
    const Eigen::Vector3d& t = p.pose.translation();
    out += fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", p.time,
                       t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  }
  return out;
}

Status WriteTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses) {
  for (size_t i = 0; i < poses.size(); ++i) {
    const double previous = i == 0 ? -kInfinity : poses[i - 1].time;
    if (Status s = CheckTumPose(poses[i], previous); !s.ok()) {
      return InvalidArgument("{}: pose {}: {}", path, i, s.message());
    }
  }
  return WriteFileAtomic(path, FormatTumTrajectory(poses));
}

}  // namespace vilc
