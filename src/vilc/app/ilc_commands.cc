#include "vilc/app/ilc_commands.h"

#include <memory>
#include <tuple>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/app/cli.h"
#include "vilc/ilc/joint_error.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/metrics/trajectory_metrics.h"
#include "vilc/robot/irb120.h"
#include "vilc/sim/robot_truth.h"
#include "vilc/sim/thesis_trajectory.h"
#include "vilc/sim/trajectory.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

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

// One law over options.runs runs.
StatusOr<IlcStudyLaw> RunLaw(const std::string& law, const IlcStudyOptions& options,
                             const KinematicModel& nominal, const RobotTruth& truth,
                             const std::vector<JointVector>& reference,
                             const std::vector<double>& times) {
  const Pose flange_from_camera = StudyFlangeFromCamera();
  IlcOptions ilc;
  ilc.law = law;
  ilc.safety.max_step = options.max_step;
  ilc.safety.max_velocity = nominal.max_velocities();
  ilc.safety.max_acceleration = Irb120NominalAccelerationLimits();
  StatusOr<IlcController> created =
      IlcController::Create(reference, times, nominal.lower_limits(), nominal.upper_limits(), ilc);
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
    // Execute, observe with a perfect sensor, evaluate, learn.
    const std::vector<JointVector> command = controller.command();
    std::vector<OdometryObservation> observations;
    std::vector<Pose> observed_cameras;
    for (size_t i = 0; i < command.size(); ++i) {
      const Pose world_from_camera = truth.TrueFlangePose(command[i]) * flange_from_camera;
      observations.push_back(PerfectObservation(reference_cameras[i], world_from_camera));
      observed_cameras.push_back(world_from_camera);
    }
    StatusOr<TrajectoryError> ate = ComputeTrajectoryError(reference_cameras, observed_cameras);
    StatusOr<JointErrors> errors = estimator.Estimate(reference, observations, run);
    if (!ate.ok() || !errors.ok()) {
      return !ate.ok() ? ate.status() : errors.status();
    }
    const IlcUpdate update = controller.Update(*errors);
    IlcStudyRun r;
    r.ate_position = ate->ate_position;
    r.ate_rotation = ate->ate_rotation;
    r.joint_error_rms = update.error_rms;
    r.rolled_back = update.rolled_back;
    for (size_t i = 0; i < command.size(); ++i) {
      for (const std::string& flag : SafetyFlagNames(update.flags[i])) {
        ++r.flags[flag];
      }
      r.waypoints_not_usable += errors->usable[i] ? 0 : 1;
      r.waypoints_clamped += (update.flags[i] & (kFlagClampedStep | kFlagClampedLimit |
                                                 kFlagScaledVelocity | kFlagScaledAcceleration))
                                 ? 1
                                 : 0;
    }
    result.runs.push_back(r);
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

struct StudyArgs {
  IlcStudyOptions options;
  std::string laws = "thesis,norm-optimal,adaptive";
  std::string joint_offset;  // empty: the defaults of IlcStudyOptions
  std::string a_error;
  std::string d_error;
};

int RunStudyCommand(StudyArgs& args, std::ostream& out, std::ostream& err) {
  args.options.laws.clear();
  std::string name;
  for (const char c : args.laws + ",") {
    if (c == ',') {
      if (!name.empty()) {
        args.options.laws.push_back(name);
      }
      name.clear();
    } else {
      name += c;
    }
  }
  for (const auto& [text, target, flag] :
       {std::tuple{&args.joint_offset, &args.options.joint_offset, "--joint-offset"},
        std::tuple{&args.a_error, &args.options.a_error, "--a-error"},
        std::tuple{&args.d_error, &args.options.d_error, "--d-error"}}) {
    if (text->empty()) {
      continue;
    }
    StatusOr<std::vector<double>> values = ParseDoubleList(*text, 6);
    if (!values.ok()) {
      err << "error: " << flag << ": " << values.status().message() << "\n";
      return kExitInvalidInput;
    }
    *target = *values;
  }
  StatusOr<IlcStudy> study = RunIlcStudy(args.options);
  if (!study.ok()) {
    err << "error: " << study.status().message() << "\n";
    return kExitInvalidInput;
  }
  out << study->ToJson() << "\n";
  return kExitOk;
}

}  // namespace

StatusOr<IlcStudy> RunIlcStudy(const IlcStudyOptions& options) {
  if (options.runs < 1 || options.laws.empty() || options.joint_offset.size() != 6 ||
      options.a_error.size() != 6 || options.d_error.size() != 6) {
    return InvalidArgument("the study needs >= 1 run, >= 1 law and 6 values per DH error");
  }
  const KinematicModel nominal = Irb120Model();
  StatusOr<ThesisPath> path = MakeThesisPath(nominal);
  if (!path.ok()) {
    return path.status();
  }
  TimingOptions timing;
  timing.speed_override = options.speed_override;
  StatusOr<JointTrajectory> trajectory = TimeParameterize(
      path->joints, nominal.max_velocities(), Irb120NominalAccelerationLimits(), timing);
  if (!trajectory.ok()) {
    return trajectory.status();
  }
  std::vector<double> times;
  for (const JointState& w : trajectory->waypoints()) {
    times.push_back(w.time);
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
  for (const std::string& law : options.laws) {
    StatusOr<IlcStudyLaw> result = RunLaw(law, options, nominal, *truth, path->joints, times);
    if (!result.ok()) {
      return result.status();
    }
    study.laws.push_back(*result);
  }
  return study;
}

std::string IlcStudy::ToJson() const {
  nlohmann::json j;
  j["study"] = "kinematic-only ILC convergence, thesis path, perfect sensor";
  int baseline = -1;
  for (const IlcStudyLaw& law : laws) {
    if (law.law == "thesis") {
      baseline = law.runs_to_threshold;
    }
  }
  for (const IlcStudyLaw& law : laws) {
    nlohmann::json l;
    l["law"] = law.law;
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
    j["laws"].push_back(l);
  }
  j["baseline"] = "thesis";
  return j.dump(2);
}

void RegisterIlcCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* bench = app.add_subcommand("bench", "Reports that measure the system");
  bench->require_subcommand(1);
  auto args = std::make_shared<StudyArgs>();
  CLI::App* ilc = bench->add_subcommand(
      "ilc", "Kinematic-only convergence of the learning laws on the thesis path (JSON)");
  ilc->add_option("--laws", args->laws, "comma-separated laws")->capture_default_str();
  ilc->add_option("--runs", args->options.runs, "runs per law")->capture_default_str();
  ilc->add_option("--max-step", args->options.max_step, "rad per waypoint and run")
      ->capture_default_str();
  ilc->add_option("--speed", args->options.speed_override, "speed override of the path timing")
      ->capture_default_str();
  ilc->add_option("--joint-offset", args->joint_offset,
                  "DH joint offsets of the true arm, 6 values (rad)");
  ilc->add_option("--a-error", args->a_error, "DH a errors of the true arm, 6 values (m)");
  ilc->add_option("--d-error", args->d_error, "DH d errors of the true arm, 6 values (m)");
  ilc->callback([args, &out, &err, exit_code] { *exit_code = RunStudyCommand(*args, out, err); });
}

}  // namespace vilc
