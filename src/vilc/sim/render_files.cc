#include "vilc/sim/render_files.h"

#include <memory>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/file_io.h"
#include "vilc/util/json_check.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

// Millimetres per metre of the depth PNG.
constexpr double kDepthUnitsPerMetre = 1000.0;

StatusOr<Pose> ThesisWaypointView(const std::string& rig_file, int waypoint) {
  if (waypoint >= kThesisWaypoints) {
    return InvalidArgument("--waypoint {} is not in [0, {}]", waypoint, kThesisWaypoints - 1);
  }
  StatusOr<Rig> rig = LoadRig(rig_file);
  if (!rig.ok()) {
    return rig.status();
  }
  StatusOr<ThesisPath> path = MakeThesisPath(rig->robot);
  if (!path.ok()) {
    return path.status();
  }
  return rig->WorldFromCamera(path->joints[waypoint]);
}

}  // namespace

Status WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> buffer;
  if (!cv::imencode(".png", image, buffer)) {
    return IoError("cannot encode '{}' as PNG", path);
  }
  return WriteFileAtomic(path, std::string(buffer.begin(), buffer.end()));
}

cv::Mat DepthMillimetres(const cv::Mat& depth) {
  cv::Mat mm;
  depth.convertTo(mm, CV_16U, kDepthUnitsPerMetre);
  return mm;
}

StatusOr<Pose> RenderRequestPose(const RenderRequest& request) {
  if ((request.waypoint >= 0) == !request.pose.empty()) {
    return InvalidArgument("give exactly one of --pose and --waypoint");
  }
  if (request.pose.empty()) {
    return ThesisWaypointView(request.rig, request.waypoint);
  }
  StatusOr<std::vector<double>> v = ParseDoubleList(request.pose, 6);
  if (!v.ok()) {
    return InvalidArgument("--pose: {}", v.status().message());
  }
  return PoseFromVector(Eigen::Map<const Vector6d>(v->data()));
}

StatusOr<std::string> RenderedView::ToJson() const {
  const Vector6d v = PoseToVector(world_from_camera);
  const nlohmann::ordered_json json = {{"position", {v[0], v[1], v[2]}},
                                       {"rotation_vector", {v[3], v[4], v[5]}},
                                       {"hit_fraction", result.hit_fraction}};
  return DumpFinite(json, "the rendered view");
}

std::string RenderedView::Summary(const std::string& out) const {
  return fmt::format("rendered {}x{} to {} ({:.1f} % of the pixels see the scene)\n",
                     result.image.cols, result.image.rows, out, 100.0 * result.hit_fraction);
}

StatusOr<RenderedView> RenderRequestedView(const RenderRequest& request) {
  if (request.out.empty()) {
    return InvalidArgument("--out is required");
  }
  StatusOr<Pose> pose = RenderRequestPose(request);
  if (!pose.ok()) {
    return pose.status();
  }
  StatusOr<Scene> scene = LoadScene(request.scene);
  StatusOr<CameraModel> camera = ReadCameraModel(request.camera);
  if (!scene.ok() || !camera.ok()) {
    return !scene.ok() ? scene.status() : camera.status();
  }
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(*scene, *camera);
  if (!renderer.ok()) {
    return renderer.status();
  }
  SensorOptions sensor;
  sensor.noise_sigma = request.noise;
  sensor.noise_seed = request.seed;
  if (Status status = sensor.Validate(); !status.ok()) {
    return status;
  }
  return RenderedView{*pose, (*renderer)->Render(*pose, sensor)};
}

Status WriteRenderedView(const RenderRequest& request, const RenderedView& view) {
  if (Status status = WritePng(request.out, view.result.image); !status.ok()) {
    return status;
  }
  if (request.depth.empty()) {
    return {};
  }
  return WritePng(request.depth, DepthMillimetres(view.result.depth));
}

}  // namespace vilc
