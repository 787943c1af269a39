#include "vilc/app/sim_commands.h"

#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vilc/app/cli.h"
#include "vilc/camera/camera_io.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/renderer.h"
#include "vilc/sim/scene.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/util/file_io.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

// Shipped defaults (configs/ of the source tree this binary was built from).
const std::string kConfigDir = std::string(VILC_CONFIG_DIR);

struct RenderArgs {
  std::string scene = kConfigDir + "/scenes/thesis_cell.yaml";
  std::string camera = kConfigDir + "/cameras/photonfocus.yaml";
  std::string rig = kConfigDir + "/rigs/irb120_photonfocus.yaml";
  std::string pose;
  int waypoint = -1;
  double noise = 0.0;
  uint64_t seed = 0;
  std::string out;
  std::string depth;
  bool json = false;
};

int Fail(std::ostream& err, const Status& status, int code = kExitInvalidInput) {
  err << "error: " << status.message() << "\n";
  return code;
}

// world_from_camera from --pose, or the reference view at thesis waypoint N:
// FK(q_N) * flange_from_camera of the rig.
StatusOr<Pose> RenderPose(const RenderArgs& args) {
  if ((args.waypoint >= 0) == !args.pose.empty()) {
    return InvalidArgument("give exactly one of --pose and --waypoint");
  }
  if (!args.pose.empty()) {
    StatusOr<std::vector<double>> v = ParseDoubleList(args.pose, 6);
    if (!v.ok()) {
      return InvalidArgument("--pose: {}", v.status().message());
    }
    return PoseFromVector(Eigen::Map<const Vector6d>(v->data()));
  }
  if (args.waypoint >= kThesisWaypoints) {
    return InvalidArgument("--waypoint {} is not in [0, {}]", args.waypoint, kThesisWaypoints - 1);
  }
  StatusOr<Rig> rig = LoadRig(args.rig);
  if (!rig.ok()) {
    return rig.status();
  }
  StatusOr<ThesisPath> path = MakeThesisPath(rig->robot);
  if (!path.ok()) {
    return path.status();
  }
  return rig->WorldFromCamera(path->joints[args.waypoint]);
}

// PNG encoded in memory, then written atomically.
Status WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> buffer;
  if (!cv::imencode(".png", image, buffer)) {
    return IoError("cannot encode '{}' as PNG", path);
  }
  return WriteFileAtomic(path, std::string(buffer.begin(), buffer.end()));
}

// Metric depth (m, 0 = nothing) as 16-bit millimetres, the TUM RGB-D convention.
cv::Mat DepthMillimetres(const cv::Mat& depth) {
  cv::Mat mm;
  depth.convertTo(mm, CV_16U, 1000.0);
  return mm;
}

int RunRender(const RenderArgs& args, std::ostream& out, std::ostream& err) {
  if (args.out.empty()) {
    return Fail(err, InvalidArgument("--out is required"));
  }
  StatusOr<Pose> pose = RenderPose(args);
  if (!pose.ok()) {
    return Fail(err, pose.status());
  }
  StatusOr<Scene> scene = LoadScene(args.scene);
  StatusOr<CameraModel> camera = ReadCameraModel(args.camera);
  if (!scene.ok() || !camera.ok()) {
    return Fail(err, !scene.ok() ? scene.status() : camera.status());
  }
  StatusOr<std::unique_ptr<Renderer>> renderer = Renderer::Create(*scene, *camera);
  if (!renderer.ok()) {
    return Fail(err, renderer.status());
  }
  SensorOptions sensor;
  sensor.noise_sigma = args.noise;
  sensor.noise_seed = args.seed;
  if (Status status = sensor.Validate(); !status.ok()) {
    return Fail(err, status);
  }
  const RenderResult result = (*renderer)->Render(*pose, sensor);
  for (const std::string& warning : result.warnings) {
    err << "warning: " << warning << "\n";
  }
  if (!result.status.ok()) {
    return Fail(err, result.status, kExitNotSolved);  // no image is written
  }
  if (Status status = WritePng(args.out, result.image); !status.ok()) {
    return Fail(err, status);
  }
  if (!args.depth.empty()) {
    if (Status status = WritePng(args.depth, DepthMillimetres(result.depth)); !status.ok()) {
      return Fail(err, status);
    }
  }
  const Vector6d v = PoseToVector(*pose);
  if (args.json) {
    const nlohmann::ordered_json json = {{"position", {v[0], v[1], v[2]}},
                                         {"rotation_vector", {v[3], v[4], v[5]}},
                                         {"hit_fraction", result.hit_fraction}};
    out << json.dump() << "\n";
  } else {
    out << fmt::format("rendered {}x{} to {} ({:.1f} % of the pixels see the scene)\n",
                       result.image.cols, result.image.rows, args.out, 100.0 * result.hit_fraction);
  }
  return kExitOk;
}

}  // namespace

void RegisterSimCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* sim = app.add_subcommand("sim", "The simulated robot cell");
  sim->require_subcommand(1);
  auto args = std::make_shared<RenderArgs>();
  CLI::App* render = sim->add_subcommand("render", "Render one camera image of the cell");
  render->add_option("--scene", args->scene, "scene YAML")->capture_default_str();
  render->add_option("--camera", args->camera, "camera file (ROS camera_info or OpenCV)")
      ->capture_default_str();
  render->add_option("--rig", args->rig, "rig file for --waypoint")->capture_default_str();
  render->add_option("--pose", args->pose,
                     "world_from_camera tx,ty,tz,rx,ry,rz (m, rotation vector rad)");
  render->add_option("--waypoint", args->waypoint,
                     "reference view at waypoint N (0-22) of the thesis path");
  render->add_option("--noise", args->noise, "Gaussian pixel noise sigma (grey levels)");
  render->add_option("--seed", args->seed, "noise seed");
  render->add_option("--out", args->out, "output PNG")->required();
  render->add_option("--depth", args->depth, "also write depth: 16-bit PNG in mm, 0 = nothing");
  render->add_flag("--json", args->json, "print the pose used as JSON");
  render->callback([args, &out, &err, exit_code] { *exit_code = RunRender(*args, out, err); });
}

}  // namespace vilc
