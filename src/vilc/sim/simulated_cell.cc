#include "vilc/sim/simulated_cell.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "vilc/camera/camera_io.h"
#include "vilc/robot/irb120.h"
#include "vilc/sim/random.h"
#include "vilc/sim/thesis_trajectory.h"

namespace vilc {
namespace {

// Image motion per blur sub-frame when the count is automatic, pixels.
constexpr double kBlurStepPixels = 0.5;
constexpr int kMaxAutoBlurSamples = 32;
// Bounds of a run's gain factor.
constexpr double kMinGain = 0.25;
constexpr double kMaxGain = 4.0;

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// The median of the positive depths (0 if there are none).
double MedianDepth(const cv::Mat& depth) {
  std::vector<float> values;
  values.reserve(depth.total());
  for (int v = 0; v < depth.rows; v += 4) {
    const float* row = depth.ptr<float>(v);
    for (int u = 0; u < depth.cols; u += 4) {
      if (row[u] > 0.0F) {
        values.push_back(row[u]);
      }
    }
  }
  if (values.empty()) {
    return 0.0;
  }
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

Status CheckCommanded(const KinematicModel& robot, const std::vector<JointVector>& commanded) {
  if (commanded.size() < 2) {
    return InvalidArgument("need at least 2 commanded waypoints, got {}", commanded.size());
  }
  for (size_t i = 0; i < commanded.size(); ++i) {
    if (Status s = robot.CheckJoints(commanded[i]); !s.ok()) {
      return InvalidArgument("commanded waypoint {}: {}", i, s.message());
    }
    if (Status s = robot.CheckLimits(commanded[i]); !s.ok()) {
      return InvalidArgument("commanded waypoint {}: {} (the controller refuses it)", i,
                             s.message());
    }
  }
  return Status::Ok();
}

}  // namespace

uint64_t ImageNoiseSeed(uint64_t scenario_seed, int run, int waypoint) {
  return SplitMix64(SplitMix64(SplitMix64(scenario_seed) ^ static_cast<uint64_t>(run)) ^
                    static_cast<uint64_t>(waypoint));
}

StatusOr<std::unique_ptr<SimulatedCell>> SimulatedCell::Create(const Scenario& scenario,
                                                               bool render,
                                                               const RendererOptions& options) {
  if (Status s = scenario.Validate(); !s.ok()) {
    return s;
  }
  if (Status s = options.Validate(); !s.ok()) {
    return s;
  }
  std::unique_ptr<SimulatedCell> cell(new SimulatedCell());
  cell->scenario_ = scenario;
  StatusOr<Scene> scene = LoadScene(scenario.scene_file);
  StatusOr<CameraModel> camera = ReadCameraModel(scenario.camera_file);
  StatusOr<Rig> rig = LoadRig(scenario.rig_file);
  for (const Status& s : {scene.status(), camera.status(), rig.status()}) {
    if (!s.ok()) {
      return s;
    }
  }
  if (rig->robot.name() != Irb120Model().name()) {
    return InvalidArgument(
        "rig '{}': the simulator's robot truth is built on the DH table of the IRB 120, but the "
        "rig's robot is '{}'",
        scenario.rig_file, rig->robot.name());
  }
  cell->scene_ = std::move(scene).value();
  cell->camera_ = *camera;
  cell->rig_.emplace(std::move(rig).value());
  for (const int run : {0, 1}) {
    StatusOr<RobotTruth> truth =
        RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(), cell->rig_->flange_from_camera,
                           scenario.TruthFor(run));
    if (!truth.ok()) {
      return Status(
          truth.status().code(),
          fmt::format("{} truth: {}", run == 0 ? "reference" : "runs", truth.status().message()));
    }
    (run == 0 ? cell->reference_truth_ : cell->runs_truth_).emplace(std::move(truth).value());
  }
  for (const SceneChange& change : scenario.scene_changes) {
    const auto& objects = cell->scene_.objects;
    const auto found = std::find_if(objects.begin(), objects.end(),
                                    [&](const SceneObject& o) { return o.name == change.object; });
    if (found == objects.end()) {
      return InvalidArgument("scene_changes: scene '{}' has no object '{}'", cell->scene_.name,
                             change.object);
    }
    cell->moves_.push_back(MoveAboutOrigin(*found, change.translation, change.rotation_vector));
  }
  StatusOr<ThesisPath> path = MakeThesisPath(cell->rig_->robot);
  if (!path.ok()) {
    return path.status();
  }
  cell->nominal_ = path->joints;
  cell->render_ = render;
  cell->renderer_options_ = options;
  return cell;
}

StatusOr<const Renderer*> SimulatedCell::GetRenderer() const {
  if (!render_) {
    return Status(StatusCode::kFailedPrecondition,
                  "this simulated cell was created without a renderer");
  }
  const std::lock_guard<std::mutex> lock(renderer_mutex_);
  if (renderer_ == nullptr) {
    StatusOr<std::unique_ptr<Renderer>> renderer =
        Renderer::Create(scene_, camera_, renderer_options_);
    if (!renderer.ok()) {
      return renderer.status();
    }
    renderer_ = std::move(renderer).value();
  }
  return static_cast<const Renderer*>(renderer_.get());
}

std::vector<Pose> SimulatedCell::NominalCameraPoses() const {
  std::vector<Pose> poses;
  for (const JointVector& q : nominal_) {
    poses.push_back(rig_->WorldFromCamera(q));
  }
  return poses;
}

StatusOr<JointTrajectory> SimulatedCell::Plan(const std::vector<JointVector>& commanded) const {
  if (Status s = CheckCommanded(rig_->robot, commanded); !s.ok()) {
    return s;
  }
  return TimeParameterize(commanded, rig_->robot.max_velocities(),
                          Irb120NominalAccelerationLimits(), scenario_.timing);
}

double SimulatedCell::GainFor(int run) const {
  if (run == 0 || scenario_.sensor.gain_sigma == 0.0) {
    return 1.0;
  }
  DeterministicRandom random(SplitMix64(scenario_.seed ^ 0x6A09E667F3BCC909ULL) +
                             static_cast<uint64_t>(run));
  return std::clamp(1.0 + scenario_.sensor.gain_sigma * random.Normal(), kMinGain, kMaxGain);
}

// Sub-frames for the blur: the largest image motion over the exposure of the
// image corners and centre at the median scene depth, in kBlurStepPixels steps.
int SimulatedCell::BlurSamples(const Pose& start, const Pose& end, const cv::Mat& depth) const {
  if (scenario_.sensor.blur_samples > 0) {
    return scenario_.sensor.blur_samples;
  }
  const double z = MedianDepth(depth);
  if (z <= 0.0) {
    return 1;
  }
  double motion = 0.0;
  const Pose end_from_start = end.inverse() * start;
  const double w = camera_.width - 1.0;
  const double h = camera_.height - 1.0;
  for (const Eigen::Vector2d& pixel :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(w, 0), Eigen::Vector2d(0, h), Eigen::Vector2d(w, h),
        Eigen::Vector2d(w / 2, h / 2)}) {
    const StatusOr<Eigen::Vector3d> ray = camera_.Unproject(pixel);
    if (!ray.ok()) {
      continue;
    }
    const Eigen::Vector3d point = end_from_start * (z * *ray);
    const std::optional<Eigen::Vector2d> moved = camera_.Project(point);
    if (moved.has_value()) {
      motion = std::max(motion, (*moved - pixel).norm());
    }
  }
  return std::clamp(static_cast<int>(std::ceil(motion / kBlurStepPixels)), 1, kMaxAutoBlurSamples);
}

// The image of waypoint `index`: a render at the trigger instant (which also
// gives the depth), or the mean of `samples` noise-free renders spread over
// the exposure, then the run's gain and the pixel noise (renderer.h).
Status SimulatedCell::RenderWaypoint(const Renderer& renderer, const JointTrajectory& trajectory,
                                     int run, int index, const RunRequest& request,
                                     SimulatedRun* out) const {
  const RobotTruth& robot = truth(run);
  const SimulatedWaypoint& waypoint = out->waypoints[index];
  const std::vector<ObjectMove> no_moves;
  const std::vector<ObjectMove>& moves = run == 0 ? no_moves : moves_;
  SensorOptions clean;
  clean.monochrome = true;
  RenderResult centre = renderer.Render(waypoint.world_from_camera, clean, moves);
  if (!centre.status.ok()) {
    return Status(centre.status.code(),
                  fmt::format("waypoint {}: {}", index, centre.status.message()));
  }
  for (const std::string& warning : centre.warnings) {
    out->warnings.push_back(fmt::format("waypoint {}: {}", index, warning));
  }
  const double exposure = scenario_.sensor.exposure_time;
  int samples = 1;
  cv::Mat accumulated;
  centre.image.convertTo(accumulated, CV_32F);
  if (exposure > 0.0) {
    const double t0 = waypoint.time - 0.5 * exposure;
    samples = BlurSamples(robot.CameraPoseAt(trajectory, t0, run),
                          robot.CameraPoseAt(trajectory, t0 + exposure, run), centre.depth);
  }
  if (samples > 1) {
    accumulated.setTo(0.0F);
    for (int k = 0; k < samples; ++k) {
      const double t = waypoint.time + exposure * ((k + 0.5) / samples - 0.5);
      const RenderResult sub =
          renderer.Render(robot.CameraPoseAt(trajectory, t, run), clean, moves);
      if (!sub.status.ok()) {
        return Status(sub.status.code(), fmt::format("waypoint {} (exposure sample {}): {}", index,
                                                     k, sub.status.message()));
      }
      cv::accumulate(sub.image, accumulated);
    }
    accumulated /= static_cast<double>(samples);
  }
  SensorOptions sensor;
  sensor.gain = out->gain;
  sensor.noise_sigma = scenario_.sensor.noise_sigma;
  sensor.noise_seed = ImageNoiseSeed(scenario_.seed, run, index);
  out->images[index] = ApplySensor(accumulated, sensor);
  out->blur_samples[index] = samples;
  if (request.truth_depth) {
    out->depths[index] = centre.depth;
  }
  return Status::Ok();
}

StatusOr<SimulatedRun> SimulatedCell::Execute(const std::vector<JointVector>& commanded, int run,
                                              const RunRequest& request) const {
  if (run < 0) {
    return InvalidArgument("run must be >= 0 (0 = the reference run), got {}", run);
  }
  StatusOr<JointTrajectory> trajectory = Plan(commanded);
  if (!trajectory.ok()) {
    return trajectory.status();
  }
  const StatusOr<const Renderer*> renderer =
      request.images ? GetRenderer() : StatusOr<const Renderer*>(nullptr);
  if (!renderer.ok()) {
    return renderer.status();
  }
  SimulatedRun out;
  out.run = run;
  out.duration = trajectory->duration();
  out.waypoints = truth(run).Execute(*trajectory, run);
  out.gain = GainFor(run);
  const size_t n = out.waypoints.size();
  out.blur_samples.assign(n, 1);
  if (!request.images) {
    return out;
  }
  out.images.resize(n);
  if (request.truth_depth) {
    out.depths.resize(n);
  }
  for (size_t i = 0; i < n; ++i) {
    if (Status s = RenderWaypoint(**renderer, *trajectory, run, static_cast<int>(i), request, &out);
        !s.ok()) {
      return s;
    }
  }
  return out;
}

namespace {

std::vector<Pose> CameraPoses(const SimulatedRun& run) {
  std::vector<Pose> poses;
  for (const SimulatedWaypoint& w : run.waypoints) {
    poses.push_back(w.world_from_camera);
  }
  return poses;
}

}  // namespace

StatusOr<ScenarioErrors> MeasureScenarioErrors(const SimulatedCell& cell, int runs) {
  if (runs < 1) {
    return InvalidArgument("need at least 1 run, got {}", runs);
  }
  const RunRequest kinematic_only{.images = false, .truth_depth = false};
  std::vector<std::vector<Pose>> poses;
  for (int run = 0; run <= runs; ++run) {
    StatusOr<SimulatedRun> executed = cell.Execute(cell.nominal_waypoints(), run, kinematic_only);
    if (!executed.ok()) {
      return executed.status();
    }
    poses.push_back(CameraPoses(*executed));
  }
  ScenarioErrors errors;
  StatusOr<TrajectoryError> initial = ComputeTrajectoryError(poses[0], poses[1]);
  if (!initial.ok()) {
    return initial.status();
  }
  errors.initial = *initial;
  for (int run = 1; run <= runs; ++run) {
    StatusOr<TrajectoryError> drift = ComputeTrajectoryError(poses[1], poses[run]);
    if (!drift.ok()) {
      return drift.status();
    }
    errors.drift.push_back({run, drift->ate_position, drift->ate_rotation});
  }
  return errors;
}

}  // namespace vilc
