#pragma once

// One image of the simulated cell rendered to files (`vilc sim render`):
// the camera pose from the command line or from a waypoint of the thesis
// path, the image as PNG and optionally its metric depth as a 16-bit PNG in
// millimetres (the TUM RGB-D convention, 0 = nothing).

#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "vilc/geometry/se3.h"
#include "vilc/sim/renderer.h"
#include "vilc/util/status.h"

namespace vilc {

// PNG encoded in memory, then written atomically.
Status WritePng(const std::string& path, const cv::Mat& image);

// Metric depth (CV_32FC1, m, 0 = nothing) as CV_16U millimetres.
cv::Mat DepthMillimetres(const cv::Mat& depth);

struct RenderRequest {
  std::string scene;   // scene YAML
  std::string camera;  // camera file
  std::string rig;     // rig file, for `waypoint`
  // Exactly one of: world_from_camera "tx,ty,tz,rx,ry,rz" (m, rotation
  // vector rad), or the reference view at thesis waypoint N: FK(q_N) *
  // flange_from_camera of the rig.
  std::string pose;
  int waypoint = -1;
  double noise = 0.0;  // Gaussian pixel noise sigma, grey levels
  uint64_t seed = 0;   // of the noise
  std::string out;     // PNG to write
  std::string depth;   // depth PNG to write, when not empty
};

StatusOr<Pose> RenderRequestPose(const RenderRequest& request);

struct RenderedView {
  Pose world_from_camera = Pose::Identity();
  RenderResult result;  // its status says whether an image was rendered

  // {"position", "rotation_vector", "hit_fraction"}, one line; an error
  // naming the field when a figure is not a finite number.
  StatusOr<std::string> ToJson() const;
  // "rendered WxH to OUT (P % of the pixels see the scene)".
  std::string Summary(const std::string& out) const;
};

// Loads the scene and the camera and renders the requested view. A status
// for invalid requests and inputs; a failed render is result.status.
StatusOr<RenderedView> RenderRequestedView(const RenderRequest& request);

// Writes the image to request.out and the depth to request.depth when set.
Status WriteRenderedView(const RenderRequest& request, const RenderedView& view);

}  // namespace vilc
