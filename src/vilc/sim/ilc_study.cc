#include "vilc/sim/ilc_study.h"

#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>

#include "vilc/ilc/joint_error.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/metrics/trajectory_metrics.h"
#include "vilc/robot/irb120.h"
#include "vilc/sim/robot_truth.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/sim/trajectory.h"
#include "vilc/util/json_check.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

// DH errors are given for the six joints of the IRB 120.
constexpr size_t kDhValues = 6;

// The shipped rig's hand-eye transform (configs/rigs/irb120_photonfocus.yaml).
Pose StudyFlangeFromCamera() {
  return PoseFromPositionRotationVector(Eigen::Vector3d(0.0, -0.06, 0.05),
                                        Eigen::Vector3d(0.0, 0.0, -1.5707963267948966));
}

JointVector ToJoints(const std::vector<double>& values) {
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

std::vector<double> Column(const std::vector<IlcStudyRun>& runs, double IlcStudyRun::*field) {
  std::vector<double> out;
  out.reserve(runs.size());
  for (const IlcStudyRun& r : runs) {
    out.push_back(r.*field);
  }
  return out;
}

StatusOr<IlcController> MakeController(LearningLawKind law, const IlcStudyOptions& options,
                                       const KinematicModel& nominal,
                                       const std::vector<JointVector>& reference,
                                       const std::vector<double>& times) {
  IlcOptions ilc;
  ilc.law = law;
  ilc.safety.max_step = options.max_step;
  ilc.safety.max_velocity = nominal.max_velocities();
  ilc.safety.max_acceleration = Irb120NominalAccelerationLimits();
  return IlcController::Create(reference, times, nominal.lower_limits(), nominal.upper_limits(),
                               ilc);
}

// The figures of one run from its camera ATE, joint errors and update.
IlcStudyRun RecordRun(const TrajectoryError& ate, const JointErrors& errors,
                      const IlcUpdate& update, size_t waypoints) {
  IlcStudyRun r;
  r.ate_position = ate.ate_position;
  r.ate_rotation = ate.ate_rotation;
  r.joint_error_rms = update.error_rms;
  r.rolled_back = update.rolled_back;
  for (size_t i = 0; i < waypoints; ++i) {
    for (const std::string& flag : SafetyFlagNames(update.flags[i])) {
      ++r.flags[flag];
    }
    r.waypoints_not_usable += errors.usable[i] ? 0 : 1;
    r.waypoints_clamped += (update.flags[i] & (kFlagClampedStep | kFlagClampedLimit |
                                               kFlagScaledVelocity | kFlagScaledAcceleration))
                               ? 1
                               : 0;
  }
  return r;
}

// One law over options.runs runs: execute, observe with a perfect sensor,
// evaluate, learn.
StatusOr<IlcStudyLaw> RunLaw(LearningLawKind law, const IlcStudyOptions& options,
                             const KinematicModel& nominal, const RobotTruth& truth,
                             const std::vector<JointVector>& reference,
                             const std::vector<double>& times) {
  const Pose flange_from_camera = StudyFlangeFromCamera();
  StatusOr<IlcController> created = MakeController(law, options, nominal, reference, times);
  if (!created.ok()) {
    return created.status();
  }
  IlcController controller = std::move(created).value();
  const JointErrorEstimator estimator(nominal, flange_from_camera);
  std::vector<Pose> reference_cameras;
  reference_cameras.reserve(reference.size());
  for (const JointVector& q : reference) {
    reference_cameras.push_back(estimator.WorldFromReferenceCamera(q));
  }
  IlcStudyLaw result;
  result.law = law;
  for (int run = 1; run <= options.runs; ++run) {
    const std::vector<JointVector> command = controller.command();
    std::vector<CameraDeviation> deviations;
    std::vector<Pose> observed_cameras;
    for (size_t i = 0; i < command.size(); ++i) {
      const Pose world_from_camera = truth.TrueFlangePose(command[i]) * flange_from_camera;
      deviations.push_back(PerfectDeviation(reference_cameras[i], world_from_camera));
      observed_cameras.push_back(world_from_camera);
    }
    StatusOr<TrajectoryError> ate = ComputeTrajectoryError(reference_cameras, observed_cameras);
    StatusOr<JointErrors> errors = estimator.Estimate(reference, deviations, run);
    if (!ate.ok() || !errors.ok()) {
      return !ate.ok() ? ate.status() : errors.status();
    }
    const IlcUpdate update = controller.Update(*errors);
    const IlcStudyRun& r =
        result.runs.emplace_back(RecordRun(*ate, *errors, update, command.size()));
    if (result.runs_to_threshold < 0 &&
        CheckStop(options.stop, r.ate_position, r.ate_rotation, run) == StopReason::kConverged) {
      result.runs_to_threshold = run;
    }
  }
  result.convergence_iteration_position =
      ConvergenceIteration(Column(result.runs, &IlcStudyRun::ate_position),
                           options.stop.position_ate)
          .value_or(-1);
  result.convergence_iteration_rotation =
      ConvergenceIteration(Column(result.runs, &IlcStudyRun::ate_rotation),
                           options.stop.rotation_ate)
          .value_or(-1);
  return result;
}

// The waypoint times of the thesis path at the study's speed.
StatusOr<std::vector<double>> PathTimes(const KinematicModel& nominal, const ThesisPath& path,
                                        double speed_override) {
  TimingOptions timing;
  timing.speed_override = speed_override;
  StatusOr<JointTrajectory> trajectory = TimeParameterize(
      path.joints, nominal.max_velocities(), Irb120NominalAccelerationLimits(), timing);
  if (!trajectory.ok()) {
    return trajectory.status();
  }
  std::vector<double> times;
  for (const JointState& w : trajectory->waypoints()) {
    times.push_back(w.time);
  }
  return times;
}

nlohmann::json LawJson(const IlcStudyLaw& law, int baseline) {
  nlohmann::json l;
  l["law"] = LearningLawName(law.law);
  l["runs_to_threshold"] = law.runs_to_threshold;
  l["convergence_iteration_position"] = law.convergence_iteration_position;
  l["convergence_iteration_rotation"] = law.convergence_iteration_rotation;
  if (baseline > 0 && law.runs_to_threshold > 0) {
    l["runs_ratio_vs_thesis"] = static_cast<double>(law.runs_to_threshold) / baseline;
  }
  l["ate_position_m"] = Column(law.runs, &IlcStudyRun::ate_position);
  l["ate_rotation_rad"] = Column(law.runs, &IlcStudyRun::ate_rotation);
  l["joint_error_rms_rad"] = Column(law.runs, &IlcStudyRun::joint_error_rms);
  int not_usable = 0;
  int clamped = 0;
  int rollbacks = 0;
  std::map<std::string, int> flags;
  for (const IlcStudyRun& r : law.runs) {
    for (const auto& [flag, count] : r.flags) {
      flags[flag] += count;
    }
    not_usable += r.waypoints_not_usable;
    clamped += r.waypoints_clamped;
    rollbacks += r.rolled_back ? 1 : 0;
  }
  l["waypoints_not_usable"] = not_usable;
  l["waypoints_clamped"] = clamped;
  l["rollbacks"] = rollbacks;
  l["flags"] = flags;
  return l;
}

}  // namespace

StatusOr<IlcStudy> RunIlcStudy(const IlcStudyOptions& options) {
  if (options.runs < 1 || options.laws.empty() || options.joint_offset.size() != kDhValues ||
      options.a_error.size() != kDhValues || options.d_error.size() != kDhValues) {
    return InvalidArgument("the study needs >= 1 run, >= 1 law and 6 values per DH error");
  }
  const KinematicModel nominal = Irb120Model();
  StatusOr<ThesisPath> path = MakeThesisPath(nominal);
  if (!path.ok()) {
    return path.status();
  }
  StatusOr<std::vector<double>> times = PathTimes(nominal, *path, options.speed_override);
  if (!times.ok()) {
    return times.status();
  }
  RobotTruthOptions truth_options;
  truth_options.dh.joint_offset = ToJoints(options.joint_offset);
  truth_options.dh.a = ToJoints(options.a_error);
  truth_options.dh.d = ToJoints(options.d_error);
  StatusOr<RobotTruth> truth = RobotTruth::Create(Irb120DhTable(), Irb120JointLimits(),
                                                  StudyFlangeFromCamera(), truth_options);
  if (!truth.ok()) {
    return truth.status();
  }
  IlcStudy study;
  for (const LearningLawKind law : options.laws) {
    StatusOr<IlcStudyLaw> result = RunLaw(law, options, nominal, *truth, path->joints, *times);
    if (!result.ok()) {
      return result.status();
    }
    study.laws.push_back(*result);
  }
  return study;
}

StatusOr<std::string> IlcStudy::ToJson() const {
  nlohmann::json j;
  j["study"] = "kinematic-only ILC convergence, thesis path, perfect sensor";
  int baseline = -1;
  for (const IlcStudyLaw& law : laws) {
    if (law.law == LearningLawKind::kThesis) {
      baseline = law.runs_to_threshold;
    }
  }
  for (const IlcStudyLaw& law : laws) {
    j["laws"].push_back(LawJson(law, baseline));
  }
  j["baseline"] = "thesis";
  return DumpFinite(j, "the study", 2);
}

StatusOr<IlcStudyOptions> ApplyStudyText(IlcStudyOptions options, const IlcStudyText& text) {
  options.laws.clear();
  for (const std::string& name : SplitLawNames(text.laws)) {
    StatusOr<LearningLawKind> law = ParseLearningLaw(name);
    if (!law.ok()) {
      return InvalidArgument("--laws: {}", law.status().message());
    }
    options.laws.push_back(*law);
  }
  for (const auto& [values_text, target, flag] :
       {std::tuple{&text.joint_offset, &options.joint_offset, "--joint-offset"},
        std::tuple{&text.a_error, &options.a_error, "--a-error"},
        std::tuple{&text.d_error, &options.d_error, "--d-error"}}) {
    if (values_text->empty()) {
      continue;
    }
    StatusOr<std::vector<double>> values =
        ParseDoubleList(*values_text, static_cast<int>(kDhValues));
    if (!values.ok()) {
      return InvalidArgument("{}: {}", flag, values.status().message());
    }
    *target = *values;
  }
  return options;
}

std::vector<std::string> SplitLawNames(std::string_view text) {
  std::vector<std::string> names;
  std::string name;
  for (const char c : std::string(text) + ",") {
    if (c == ',') {
      if (!name.empty()) {
        names.push_back(name);
      }
      name.clear();
    } else {
      name += c;
    }
  }
  return names;
}

}  // namespace vilc
