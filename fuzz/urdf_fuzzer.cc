// The URDF reader (robot/urdf_model.h, urdfdom underneath). A model that
// reads must give a finite flange pose in the middle of its joint ranges.

#include <fmt/format.h>

#include "fuzz/fuzz_input.h"
#include "vilc/robot/urdf_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vilc::fuzz::WriteInput("robot.urdf", data, size);
  vilc::StatusOr<vilc::KinematicModel> model = vilc::LoadUrdfModel(path);
  vilc::fuzz::Note(model.status());
  if (!model.ok()) {
    return 0;
  }
  const vilc::JointVector q = 0.5 * (model->lower_limits() + model->upper_limits());
  if (q.allFinite() && !model->FlangePose(q).matrix().allFinite()) {
    vilc::fuzz::Fail("a URDF that read has a non-finite flange pose", model->name());
  }
  return 0;
}
