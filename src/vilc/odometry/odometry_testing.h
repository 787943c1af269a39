#pragma once

// Test helpers: the thesis camera and a small deviation.

#include "vilc/camera/camera_model.h"
#include "vilc/geometry/se3.h"
#include "vilc/geometry/so3.h"

namespace vilc::testing {

// The Photonfocus DR1 with the 6 mm lens (configs/cameras/photonfocus.yaml).
inline CameraModel PhotonfocusPinhole() {
  return CameraModel::Pinhole(2048, 1088, 6e-3 / 5.5e-6, 6e-3 / 5.5e-6);
}

// (R, t) = T_Cj_Cgt with s on every translation axis and r on every rotation axis.
inline Pose SimultaneousMotion(double s, double r) {
  return MakePose(ExpSO3(Eigen::Vector3d::Constant(r)), Eigen::Vector3d::Constant(s));
}

inline double TranslationError(const Pose& estimate, const Pose& truth) {
  return (estimate.translation() - truth.translation()).norm();
}

inline double RotationError(const Pose& estimate, const Pose& truth) {
  return RotationAngle(estimate.linear().transpose() * truth.linear());
}

}  // namespace vilc::testing
