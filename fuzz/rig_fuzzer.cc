// The rig reader (robot/rig.h). The rig file is the input; next to it lie
// the files a rig may name: robot.urdf (the shipped IRB 120) and
// hand_eye.yaml. A rig that reads must give a finite camera pose at q = 0.

#include <fmt/format.h>

#include "fuzz/fuzz_input.h"
#include "vilc/robot/rig.h"
#include "vilc/util/file_io.h"

namespace {

constexpr const char* kHandEye =
    "flange_from_camera:\n"
    "  translation: [0.0, -0.06, 0.05]\n"
    "  rotation_vector: [0.0, 0.0, -1.5707963267948966]\n";

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  vilc::StatusOr<std::string> urdf =
      vilc::ReadTextFile(std::string(VILC_SOURCE_DIR) + "/configs/robots/irb120.urdf");
  if (!urdf.ok()) {
    vilc::fuzz::Fail("no URDF to put next to the rig", urdf.status().message());
  }
  vilc::fuzz::WriteScratchFile("robot.urdf", *urdf);
  vilc::fuzz::WriteScratchFile("hand_eye.yaml", kHandEye);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (vilc::fuzz::NamesSystemFiles(vilc::fuzz::AsText(data, size))) {
    return 0;
  }
  const std::string path = vilc::fuzz::WriteInput("rig.yaml", data, size);
  vilc::StatusOr<vilc::Rig> rig = vilc::LoadRig(path);
  vilc::fuzz::Note(rig.status());
  if (!rig.ok()) {
    return 0;
  }
  const vilc::JointVector q = vilc::JointVector::Zero(rig->robot.num_joints());
  if (!rig->WorldFromCamera(q).matrix().allFinite()) {
    vilc::fuzz::Fail("a rig that read has a non-finite camera pose", rig->robot.name());
  }
  return 0;
}
