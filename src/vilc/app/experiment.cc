#include "vilc/app/experiment.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <optional>

#include <fmt/format.h>

#include "vilc/geometry/pose_io.h"
#include "vilc/geometry/so3.h"
#include "vilc/ilc/safety.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/metrics/trajectory_metrics.h"
#include "vilc/odometry/map_reference.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// Waypoints of highest TCP acceleration that the dynamic ATE isolates: the
// thesis takes the four peaks of its Fig. 4.4 (waypoints 7, 8, 14, 15).
constexpr int kHighAccelerationWaypoints = 4;
// Final ATE: mean and standard deviation over the last runs (thesis Table 4.6).
constexpr int kFinalRuns = 5;
// The convergence thresholds of thesis Table 4.6 (whatever the stop criteria).
constexpr double kConvergedPosition = 3e-3;  // m
constexpr double kConvergedRotation = 4e-3;  // rad

Json AteJson(double position, double rotation) {
  return {{"position_m", position}, {"rotation_rad", rotation}};
}

std::vector<Pose> Poses(const std::vector<StampedPose>& stamped) {
  std::vector<Pose> poses;
  poses.reserve(stamped.size());
  for (const StampedPose& p : stamped) {
    poses.push_back(p.pose);
  }
  return poses;
}

// The simulator's true camera poses at the waypoints of `run`
// (truth/camera_poses.tum); empty when the run has none, as on a real cell.
// A file with other than `waypoints` poses is an error.
StatusOr<std::vector<Pose>> ReadTruePoses(const Session& session, int run, size_t waypoints) {
  const std::string path = session.RunDir(run) + "/truth/camera_poses.tum";
  if (!fs::exists(path)) {
    return std::vector<Pose>{};
  }
  StatusOr<std::vector<StampedPose>> stamped = ReadTumTrajectory(path);
  if (!stamped.ok()) {
    return stamped.status();
  }
  if (stamped->size() != waypoints) {
    return InvalidArgument("{} has {} poses, the task {} waypoints", path, stamped->size(),
                           waypoints);
  }
  return Poses(*stamped);
}

// |a_i| of the poses' positions; zeros where the times do not allow it.
std::vector<double> Accelerations(const std::vector<Pose>& poses,
                                  const std::vector<double>& times) {
  StatusOr<std::vector<double>> a = FiniteDifferenceAccelerations(poses, times);
  return a.ok() ? *a : std::vector<double>(poses.size(), 0.0);
}

// The threshold that keeps the kHighAccelerationWaypoints largest of `a`.
double HighAccelerationThreshold(std::vector<double> a) {
  if (a.empty()) {
    return 0.0;
  }
  std::sort(a.rbegin(), a.rend());
  return a[std::min<size_t>(kHighAccelerationWaypoints, a.size()) - 1];
}

// The SIFT of a session, the same for its map and its odometry.
SiftOptions SiftOf(const ExperimentConfig& config) {
  SiftOptions sift;
  sift.max_features = config.max_features;
  sift.double_image = config.sift_double_image;
  return sift;
}

}  // namespace

std::pair<double, double> MeanAndStd(const std::vector<double>& values) {
  if (values.empty()) {
    return {0.0, 0.0};
  }
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
  double sq = 0.0;
  for (double v : values) {
    sq += (v - mean) * (v - mean);
  }
  return {mean, values.size() > 1 ? std::sqrt(sq / (values.size() - 1)) : 0.0};
}

namespace {

Deviation DeviationOf(const PoseEstimate& estimate, int matches) {
  Deviation d;
  d.status = OdometryStatusName(estimate.status);
  d.usable = estimate.ok() || estimate.fallback;
  d.fallback = estimate.fallback;
  d.matches = matches;
  d.inliers = estimate.depth_inliers + estimate.bearing_inliers;
  if (d.usable) {
    d.translation = estimate.current_from_reference.translation();
    d.rotation_vector = LogSO3(estimate.current_from_reference.rotation());
    d.covariance = estimate.covariance;
  }
  return d;
}

OdometryObservation ObservationOf(const Deviation& d) {
  OdometryObservation o;
  o.status = !d.usable    ? ObservationStatus::kFailed
             : d.fallback ? ObservationStatus::kFallback
                          : ObservationStatus::kOk;
  if (d.usable) {
    o.rotation = ExpSO3(d.rotation_vector);
    o.translation = d.translation;
    if (d.covariance.allFinite() && d.covariance.trace() > 0.0) {
      o.covariance = d.covariance;
    }
  }
  return o;
}

Status WriteJson(const std::string& path, const Json& json) {
  return WriteFileAtomic(path, json.dump(2) + "\n");
}

StatusOr<Json> ReadJson(const std::string& path) {
  StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  try {
    return Json::parse(*text);
  } catch (const nlohmann::json::exception& e) {
    return ParseError("{}: {}", path, e.what());
  }
}

int CountClamps(const std::vector<uint32_t>& flags) {
  constexpr uint32_t kClamp =
      kFlagClampedStep | kFlagClampedLimit | kFlagScaledVelocity | kFlagScaledAcceleration;
  return static_cast<int>(
      std::count_if(flags.begin(), flags.end(), [](uint32_t f) { return (f & kClamp) != 0; }));
}

Json JointMeans(const JointErrors& errors) {
  std::vector<JointVector> usable;
  for (size_t i = 0; i < errors.error.size(); ++i) {
    if (errors.usable[i]) {
      usable.push_back(errors.error[i]);
    }
  }
  StatusOr<JointErrorStatistics> stats = ComputeJointErrorStatistics(usable);
  if (!stats.ok()) {
    return nullptr;
  }
  return std::vector<double>(stats->mean.data(), stats->mean.data() + stats->mean.size());
}

}  // namespace

StatusOr<std::unique_ptr<Experiment>> Experiment::Open(Session session, CellModel cell,
                                                       RobotDriver* robot, CameraDriver* camera) {
  if (cell.task.size() < 2) {
    return InvalidArgument("the task needs at least 2 waypoints, it has {}", cell.task.size());
  }
  for (size_t i = 0; i < cell.task.size(); ++i) {
    if (Status s = cell.rig.robot.CheckLimits(cell.task[i]); !s.ok()) {
      return InvalidArgument("task waypoint {}: {}", i, s.message());
    }
  }
  if ((robot == nullptr) != (camera == nullptr)) {
    return InvalidArgument("a cell needs both a robot and a camera driver, or neither");
  }
  return std::unique_ptr<Experiment>(
      new Experiment(std::move(session), std::move(cell), robot, camera));
}

StatusOr<StepOutcome> Experiment::RunToEnd(const std::function<void(const Progress&)>& progress,
                                           bool process_data) {
  process_data_ = process_data;
  while (true) {
    StatusOr<StepOutcome> outcome = Step();
    if (!outcome.ok() || *outcome != StepOutcome::kProgress) {
      return outcome;
    }
    if (progress) {
      progress(last_progress_);
    }
  }
}

StatusOr<StepOutcome> Experiment::Step() {
  StatusOr<RunStatus> reference = session_.ReadStatus(0);
  if (!reference.ok()) {
    return reference.status();
  }
  if (!reference->Has(RunStep::kMapped)) {
    return StepReference(*reference);
  }
  if (!prepared_) {
    if (Status s = Prepare(); !s.ok()) {
      return s;
    }
  }
  if (stopped_) {
    return StepOutcome::kDone;
  }
  StatusOr<RunStatus> status = session_.ReadStatus(next_run_);
  if (!status.ok()) {
    return status.status();
  }
  return StepRun(next_run_, *status);
}

void Experiment::Report(int run, const std::string& step, const std::string& message) {
  last_progress_ = {run, session_.config().stop.max_runs, step, message};
}

StatusOr<StepOutcome> Experiment::StepReference(const RunStatus& status) {
  const int n = cell_.rig.robot.num_joints();
  if (!status.Has(RunStep::kCommanded)) {
    if (Status s = session_.WriteCommand(0, cell_.task); !s.ok()) {
      return s;
    }
    Report(0, "commanded", fmt::format("reference command of {} waypoints", cell_.task.size()));
    return Mark(0, RunStep::kCommanded);
  }
  if (!status.Has(RunStep::kExecuted)) {
    // The task was checked against the limits when the experiment opened.
    if (Status s = session_.CheckCommand(0, cell_.task); !s.ok()) {
      return s;
    }
    StatusOr<StepOutcome> executed = ExecuteOrWait(0, cell_.task);
    if (!executed.ok() || *executed != StepOutcome::kProgress) {
      return executed;
    }
    StatusOr<JointTable> joints = ReadJointTable(session_.RunDir(0) + "/joints.csv", n);
    if (!joints.ok()) {
      return joints.status();
    }
    std::vector<StampedPose> poses;
    for (size_t i = 0; i < joints->joints.size(); ++i) {
      poses.push_back({joints->times[i], cell_.rig.WorldFromCamera(joints->joints[i])});
    }
    if (Status s = WriteTumTrajectory(session_.RunDir(0) + "/camera_poses.tum", poses); !s.ok()) {
      return s;
    }
    return Mark(0, RunStep::kExecuted);
  }
  return BuildMap();
}

StatusOr<StepOutcome> Experiment::BuildMap() {
  const int n = cell_.rig.robot.num_joints();
  StatusOr<RunRecord> record = session_.ReadRecord(0, static_cast<int>(cell_.task.size()), n);
  if (!record.ok()) {
    return record.status();
  }
  std::vector<MapInputImage> inputs(record->images.size());
  for (size_t i = 0; i < inputs.size(); ++i) {
    inputs[i].name = fmt::format("{:04d}.png", i);
    inputs[i].image = record->images[i];
    inputs[i].world_from_camera = cell_.rig.WorldFromCamera(record->joints.joints[i]);
  }
  MapOptions options;
  StatusOr<TriangulationMethod> method = ParseTriangulationMethod(session_.config().map_method);
  if (!method.ok()) {
    return method.status();
  }
  options.triangulation.method = *method;
  options.sift = SiftOf(session_.config());
  MapBuildReport report;
  StatusOr<FeatureMap> map = BuildFeatureMap(cell_.camera, inputs, options, &report);
  if (!map.ok()) {
    return Status(map.status().code(),
                  fmt::format("the map of {}: {}", session_.RunDir(0), map.status().message()));
  }
  std::error_code ec;
  fs::create_directories(fs::path(session_.MapPath()).parent_path(), ec);
  if (Status s = SaveFeatureMap(*map, session_.MapPath()); !s.ok()) {
    return s;
  }
  int with_depth = 0;
  int features = 0;
  for (const ReferenceImage& image : map->images) {
    with_depth += image.NumWithDepth();
    features += image.features.size();
  }
  const Json summary = {{"images", map->images.size()},
                        {"features", features},
                        {"with_depth", with_depth},
                        {"tracks", map->tracks.size()},
                        {"triangulated", map->NumTriangulated()},
                        {"timing_s",
                         {{"extraction", report.extraction_s},
                          {"matching", report.matching_s},
                          {"triangulation", report.triangulation_s},
                          {"adjustment", report.adjustment_s}}},
                        {"adjustment", report.adjustment.message},
                        {"warnings", report.warnings}};
  if (Status s = WriteJson(session_.RunDir(0) + "/map/summary.json", summary); !s.ok()) {
    return s;
  }
  Report(0, "mapped",
         fmt::format("map: {} features, {} with depth ({:.0f} %), {} triangulated points", features,
                     with_depth, features > 0 ? 100.0 * with_depth / features : 0.0,
                     map->NumTriangulated()));
  return Mark(0, RunStep::kMapped);
}

StatusOr<StepOutcome> Experiment::Mark(int run, RunStep step, const std::string& stop_reason) {
  if (Status s = session_.MarkComplete(run, step, stop_reason); !s.ok()) {
    return s;
  }
  return StepOutcome::kProgress;
}

StatusOr<StepOutcome> Experiment::ExecuteOrWait(int run, const std::vector<JointVector>& command) {
  const int n = cell_.rig.robot.num_joints();
  const int waypoints = static_cast<int>(cell_.task.size());
  if (robot_ == nullptr) {
    // Files: the run is executed once its images and joint log are there.
    const std::string dir = session_.RunDir(run);
    if (!process_data_ || (!fs::exists(dir + "/joints.csv") && !fs::exists(dir + "/images"))) {
      Report(run, "waiting", fmt::format("waiting for {}/images/ and {}/joints.csv", dir, dir));
      return StepOutcome::kWaitingData;
    }
    StatusOr<RunRecord> record = session_.ReadRecord(run, waypoints, n);
    if (!record.ok()) {
      return record.status();
    }
    if (Status s = CheckImageSizes(run, record->images); !s.ok()) {
      return s;
    }
    Report(run, "executed", fmt::format("recorded run {} read from {}", run, dir));
    return StepOutcome::kProgress;
  }
  StatusOr<RobotMotion> motion = robot_->Execute(command, run);
  if (!motion.ok()) {
    return motion.status();
  }
  StatusOr<std::vector<cv::Mat>> images = camera_->Images(run, waypoints);
  if (!images.ok()) {
    return images.status();
  }
  RunRecord record{motion->measured, std::move(images).value(), motion->true_camera_poses};
  if (Status s = session_.WriteRecord(run, record); !s.ok()) {
    return s;
  }
  const double duration = record.joints.times.empty() ? 0.0 : record.joints.times.back();
  Report(run, "executed", fmt::format("executed {} waypoints in {:.2f} s", waypoints, duration));
  return StepOutcome::kProgress;
}

Status Experiment::CheckImageSizes(int run, const std::vector<cv::Mat>& images) const {
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].cols != cell_.camera.width || images[i].rows != cell_.camera.height) {
      return InvalidArgument("{}/images/{:04d}.png is {}x{}, the camera is {}x{}",
                             session_.RunDir(run), i, images[i].cols, images[i].rows,
                             cell_.camera.width, cell_.camera.height);
    }
  }
  return Status::Ok();
}

Status Experiment::Prepare() {
  const int n = cell_.rig.robot.num_joints();
  StatusOr<FeatureMap> map = LoadFeatureMap(session_.MapPath());
  if (!map.ok()) {
    return map.status();
  }
  map_ = std::move(map).value();
  views_.clear();
  for (int i = 0; i < static_cast<int>(map_->images.size()); ++i) {
    StatusOr<ReferenceView> view = ReferenceViewFromMap(*map_, i);
    // An image without features gives an empty view: its waypoint fails.
    views_.push_back(view.ok() ? std::move(view).value() : ReferenceView{});
  }
  StatusOr<JointTable> joints = ReadJointTable(session_.RunDir(0) + "/joints.csv", n);
  if (!joints.ok()) {
    return joints.status();
  }
  if (joints->joints.size() != cell_.task.size() || views_.size() != cell_.task.size()) {
    return InvalidArgument(
        "{}: the reference run has {} waypoints and the map {} images, the task {}",
        session_.RunDir(0), joints->joints.size(), views_.size(), cell_.task.size());
  }
  reference_joints_ = joints->joints;
  reference_cameras_.clear();
  for (const JointVector& q : reference_joints_) {
    reference_cameras_.push_back(cell_.rig.WorldFromCamera(q));
  }
  acceleration_ = Accelerations(reference_cameras_, joints->times);
  StatusOr<std::vector<Pose>> truth = ReadTruePoses(session_, 0, cell_.task.size());
  if (!truth.ok()) {
    return truth.status();
  }
  reference_truth_ = std::move(truth).value();
  JointErrorOptions error_options;
  StatusOr<JointErrorModel> model = ParseJointErrorModel(session_.config().error_model);
  if (!model.ok()) {
    return model.status();
  }
  error_options.model = *model;
  estimator_.emplace(cell_.rig.robot, cell_.rig.flange_from_camera, error_options);
  if (session_.config().learning && session_.config().drift_prediction.enabled()) {
    predictor_.emplace(cell_.rig.robot, cell_.rig.flange_from_camera,
                       session_.config().drift_prediction);
  }
  // The step and joint limits apply to every update. Waypoint velocities are
  // not capped at the planned waypoint times: the cell's controller times
  // the commanded path within its joint velocity and acceleration limits, so
  // a larger correction makes the run longer (thesis Table 4.8), not faster.
  const IlcOptions& options = session_.config().ilc;
  StatusOr<IlcController> controller =
      IlcController::Create(cell_.task, joints->times, cell_.rig.robot.lower_limits(),
                            cell_.rig.robot.upper_limits(), options);
  if (!controller.ok()) {
    return controller.status();
  }
  controller_.emplace(std::move(controller).value());
  prepared_ = true;
  // Replay the completed runs: the controller's memory as it was.
  for (int run = 1;; ++run) {
    StatusOr<RunStatus> status = session_.ReadStatus(run);
    if (!status.ok()) {
      return status.status();
    }
    if (!status->Has(RunStep::kUpdated)) {
      break;
    }
    StatusOr<IlcUpdate> update = Learn(run);
    if (!update.ok()) {
      return update.status();
    }
    next_run_ = run + 1;
    if (status->stopped) {
      stopped_ = true;
      break;
    }
  }
  return Status::Ok();
}

StatusOr<StepOutcome> Experiment::StepRun(int run, const RunStatus& status) {
  const std::vector<JointVector> expected = Command();
  if (!status.Has(RunStep::kCommanded)) {
    if (Status s = session_.WriteCommand(run, expected); !s.ok()) {
      return s;
    }
    Report(run, "commanded", fmt::format("command of run {} written", run));
    return Mark(run, RunStep::kCommanded);
  }
  // The controller's command passed the safety projection; the files must hold it.
  if (Status s = session_.CheckCommand(run, expected); !s.ok()) {
    return s;
  }
  if (!status.Has(RunStep::kExecuted)) {
    StatusOr<StepOutcome> executed = ExecuteOrWait(run, expected);
    if (!executed.ok() || *executed != StepOutcome::kProgress) {
      return executed;
    }
    return Mark(run, RunStep::kExecuted);
  }
  if (!status.Has(RunStep::kEstimated)) {
    if (Status s = Estimate(run); !s.ok()) {
      return s;
    }
    return Mark(run, RunStep::kEstimated);
  }
  return UpdateAndCheck(run);
}

std::vector<JointVector> Experiment::Command() const {
  return session_.config().learning ? controller_->command() : cell_.task;
}

Status Experiment::Estimate(int run) {
  const int n = cell_.rig.robot.num_joints();
  const int waypoints = static_cast<int>(cell_.task.size());
  StatusOr<RunRecord> record = session_.ReadRecord(run, waypoints, n);
  if (!record.ok()) {
    return record.status();
  }
  if (Status s = CheckImageSizes(run, record->images); !s.ok()) {
    return s;
  }
  PairOptions options;
  options.estimator.solver.residuals =
      session_.config().residuals == "demo" ? ResidualForm::kDemo : ResidualForm::kMl;
  options.estimator.solver.pixel_sigma = session_.config().pixel_sigma;
  options.estimator.solver.reference_pixel_sigma = session_.config().pixel_sigma;
  options.sift = SiftOf(session_.config());
  std::vector<PoseEstimate> estimates(static_cast<size_t>(waypoints));
  std::vector<int> matches(static_cast<size_t>(waypoints), 0);
  // Every waypoint is independent (thesis 3.2.2); the fallback runs after.
  tbb::parallel_for(0, waypoints, [&](int i) {
    const size_t k = static_cast<size_t>(i);
    if (views_[k].features.empty()) {
      estimates[k].status = OdometryStatus::kTooFewMatches;
      estimates[k].message = "the reference image has no features";
      return;
    }
    PairResult result = EstimatePair(cell_.camera, views_[k], record->images[k], options);
    estimates[k] = std::move(result.estimate);
    matches[k] = result.matches;
  });
  ApplyFallback(&estimates);
  std::vector<Deviation> deviations;
  int ok = 0;
  int fallback = 0;
  for (size_t i = 0; i < estimates.size(); ++i) {
    deviations.push_back(DeviationOf(estimates[i], matches[i]));
    ok += estimates[i].ok() ? 1 : 0;
    fallback += estimates[i].fallback ? 1 : 0;
  }
  if (Status s = session_.WriteDeviations(run, deviations); !s.ok()) {
    return s;
  }
  Report(run, "estimated",
         fmt::format("estimated {} waypoints: {} ok, {} fallback, {} failed", waypoints, ok,
                     fallback, waypoints - ok - fallback));
  return Status::Ok();
}

StatusOr<IlcUpdate> Experiment::Learn(int run) {
  const int waypoints = static_cast<int>(cell_.task.size());
  StatusOr<std::vector<Deviation>> deviations = session_.ReadDeviations(run, waypoints);
  if (!deviations.ok()) {
    return deviations.status();
  }
  observations_.clear();
  for (const Deviation& d : *deviations) {
    observations_.push_back(ObservationOf(d));
  }
  StatusOr<JointTable> joints =
      ReadJointTable(session_.RunDir(run) + "/joints.csv", cell_.rig.robot.num_joints());
  if (!joints.ok()) {
    return joints.status();
  }
  run_joints_ = joints->joints;
  StatusOr<JointErrors> errors =
      estimator_->Estimate(reference_joints_, observations_, run, &run_joints_);
  if (!errors.ok()) {
    return errors.status();
  }
  errors_ = std::move(errors).value();
  if (!session_.config().learning) {
    IlcUpdate update;
    update.command = cell_.task;
    update.flags.assign(cell_.task.size(), kFlagNone);
    return update;
  }
  if (!predictor_) {
    return controller_->Update(errors_);
  }
  // The law learns from the deviation expected in the next run; the metrics
  // keep the one observed (errors_).
  StatusOr<std::vector<OdometryObservation>> expected =
      predictor_->Predict(run, reference_joints_, observations_, run_joints_);
  if (!expected.ok()) {
    return expected.status();
  }
  StatusOr<JointErrors> expected_errors =
      estimator_->Estimate(reference_joints_, *expected, run, &run_joints_);
  if (!expected_errors.ok()) {
    return expected_errors.status();
  }
  return controller_->Update(*expected_errors);
}

StatusOr<StepOutcome> Experiment::UpdateAndCheck(int run) {
  StatusOr<IlcUpdate> update = Learn(run);
  if (!update.ok()) {
    return update.status();
  }
  StatusOr<Json> metrics = RunMetrics(run, *update);
  if (!metrics.ok()) {
    return metrics.status();
  }
  if (Status s = WriteJson(session_.RunDir(run) + "/result.json", *metrics); !s.ok()) {
    return s;
  }
  if (Status s =
          WriteJointTable(session_.RunDir(run) + "/update.csv", JointTable{update->command, {}});
      !s.ok()) {
    return s;
  }
  next_run_ = run + 1;
  const double position = (*metrics)["ate_estimated"]["position_m"].get<double>();
  const double rotation = (*metrics)["ate_estimated"]["rotation_rad"].get<double>();
  const StopReason reason = CheckStop(session_.config().stop, position, rotation, run);
  std::string message =
      fmt::format("ATE estimated {:.3f} mm / {:.3f} mrad", 1e3 * position, 1e3 * rotation);
  if ((*metrics).contains("ate_true")) {
    message += fmt::format(", true {:.3f} mm / {:.3f} mrad",
                           1e3 * (*metrics)["ate_true"]["position_m"].get<double>(),
                           1e3 * (*metrics)["ate_true"]["rotation_rad"].get<double>());
  }
  if (update->rolled_back) {
    message += " (rolled back)";
  }
  std::string stop;
  if (reason != StopReason::kContinue) {
    stop = StopReasonName(reason);
    stopped_ = true;
    message += fmt::format("; stopped: {}", stop);
  }
  Report(run, "updated", message);
  return Mark(run, RunStep::kUpdated, stop);
}

StatusOr<Json> Experiment::RunMetrics(int run, const IlcUpdate& update) {
  const int n = cell_.rig.robot.num_joints();
  const std::string dir = session_.RunDir(run);
  StatusOr<JointTable> joints = ReadJointTable(dir + "/joints.csv", n);
  if (!joints.ok()) {
    return joints.status();
  }
  // Estimated camera poses T_W_Cj = T_W_Cgt inverse(T_Cj_Cgt) (M37) at the
  // waypoints with an estimate; failed ones keep the reference pose.
  std::vector<Pose> reference_used;
  std::vector<Pose> estimated_used;
  std::vector<Pose> estimated_all = reference_cameras_;
  int failed = 0;
  int fallbacks = 0;
  for (size_t i = 0; i < observations_.size(); ++i) {
    if (observations_[i].status == ObservationStatus::kFailed) {
      ++failed;
      continue;
    }
    fallbacks += observations_[i].status == ObservationStatus::kFallback ? 1 : 0;
    estimated_all[i] = reference_cameras_[i] * observations_[i].CurrentFromReference().inverse();
    reference_used.push_back(reference_cameras_[i]);
    estimated_used.push_back(estimated_all[i]);
  }
  Json json;
  json["run"] = run;
  if (estimated_used.empty()) {
    return InvalidArgument("run {}: no waypoint could be estimated ({}/deviations.csv)", run, dir);
  }
  StatusOr<TrajectoryError> estimated = ComputeTrajectoryError(reference_used, estimated_used);
  if (!estimated.ok()) {
    return estimated.status();
  }
  json["ate_estimated"] = AteJson(estimated->ate_position, estimated->ate_rotation);
  const double threshold = HighAccelerationThreshold(acceleration_);
  if (StatusOr<DynamicAte> dynamic =
          ComputeDynamicAte(reference_cameras_, estimated_all, acceleration_, threshold);
      dynamic.ok()) {
    json["dynamic_ate_estimated"] = AteJson(dynamic->mean_position, dynamic->mean_rotation);
  }
  json["joint_error_mean_estimated"] = JointMeans(errors_);
  Json statuses = Json::object();
  for (size_t i = 0; i < errors_.status.size(); ++i) {
    const std::string name = WaypointErrorStatusName(errors_.status[i]);
    statuses[name] = statuses.value(name, 0) + 1;
    if (errors_.status[i] != WaypointErrorStatus::kOk) {
      json["waypoint_messages"][std::to_string(i)] = errors_.message[i];
    }
  }
  json["waypoint_status"] = statuses;
  if (Status s = TruthMetrics(run, threshold, &json); !s.ok()) {
    return s;
  }
  std::vector<Pose> tcp;
  for (const JointVector& q : joints->joints) {
    tcp.push_back(cell_.rig.robot.FlangePose(q));
  }
  std::vector<double> speeds;
  if (StatusOr<std::vector<Eigen::Vector3d>> v = FiniteDifferenceVelocities(tcp, joints->times);
      v.ok()) {
    for (const Eigen::Vector3d& vi : *v) {
      speeds.push_back(vi.norm());
    }
  }
  const auto [speed_mean, speed_std] = MeanAndStd(speeds);
  json["tcp_velocity_mps"] = {{"mean", speed_mean}, {"std", speed_std}};
  json["execution_time_s"] = joints->times.empty() ? 0.0 : joints->times.back();
  json["failed_waypoints"] = failed;
  json["fallbacks"] = fallbacks;
  json["clamps"] = CountClamps(update.flags);
  json["rolled_back"] = update.rolled_back;
  json["error_rms_rad"] = update.error_rms;
  return json;
}

Status Experiment::TruthMetrics(int run, double threshold, Json* json) {
  if (reference_truth_.empty()) {
    return Status::Ok();
  }
  StatusOr<std::vector<Pose>> truth = ReadTruePoses(session_, run, reference_truth_.size());
  if (!truth.ok() || truth->empty()) {
    return truth.status();
  }
  const std::vector<Pose>& reference = reference_truth_;
  const std::vector<Pose>& current = *truth;
  StatusOr<TrajectoryError> ate = ComputeTrajectoryError(reference, current);
  if (!ate.ok()) {
    return ate.status();
  }
  (*json)["ate_true"] = AteJson(ate->ate_position, ate->ate_rotation);
  if (StatusOr<DynamicAte> dynamic =
          ComputeDynamicAte(reference, current, acceleration_, threshold);
      dynamic.ok()) {
    (*json)["dynamic_ate_true"] = AteJson(dynamic->mean_position, dynamic->mean_rotation);
  }
  // The joint error a perfect sensor would report (same IK, true deviations).
  std::vector<OdometryObservation> perfect;
  for (size_t i = 0; i < reference.size(); ++i) {
    perfect.push_back(PerfectObservation(reference[i], current[i]));
  }
  if (StatusOr<JointErrors> errors =
          estimator_->Estimate(reference_joints_, perfect, run, &run_joints_);
      errors.ok()) {
    (*json)["joint_error_mean_true"] = JointMeans(*errors);
  }
  return Status::Ok();
}

// --- summary -----------------------------------------------------------------

namespace {

Json FinalAte(const std::vector<double>& position, const std::vector<double>& rotation) {
  const size_t k = std::min<size_t>(kFinalRuns, position.size());
  const auto [p, ps] = MeanAndStd(std::vector<double>(position.end() - k, position.end()));
  const auto [r, rs] = MeanAndStd(std::vector<double>(rotation.end() - k, rotation.end()));
  return {{"position_m", p}, {"rotation_rad", r}, {"position_std_m", ps}, {"rotation_std_rad", rs}};
}

Json Converged(const std::vector<double>& position, const std::vector<double>& rotation) {
  const std::optional<int> p = ConvergenceIteration(position, kConvergedPosition);
  const std::optional<int> r = ConvergenceIteration(rotation, kConvergedRotation);
  return {{"position", p ? Json(*p) : Json(nullptr)}, {"rotation", r ? Json(*r) : Json(nullptr)}};
}

// The flange's |a| at the high-acceleration waypoints of the reference run (the
// waypoints of the dynamic ATE), by forward kinematics of a run's reported
// joints and central differences (thesis Sec. 4.2: "numerical differentiation
// of the end-effector's position, derived from forward kinematics").
class PeakTcpAcceleration {
 public:
  // nullopt: no reference joint log yet, or one without times (nothing to
  // differentiate).
  static StatusOr<std::optional<PeakTcpAcceleration>> Of(const Session& session,
                                                         const CellModel& cell) {
    const std::string path = session.RunDir(0) + "/joints.csv";
    if (!fs::exists(path)) {
      return std::optional<PeakTcpAcceleration>();
    }
    StatusOr<JointTable> reference = ReadJointTable(path, cell.rig.robot.num_joints());
    if (!reference.ok()) {
      return reference.status();
    }
    if (!reference->has_times() || reference->joints.size() < 2) {
      return std::optional<PeakTcpAcceleration>();
    }
    std::vector<Pose> cameras;
    for (const JointVector& q : reference->joints) {
      cameras.push_back(cell.rig.WorldFromCamera(q));
    }
    StatusOr<std::vector<double>> a = FiniteDifferenceAccelerations(cameras, reference->times);
    if (!a.ok()) {
      return std::optional<PeakTcpAcceleration>();  // times that do not increase
    }
    const double threshold = HighAccelerationThreshold(*a);
    std::vector<size_t> peaks;
    for (size_t i = 0; i < a->size(); ++i) {
      if ((*a)[i] >= threshold) {
        peaks.push_back(i);
      }
    }
    return std::optional<PeakTcpAcceleration>(PeakTcpAcceleration(cell, std::move(peaks)));
  }

  // Mean |a| of the flange over the peak waypoints in `run` (m/s^2); nullopt
  // when the run's joint log has no times or too few rows.
  StatusOr<std::optional<double>> InRun(const Session& session, int run) const {
    const std::string path = session.RunDir(run) + "/joints.csv";
    StatusOr<JointTable> table = ReadJointTable(path, cell_.rig.robot.num_joints());
    if (!table.ok()) {
      return table.status();
    }
    if (!table->has_times() || table->joints.size() <= peaks_.back()) {
      return std::optional<double>();
    }
    std::vector<Pose> flange;
    for (const JointVector& q : table->joints) {
      flange.push_back(cell_.rig.robot.FlangePose(q));
    }
    StatusOr<std::vector<double>> a = FiniteDifferenceAccelerations(flange, table->times);
    if (!a.ok()) {
      return std::optional<double>();  // times that do not increase
    }
    double sum = 0.0;
    for (const size_t i : peaks_) {
      sum += (*a)[i];
    }
    return std::optional<double>(sum / static_cast<double>(peaks_.size()));
  }

 private:
  PeakTcpAcceleration(const CellModel& cell, std::vector<size_t> peaks)
      : cell_(cell), peaks_(std::move(peaks)) {}

  const CellModel& cell_;
  std::vector<size_t> peaks_;  // never empty
};

// The camera poses of one run at the waypoints, estimated
// (T_W_Cj = T_W_Cgt T_Cj_Cgt^-1, M37; nullopt where the odometry failed) and,
// when the simulator recorded them, true.
struct RunCameraPoses {
  std::vector<std::optional<Pose>> estimated;
  std::vector<Pose> truth;  // empty for a real cell
};

StatusOr<RunCameraPoses> ReadRunCameraPoses(const Session& session, int run,
                                            const std::vector<Pose>& reference) {
  StatusOr<std::vector<Deviation>> deviations =
      session.ReadDeviations(run, static_cast<int>(reference.size()));
  if (!deviations.ok()) {
    return deviations.status();
  }
  RunCameraPoses poses;
  for (size_t i = 0; i < reference.size(); ++i) {
    const Deviation& d = (*deviations)[i];
    poses.estimated.push_back(
        d.usable ? std::optional<Pose>(reference[i] * d.CurrentFromReference().inverse())
                 : std::nullopt);
  }
  StatusOr<std::vector<Pose>> truth = ReadTruePoses(session, run, reference.size());
  if (!truth.ok()) {
    return truth.status();
  }
  poses.truth = std::move(truth).value();
  return poses;
}

// ATE (eqs. 2.39-2.40) of the estimated poses of `later` against those of
// `first`, over the waypoints estimated in both.
StatusOr<TrajectoryError> EstimatedAteBetween(const RunCameraPoses& first,
                                              const RunCameraPoses& later) {
  std::vector<Pose> a;
  std::vector<Pose> b;
  for (size_t i = 0; i < first.estimated.size(); ++i) {
    if (first.estimated[i] && later.estimated[i]) {
      a.push_back(*first.estimated[i]);
      b.push_back(*later.estimated[i]);
    }
  }
  return ComputeTrajectoryError(a, b);
}

// Thesis Fig. 4.9: how far each run of a trial without learning has drifted
// from run 1, as the ATE of run j's camera poses against run 1's (estimated;
// true when recorded). Run 1 is 0 by definition; the ATE against the reference
// run (the runs' `ate_*`) adds the deviation that run 1 already had.
StatusOr<Json> DriftFromFirstRun(const Session& session, const CellModel& cell,
                                 const std::vector<int>& runs) {
  StatusOr<JointTable> reference_joints =
      ReadJointTable(session.RunDir(0) + "/joints.csv", cell.rig.robot.num_joints());
  if (!reference_joints.ok()) {
    return reference_joints.status();
  }
  std::vector<Pose> reference;
  for (const JointVector& q : reference_joints->joints) {
    reference.push_back(cell.rig.WorldFromCamera(q));
  }
  Json drift = Json::array();
  std::optional<RunCameraPoses> first;
  for (const int run : runs) {
    StatusOr<RunCameraPoses> poses = ReadRunCameraPoses(session, run, reference);
    if (!poses.ok()) {
      return poses.status();
    }
    if (!first) {
      first = *poses;
    }
    StatusOr<TrajectoryError> estimated = EstimatedAteBetween(*first, *poses);
    if (!estimated.ok()) {
      return InvalidArgument("run {}: no waypoint estimated in both it and run {}", run, runs[0]);
    }
    Json entry = {{"run", run},
                  {"ate_estimated", AteJson(estimated->ate_position, estimated->ate_rotation)}};
    if (!first->truth.empty() && !poses->truth.empty()) {
      StatusOr<TrajectoryError> truth = ComputeTrajectoryError(first->truth, poses->truth);
      if (!truth.ok()) {
        return truth.status();
      }
      entry["ate_true"] = AteJson(truth->ate_position, truth->ate_rotation);
    }
    drift.push_back(std::move(entry));
  }
  return drift;
}
}  // namespace

StatusOr<Json> TrialSummary(const Session& session, double speed, const CellModel& cell) {
  StatusOr<std::optional<PeakTcpAcceleration>> peak = PeakTcpAcceleration::Of(session, cell);
  if (!peak.ok()) {
    return peak.status();
  }
  std::vector<double> tcp_acceleration;
  const ExperimentConfig& config = session.config();
  Json runs = Json::array();
  std::vector<int> completed;
  std::vector<double> est_p, est_r, true_p, true_r, dyn_p, dyn_r;
  Json counts = {{"clamps", 0},
                 {"rollbacks", 0},
                 {"fallbacks", 0},
                 {"failed_waypoints", 0},
                 {"waypoint_status", Json::object()}};
  for (int run : session.ExistingRuns()) {
    StatusOr<RunStatus> status = session.ReadStatus(run);
    if (!status.ok()) {
      return status.status();
    }
    if (!status->Has(RunStep::kUpdated)) {
      break;
    }
    StatusOr<Json> result = ReadJson(session.RunDir(run) + "/result.json");
    if (!result.ok()) {
      return result.status();
    }
    est_p.push_back((*result)["ate_estimated"]["position_m"].get<double>());
    est_r.push_back((*result)["ate_estimated"]["rotation_rad"].get<double>());
    if (result->contains("ate_true")) {
      true_p.push_back((*result)["ate_true"]["position_m"].get<double>());
      true_r.push_back((*result)["ate_true"]["rotation_rad"].get<double>());
    }
    if (peak->has_value()) {
      StatusOr<std::optional<double>> a = (*peak)->InRun(session, run);
      if (!a.ok()) {
        return a.status();
      }
      if (a->has_value()) {
        tcp_acceleration.push_back(**a);
      }
    }
    if (result->contains("dynamic_ate_estimated")) {
      dyn_p.push_back((*result)["dynamic_ate_estimated"]["position_m"].get<double>());
      dyn_r.push_back((*result)["dynamic_ate_estimated"]["rotation_rad"].get<double>());
    }
    counts["clamps"] = counts["clamps"].get<int>() + (*result)["clamps"].get<int>();
    counts["rollbacks"] =
        counts["rollbacks"].get<int>() + ((*result)["rolled_back"].get<bool>() ? 1 : 0);
    counts["fallbacks"] = counts["fallbacks"].get<int>() + (*result)["fallbacks"].get<int>();
    counts["failed_waypoints"] =
        counts["failed_waypoints"].get<int>() + (*result)["failed_waypoints"].get<int>();
    // Waypoints whose joint error was not "ok", by status over all runs: an
    // arm configuration change or an IK failure keeps the waypoint's command.
    const Json statuses = result->value("waypoint_status", Json::object());
    for (const auto& [name, n] : statuses.items()) {
      if (name != "ok") {
        counts["waypoint_status"][name] = counts["waypoint_status"].value(name, 0) + n.get<int>();
      }
    }
    runs.push_back(*result);
    completed.push_back(run);
  }
  if (runs.empty()) {
    return InvalidArgument("{} has no completed run yet", session.dir());
  }
  Json trial;
  const std::string law = LawLabel(config);
  trial["name"] = fmt::format("{}@{:.0f}%", law, 100.0 * speed);
  trial["law"] = law;
  trial["speed"] = speed;
  trial["session"] = session.dir();
  trial["tcp_velocity_mps"] = runs[0]["tcp_velocity_mps"];
  trial["initial_ate"] =
      runs[0].contains("ate_true") ? runs[0]["ate_true"] : runs[0]["ate_estimated"];
  // Table 4.8 "Initial": the reference run.
  const StatusOr<JointTable> reference = ReadJointTable(session.RunDir(0) + "/joints.csv");
  trial["initial_execution_time_s"] = reference.ok() && reference->has_times()
                                          ? Json(reference->times.back())
                                          : runs[0]["execution_time_s"];
  trial["runs"] = runs;
  trial["converged_run"] = Converged(est_p, est_r);
  trial["final_ate_estimated"] = FinalAte(est_p, est_r);
  if (!true_p.empty()) {
    trial["converged_run_true"] = Converged(true_p, true_r);
    trial["final_ate_true"] = FinalAte(true_p, true_r);
  }
  if (!dyn_p.empty()) {
    const auto [p, ps] = MeanAndStd(dyn_p);
    const auto [r, rs] = MeanAndStd(dyn_r);
    trial["dynamic_ate"] = {
        {"position_m", p}, {"position_std_m", ps}, {"rotation_rad", r}, {"rotation_std_rad", rs}};
    // Table 4.7: the mean peak acceleration over the runs, and the inertial
    // force m a of the payload on the flange ("theoretical inertia").
    if (!tcp_acceleration.empty()) {
      const double a = MeanAndStd(tcp_acceleration).first;
      trial["dynamic_ate"]["tcp_acceleration_mps2"] = a;
      if (cell.payload_mass_kg > 0.0) {
        trial["dynamic_ate"]["inertia_n"] = cell.payload_mass_kg * a;
      }
    }
  }
  const auto at = [&runs](size_t run) {
    return run <= runs.size() ? runs[run - 1]["execution_time_s"] : Json(nullptr);
  };
  trial["execution_time_s"] = {{"initial", trial["initial_execution_time_s"]},
                               {"run_1", at(1)},
                               {"run_50", at(50)},
                               {"run_100", at(100)}};
  trial["counts"] = counts;
  if (!config.learning) {
    StatusOr<Json> drift = DriftFromFirstRun(session, cell, completed);
    if (!drift.ok()) {
      return drift.status();
    }
    trial["drift_from_first_run"] = std::move(drift).value();
  }
  return trial;
}

}  // namespace vilc
