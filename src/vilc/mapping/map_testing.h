#pragma once

// Cameras shared by the map's tests, the map command's tests and the map
// benchmark, and a small hand-made map.

#include <string>

#include <opencv2/core.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/camera/camera_model.h"
#include "vilc/geometry/se3.h"
#include "vilc/mapping/feature_map.h"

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

// Two 64x48 images of three keypoints each, one track per keypoint pair
// (two triangulated, one not; one outlier observation).
inline FeatureMap SmallMap() {
  FeatureMap map;
  map.camera = CameraModel::Pinhole(64, 48, 50.0, 50.0);
  map.method = TriangulationMethod::kThesis;
  cv::RNG rng(3);
  for (int i = 0; i < 2; ++i) {
    ReferenceImage image;
    image.name = "im" + std::to_string(i);
    image.world_from_camera =
        PoseFromPositionRotationVector({0.1 * i, 0.0, 0.02}, {0.0, 0.05 * i, 0.01});
    image.usable = true;
    for (int k = 0; k < 3; ++k) {
      Keypoint kp;
      kp.pixel = {10.25 + k, 20.5 - i};
      kp.size = 2.5 + k;
      kp.orientation = 0.3 * k;
      kp.response = 0.01 * (k + 1);
      kp.octave = 256 * k;
      image.features.keypoints.push_back(kp);
      image.track.push_back(k);
      image.depth.push_back(k == 2 ? kNoDepth : 1.5f + k);
    }
    image.features.descriptors = cv::Mat(3, kSiftDescriptorSize, CV_32FC1);
    rng.fill(image.features.descriptors, cv::RNG::UNIFORM, 0.0, 100.0);
    map.images.push_back(image);
  }
  for (int k = 0; k < 3; ++k) {
    Track t;
    t.observations = {{0, k}, {1, k}};
    t.inlier = {true, k != 1};
    t.triangulated = k != 2;
    t.point_in_world = {0.1 * k, -0.2, 1.5 + k};
    t.mean_reprojection_px = 0.25 * k;
    t.color = {static_cast<uint8_t>(10 * k), 20, 30};
    map.tracks.push_back(t);
  }
  return map;
}

}  // namespace vilc::testing
