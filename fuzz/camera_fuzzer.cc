// The camera file reader (camera/camera_io.h): ROS camera_info YAML, OpenCV
// FileStorage YAML and XML, told apart by their first bytes. A camera that
// reads must write as a ROS file and read back the same.

#include <algorithm>

#include "fuzz/fuzz_input.h"
#include "vilc/camera/camera_io.h"

namespace {

// yaml-cpp writes a name with bytes that are not printable ASCII (invalid
// UTF-8, control characters) in a form that reads back as another name; the
// name is a label, so such a name is not compared.
bool SameName(const std::string& a, const std::string& b) {
  const auto printable = [](const std::string& s) {
    return std::all_of(s.begin(), s.end(), [](char c) { return c >= ' ' && c <= '~'; });
  };
  return !printable(a) || a == b;
}

bool SameCamera(const vilc::CameraModel& a, const vilc::CameraModel& b) {
  return a.width == b.width && a.height == b.height && a.Intrinsics() == b.Intrinsics();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vilc::fuzz::WriteInput("camera.yaml", data, size);
  vilc::StatusOr<vilc::CameraInfo> info = vilc::ReadCameraInfo(path);
  vilc::fuzz::Note(info.status());
  if (!info.ok()) {
    return 0;
  }
  const std::string text = vilc::FormatRosCameraInfo(*info);
  vilc::StatusOr<vilc::CameraInfo> back = vilc::ParseRosCameraInfo(text, "written");
  if (!back.ok()) {
    vilc::fuzz::Fail("a camera that read does not read back", back.status().message());
  }
  if (!SameCamera(info->camera, back->camera) || info->rectification != back->rectification ||
      info->projection != back->projection || !SameName(info->camera_name, back->camera_name)) {
    vilc::fuzz::Fail("a camera read back differs", text);
  }
  return 0;
}
