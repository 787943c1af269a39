// The TUM trajectory reader (geometry/pose_io.h). A trajectory that reads
// must write and read back: the same times and translations bit for bit,
// the same rotations to rounding.

#include <fmt/format.h>

#include "fuzz/fuzz_input.h"
#include "vilc/geometry/pose_io.h"

namespace {

// 17 digits of a unit quaternion, converted to a matrix and back.
constexpr double kRotationRoundTripTolerance = 1e-12;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vilc::fuzz::WriteInput("poses.tum", data, size);
  vilc::StatusOr<std::vector<vilc::StampedPose>> poses = vilc::ReadTumTrajectory(path);
  vilc::fuzz::Note(poses.status());
  if (!poses.ok()) {
    return 0;
  }
  const std::string text = vilc::FormatTumTrajectory(*poses);
  vilc::StatusOr<std::vector<vilc::StampedPose>> back = vilc::ParseTumTrajectory(text);
  if (!back.ok()) {
    vilc::fuzz::Fail("a trajectory that read does not read back", back.status().message());
  }
  if (back->size() != poses->size()) {
    vilc::fuzz::Fail("a trajectory read back has another length", text);
  }
  for (size_t i = 0; i < poses->size(); ++i) {
    const vilc::StampedPose& a = (*poses)[i];
    const vilc::StampedPose& b = (*back)[i];
    if (a.time != b.time || a.pose.translation() != b.pose.translation() ||
        !a.pose.linear().isApprox(b.pose.linear(), kRotationRoundTripTolerance)) {
      vilc::fuzz::Fail("a pose read back differs", fmt::format("line {}", i + 1));
    }
  }
  return 0;
}
