#include "vilc/experiment/experiment.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <optional>
#include <tuple>

#include <fmt/format.h>

#include "vilc/experiment/run_metrics.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/ilc/safety.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/metrics/trajectory_metrics.h"
#include "vilc/odometry/map_reference.h"
#include "vilc/odometry/pose_covariance.h"
#include "vilc/report/run_result.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// The SIFT of a session, the same for its map and its odometry.
SiftOptions SiftOf(const ExperimentConfig& config) {
  SiftOptions sift;
  sift.max_features = config.max_features;
  sift.double_image = config.sift_double_image;
  return sift;
}

int CountClamps(const std::vector<uint32_t>& flags) {
  constexpr uint32_t kClamp =
      kFlagClampedStep | kFlagClampedLimit | kFlagScaledVelocity | kFlagScaledAcceleration;
  return static_cast<int>(
      std::count_if(flags.begin(), flags.end(), [](uint32_t f) { return (f & kClamp) != 0; }));
}

std::optional<std::vector<double>> JointMeans(const JointErrors& errors) {
  std::vector<JointVector> usable;
  for (size_t i = 0; i < errors.error.size(); ++i) {
    if (errors.usable[i]) {
      usable.push_back(errors.error[i]);
    }
  }
  StatusOr<JointErrorStatistics> stats = ComputeJointErrorStatistics(usable);
  if (!stats.ok()) {
    return std::nullopt;
  }
  return std::vector<double>(stats->mean.data(), stats->mean.data() + stats->mean.size());
}

// The odometry projects with the cell's camera and unprojects the map's
// features with the map's: they must be one camera.
Status CheckSessionMapCamera(const FeatureMap& map, const Session& session,
                             const CameraModel& camera) {
  const ExperimentConfig& config = session.config();
  const std::string source = config.camera.empty()
                                 ? fmt::format("the camera of scenario '{}'", config.scenario)
                                 : fmt::format("camera file {}", config.camera);
  return CheckMapCamera(map.camera, session.MapPath(), camera, source);
}

}  // namespace

const char* ProgressStepName(ProgressStep step) {
  switch (step) {
    case ProgressStep::kCommanded:
      return "commanded";
    case ProgressStep::kExecuted:
      return "executed";
    case ProgressStep::kMapped:
      return "mapped";
    case ProgressStep::kEstimated:
      return "estimated";
    case ProgressStep::kUpdated:
      return "updated";
    case ProgressStep::kWaiting:
      return "waiting";
  }
  return "unknown";
}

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
  if (robot == nullptr || camera == nullptr) {
    return InvalidArgument("a cell needs a robot and a camera driver");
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
  // A map that was removed (one of an older format, say: LoadFeatureMap
  // tells how to rebuild it) is built again from the reference recording.
  if (!prepared_ && !fs::exists(session_.MapPath())) {
    return BuildMap();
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

StatusOr<int> Experiment::UpcomingRun() {
  StatusOr<RunStatus> reference = session_.ReadStatus(0);
  if (!reference.ok()) {
    return reference.status();
  }
  if (!reference->Has(RunStep::kMapped)) {
    return 0;
  }
  if (!prepared_) {
    if (Status s = Prepare(); !s.ok()) {
      return s;
    }
  }
  return next_run_;
}

void Experiment::Report(int run, ProgressStep step, const std::string& message) {
  last_progress_ = {run, session_.config().stop.max_runs, step, message};
}

StatusOr<StepOutcome> Experiment::StepReference(const RunStatus& status) {
  const int n = cell_.rig.robot.num_joints();
  if (!status.Has(RunStep::kCommanded)) {
    if (Status s = session_.WriteCommand(0, cell_.task); !s.ok()) {
      return s;
    }
    Report(0, ProgressStep::kCommanded,
           fmt::format("reference command of {} waypoints", cell_.task.size()));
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
  options.triangulation.method = session_.config().map_method;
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
  Report(0, ProgressStep::kMapped,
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
  if (robot_->RecordsInRunDir() && camera_->RecordsInRunDir()) {
    return ReadDroppedRecording(run);
  }
  StatusOr<StepOutcome> executed = ExecuteAndRecord(run, command);
  if (executed.ok()) {
    return executed;
  }
  // Nothing of the run has been written (drivers/driver.h): the run stays
  // to be executed, and its status says why it failed.
  const Status& failed = executed.status();
  if (Status s = session_.MarkFailed(run, failed.message()); !s.ok()) {
    return Status(failed.code(), fmt::format("{} (and marking run {} failed: {})", failed.message(),
                                             run, s.message()));
  }
  return Status(failed.code(),
                fmt::format("run {} failed, nothing of it recorded: {}; `vilc resume {}` executes "
                            "it again",
                            run, failed.message(), session_.dir()));
}

// Files drivers: the run is executed once its images and joint log are there.
StatusOr<StepOutcome> Experiment::ReadDroppedRecording(int run) {
  const int n = cell_.rig.robot.num_joints();
  const int waypoints = static_cast<int>(cell_.task.size());
  const std::string dir = session_.RunDir(run);
  if (!process_data_ || (!fs::exists(dir + "/joints.csv") && !fs::exists(dir + "/images"))) {
    Report(run, ProgressStep::kWaiting,
           fmt::format("waiting for {}/images/ and {}/joints.csv", dir, dir));
    return StepOutcome::kWaitingData;
  }
  StatusOr<RunRecord> record = session_.ReadRecord(run, waypoints, n);
  if (!record.ok()) {
    return record.status();
  }
  if (Status s = CheckImageSizes(run, record->images); !s.ok()) {
    return s;
  }
  Report(run, ProgressStep::kExecuted, fmt::format("recorded run {} read from {}", run, dir));
  return StepOutcome::kProgress;
}

// camera.Arm, robot.Execute, camera.Collect (drivers/driver.h); the parts
// that a driver does not keep in the run's directory itself are written
// there: the images first, the joint log last.
StatusOr<StepOutcome> Experiment::ExecuteAndRecord(int run,
                                                   const std::vector<JointVector>& command) {
  const int waypoints = static_cast<int>(cell_.task.size());
  const std::string dir = session_.RunDir(run);
  const RunPlan plan{run, command, dir};
  const auto waiting = [&]() {
    Report(run, ProgressStep::kWaiting,
           fmt::format("waiting for the recording of run {} in {}", run, dir));
    return StepOutcome::kWaitingData;
  };
  if ((robot_->RecordsInRunDir() || camera_->RecordsInRunDir()) && !process_data_) {
    return waiting();
  }
  if (Status s = camera_->Arm(plan); !s.ok()) {
    return s;
  }
  // The camera sees each waypoint the robot reports reaching (drivers/driver.h).
  CameraDriver* camera = camera_;
  robot_->SetWaypointListener([camera](int waypoint, int64_t reached_ns) {
    return camera->OnWaypointReached(waypoint, reached_ns);
  });
  StatusOr<std::optional<RobotMotion>> motion = robot_->Execute(plan);
  if (!motion.ok()) {
    return motion.status();
  }
  if (!motion->has_value()) {
    return waiting();
  }
  StatusOr<std::optional<std::vector<cv::Mat>>> images = camera_->Collect(plan, **motion);
  if (!images.ok()) {
    return images.status();
  }
  if (!images->has_value()) {
    return waiting();
  }
  if (Status s = CheckImageSizes(run, **images); !s.ok()) {
    return s;
  }
  if (static_cast<int>((*images)->size()) != waypoints) {
    return InvalidArgument("run {}: the camera delivered {} images for {} waypoints", run,
                           (*images)->size(), waypoints);
  }
  if (!camera_->RecordsInRunDir()) {
    if (Status s = session_.WriteImages(run, **images); !s.ok()) {
      return s;
    }
  }
  const RobotMotion& m = **motion;
  if (!robot_->RecordsInRunDir()) {
    // A controller does not know the simulation's truth; a simulated camera
    // beside it does (drivers/driver.h).
    const std::vector<StampedPose> truth =
        m.true_camera_poses.empty() ? camera_->TrueCameraPoses(run) : m.true_camera_poses;
    if (Status s = session_.WriteMotion(run, m.measured, truth); !s.ok()) {
      return s;
    }
  }
  const double duration = m.measured.times.empty() ? 0.0 : m.measured.times.back();
  Report(run, ProgressStep::kExecuted,
         fmt::format("executed {} waypoints in {:.2f} s", waypoints, duration));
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
  if (Status s = CheckSessionMapCamera(*map, session_, cell_.camera); !s.ok()) {
    return s;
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
  error_options.model = session_.config().error_model;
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
    Report(run, ProgressStep::kCommanded, fmt::format("command of run {} written", run));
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
  options.estimator.solver.residuals = session_.config().residuals;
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
  std::vector<CameraDeviation> deviations;
  int ok = 0;
  int fallback = 0;
  for (size_t i = 0; i < estimates.size(); ++i) {
    deviations.push_back(DeviationFromEstimate(estimates[i], matches[i]));
    ok += estimates[i].ok() ? 1 : 0;
    fallback += estimates[i].fallback ? 1 : 0;
  }
  if (ok + fallback == 0) {
    // Nothing usable (black or wrong images): the step stays incomplete and
    // nothing is written, so the next step reads the images again.
    return FailedPrecondition(
        "run {}: no waypoint could be estimated from {}/images (waypoint 0: {}); put the run's "
        "images right and step the session again",
        run, session_.RunDir(run), estimates.front().message);
  }
  if (Status s = session_.WriteDeviations(run, deviations); !s.ok()) {
    return s;
  }
  Report(run, ProgressStep::kEstimated,
         fmt::format("estimated {} waypoints: {} ok, {} fallback, {} failed", waypoints, ok,
                     fallback, waypoints - ok - fallback));
  return Status::Ok();
}

StatusOr<IlcUpdate> Experiment::Learn(int run) {
  const int waypoints = static_cast<int>(cell_.task.size());
  StatusOr<std::vector<CameraDeviation>> deviations = session_.ReadDeviations(run, waypoints);
  if (!deviations.ok()) {
    return deviations.status();
  }
  deviations_ = std::move(deviations).value();
  StatusOr<JointTable> joints =
      ReadJointTable(session_.RunDir(run) + "/joints.csv", cell_.rig.robot.num_joints());
  if (!joints.ok()) {
    return joints.status();
  }
  run_joints_ = joints->joints;
  StatusOr<JointErrors> errors =
      estimator_->Estimate(reference_joints_, deviations_, run, &run_joints_);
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
  StatusOr<std::vector<CameraDeviation>> expected =
      predictor_->Predict(run, reference_joints_, deviations_, run_joints_);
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
  StatusOr<report::RunResult> metrics = RunMetrics(run, *update);
  if (!metrics.ok()) {
    return metrics.status();
  }
  if (Status s = WriteJson(session_.RunDir(run) + "/result.json", metrics->ToJson()); !s.ok()) {
    return s;
  }
  if (Status s =
          WriteJointTable(session_.RunDir(run) + "/update.csv", JointTable{update->command, {}});
      !s.ok()) {
    return s;
  }
  next_run_ = run + 1;
  const double position = metrics->ate_estimated.position_m;
  const double rotation = metrics->ate_estimated.rotation_rad;
  const StopReason reason = CheckStop(session_.config().stop, position, rotation, run);
  std::string message =
      fmt::format("ATE estimated {:.3f} mm / {:.3f} mrad", 1e3 * position, 1e3 * rotation);
  if (metrics->ate_true) {
    message += fmt::format(", true {:.3f} mm / {:.3f} mrad", 1e3 * metrics->ate_true->position_m,
                           1e3 * metrics->ate_true->rotation_rad);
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
  Report(run, ProgressStep::kUpdated, message);
  return Mark(run, RunStep::kUpdated, stop);
}

StatusOr<report::RunResult> Experiment::RunMetrics(int run, const IlcUpdate& update) {
  const int n = cell_.rig.robot.num_joints();
  const std::string dir = session_.RunDir(run);
  StatusOr<JointTable> joints = ReadJointTable(dir + "/joints.csv", n);
  if (!joints.ok()) {
    return joints.status();
  }
  report::RunResult result;
  result.run = run;
  if (Status s = EstimatedMetrics(run, &result); !s.ok()) {
    return s;
  }
  if (Status s = TruthMetrics(run, &result); !s.ok()) {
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
  std::tie(result.tcp_velocity_mean_mps, result.tcp_velocity_std_mps) = MeanAndStd(speeds);
  result.execution_time_s = joints->times.empty() ? 0.0 : joints->times.back();
  result.clamps = CountClamps(update.flags);
  result.rolled_back = update.rolled_back;
  result.error_rms_rad = update.error_rms;
  return result;
}

// The ATE of the estimated camera poses T_W_Cj = T_W_Cgt inverse(T_Cj_Cgt)
// (M37) against the reference at the waypoints with an estimate (failed
// ones keep the reference pose for the dynamic ATE), the joint errors and
// the waypoints' statuses.
Status Experiment::EstimatedMetrics(int run, report::RunResult* result) const {
  std::vector<Pose> reference_used;
  std::vector<Pose> estimated_used;
  std::vector<Pose> estimated_all = reference_cameras_;
  for (size_t i = 0; i < deviations_.size(); ++i) {
    if (deviations_[i].status == DeviationStatus::kFailed) {
      ++result->failed_waypoints;
      continue;
    }
    result->fallbacks += deviations_[i].status == DeviationStatus::kFallback ? 1 : 0;
    estimated_all[i] = reference_cameras_[i] * deviations_[i].current_from_reference.inverse();
    reference_used.push_back(reference_cameras_[i]);
    estimated_used.push_back(estimated_all[i]);
  }
  if (estimated_used.empty()) {
    return InvalidArgument("run {}: no waypoint could be estimated ({}/deviations.csv)", run,
                           session_.RunDir(run));
  }
  StatusOr<TrajectoryError> estimated = ComputeTrajectoryError(reference_used, estimated_used);
  if (!estimated.ok()) {
    return estimated.status();
  }
  result->ate_estimated = {estimated->ate_position, estimated->ate_rotation};
  if (StatusOr<DynamicAte> dynamic =
          ComputeDynamicAte(reference_cameras_, estimated_all, acceleration_, HighAcceleration());
      dynamic.ok()) {
    result->dynamic_ate_estimated = report::AtePair{dynamic->mean_position, dynamic->mean_rotation};
  }
  result->joint_error_mean_estimated = JointMeans(errors_);
  for (size_t i = 0; i < errors_.status.size(); ++i) {
    const std::string name = WaypointErrorStatusName(errors_.status[i]);
    auto it = std::find_if(result->waypoint_status.begin(), result->waypoint_status.end(),
                           [&name](const auto& entry) { return entry.first == name; });
    if (it == result->waypoint_status.end()) {
      result->waypoint_status.emplace_back(name, 1);
    } else {
      ++it->second;
    }
    if (errors_.status[i] != WaypointErrorStatus::kOk) {
      result->waypoint_messages.emplace_back(static_cast<int>(i), errors_.message[i]);
    }
  }
  return Status::Ok();
}

double Experiment::HighAcceleration() const { return HighAccelerationThreshold(acceleration_); }

// Simulation: the true ATE (eqs. 2.39-2.40), the true dynamic ATE, and the
// joint error a perfect sensor would report (same IK, true deviations).
Status Experiment::TruthMetrics(int run, report::RunResult* result) {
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
  result->ate_true = report::AtePair{ate->ate_position, ate->ate_rotation};
  if (StatusOr<DynamicAte> dynamic =
          ComputeDynamicAte(reference, current, acceleration_, HighAcceleration());
      dynamic.ok()) {
    result->dynamic_ate_true = report::AtePair{dynamic->mean_position, dynamic->mean_rotation};
  }
  std::vector<CameraDeviation> perfect;
  for (size_t i = 0; i < reference.size(); ++i) {
    perfect.push_back(PerfectDeviation(reference[i], current[i]));
  }
  if (StatusOr<JointErrors> errors =
          estimator_->Estimate(reference_joints_, perfect, run, &run_joints_);
      errors.ok()) {
    result->joint_error_mean_true = JointMeans(*errors);
  }
  return Status::Ok();
}

}  // namespace vilc
