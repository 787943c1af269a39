#pragma once

// The robot/camera rig: which kinematic model, and where the camera sits on
// the flange (`flange_from_camera`, the hand-eye transform T_F_C). A rig file:
//
//   robot: irb120                 # built-in name, or a URDF path (relative to this file)
//   base_link: base_link          # URDF only, optional (default: root link)
//   tip_link: tool0               # URDF only, optional (default: the only leaf link)
//   flange_from_camera:           # inline transform (see geometry/pose_yaml.h) ...
//     translation: [0.0, 0.0, 0.05]
//     rotation_vector: [0.0, 0.0, 0.0]
//   # hand_eye: hand_eye.yaml     # ... or the file `vilc calibrate hand-eye` writes
//   camera: ../cameras/photonfocus.yaml   # optional camera file
//
// Camera pose at joints q: world_from_camera = FK(q) * flange_from_camera.

#include <optional>
#include <string>

#include "vilc/robot/kinematic_model.h"

namespace vilc {

// "irb120" (built-in) or the path of a URDF file.
StatusOr<KinematicModel> LoadRobotModel(const std::string& robot, const std::string& base_link = "",
                                        const std::string& tip_link = "");

// An eye-in-hand camera sits on the tool: at most this far from the flange.
inline constexpr double kMaxFlangeToCamera = 5.0;  // m

struct Rig {
  KinematicModel robot;
  Pose flange_from_camera = Pose::Identity();
  std::string camera_file;  // resolved against the rig file's directory; empty if not given

  Pose WorldFromCamera(const JointVector& q) const {
    return robot.FlangePose(q) * flange_from_camera;
  }
};

StatusOr<Rig> LoadRig(const std::string& path);

}  // namespace vilc
