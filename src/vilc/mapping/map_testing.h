#pragma once

// Cameras shared by the map's tests, the map command's tests and the map
// benchmark.

#include <string>

#include "vilc/camera/camera_io.h"
#include "vilc/camera/camera_model.h"

namespace vilc::testing {

// `camera` with 1/scale of its pixels over the same field of view: the
// focal lengths divided by scale, pixel centres kept (the centre of the
// top-left pixel stays at (0, 0), so c' = (c + 1/2) / scale - 1/2).
inline CameraModel ScaledCamera(CameraModel camera, double scale) {
  camera.width = static_cast<int>(camera.width / scale);
  camera.height = static_cast<int>(camera.height / scale);
  camera.fx /= scale;
  camera.fy /= scale;
  camera.cx = (camera.cx + 0.5) / scale - 0.5;
  camera.cy = (camera.cy + 0.5) / scale - 0.5;
  return camera;
}

// The Photonfocus camera of configs/cameras/photonfocus.yaml (2048x1088)
// scaled to 640x340: small enough to render the thesis cell fast in tests.
inline CameraModel SmallPhotonfocusCamera(const std::string& source_dir) {
  return ScaledCamera(ReadCameraModel(source_dir + "/configs/cameras/photonfocus.yaml").value(),
                      3.2);
}

}  // namespace vilc::testing
