#include "vilc/app/robot_commands.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/app/cli.h"
#include "vilc/geometry/se3.h"
#include "vilc/robot/arm_configuration.h"
#include "vilc/robot/inverse_kinematics.h"
#include "vilc/robot/rig.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

using Json = nlohmann::ordered_json;

struct RobotArgs {
  std::string robot = "irb120";
  std::string base_link;
  std::string tip_link;
};

struct FkArgs {
  RobotArgs robot;
  std::string q;
  bool json = false;
};

struct IkArgs {
  RobotArgs robot;
  std::string pose;
  std::string seed;
  double window = 0.0;
  int iteration = -1;
  std::string branch = "prefer";
  int max_restarts = IkOptions{}.max_restarts;
  bool json = false;
};

struct IkReportArgs {
  RobotArgs robot;
  int samples = 1000;
  uint64_t seed = 1;
  double near_radius = 0.1;
  bool json = false;
};

void AddRobotOptions(CLI::App* command, RobotArgs* args) {
  command->add_option("--robot", args->robot, "'irb120' or a URDF file")->capture_default_str();
  command->add_option("--base-link", args->base_link, "URDF base link (default: the root)");
  command->add_option("--tip-link", args->tip_link,
                      "URDF tip link (default: the only leaf, or tool0)");
}

std::vector<double> ToVector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return {v.data(), v.data() + v.size()};
}

Json PoseJson(const Pose& pose) {
  Json matrix = Json::array();
  for (int r = 0; r < 4; ++r) {
    matrix.push_back(ToVector(pose.matrix().row(r).transpose()));
  }
  const Vector6d v = PoseToVector(pose);
  return {{"position", ToVector(v.head<3>())},
          {"rotation_vector", ToVector(v.tail<3>())},
          {"matrix", matrix}};
}

// Parses a comma-separated joint vector for `model`; reports to err.
StatusOr<JointVector> ParseJoints(const std::string& text, const KinematicModel& model,
                                  const char* what) {
  StatusOr<std::vector<double>> values = ParseDoubleList(text, model.num_joints());
  if (!values.ok()) {
    return InvalidArgument("{}: {}", what, values.status().message());
  }
  JointVector q(model.num_joints());
  for (int i = 0; i < q.size(); ++i) {
    q[i] = (*values)[i];
  }
  return q;
}

int Fail(std::ostream& err, const Status& status) {
  err << "error: " << status.message() << "\n";
  return kExitInvalidInput;
}

int RunFk(const FkArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<KinematicModel> model =
      LoadRobotModel(args.robot.robot, args.robot.base_link, args.robot.tip_link);
  if (!model.ok()) {
    return Fail(err, model.status());
  }
  StatusOr<JointVector> q = ParseJoints(args.q, *model, "--q");
  if (!q.ok()) {
    return Fail(err, q.status());
  }
  if (Status limits = model->CheckLimits(*q); !limits.ok()) {
    err << "warning: " << limits.message() << "\n";
  }
  const Pose flange = model->FlangePose(*q);
  if (args.json) {
    out << PoseJson(flange).dump() << "\n";
  } else {
    const Vector6d v = PoseToVector(flange);
    out << fmt::format("flange position [m]:        {:.6f} {:.6f} {:.6f}\n", v[0], v[1], v[2])
        << fmt::format("flange rotation vector [rad]: {:.6f} {:.6f} {:.6f}\n", v[3], v[4], v[5]);
  }
  return kExitOk;
}

StatusOr<IkBranchPolicy> ParseBranch(const std::string& text) {
  if (text == "any") {
    return IkBranchPolicy::kAny;
  }
  if (text == "prefer") {
    return IkBranchPolicy::kPreferSeed;
  }
  if (text == "require") {
    return IkBranchPolicy::kRequireSeed;
  }
  return InvalidArgument("--branch must be any, prefer or require, not '{}'", text);
}

StatusOr<IkOptions> MakeIkOptions(const IkArgs& args) {
  IkOptions options;
  StatusOr<IkBranchPolicy> branch = ParseBranch(args.branch);
  if (!branch.ok()) {
    return branch.status();
  }
  options.branch_policy = *branch;
  options.max_restarts = args.max_restarts;
  options.search_window = args.iteration >= 0 ? ShrinkingSearchWindow(args.iteration) : args.window;
  if (Status status = options.Validate(); !status.ok()) {
    return status;
  }
  return options;
}

int RunIk(const IkArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<KinematicModel> model =
      LoadRobotModel(args.robot.robot, args.robot.base_link, args.robot.tip_link);
  if (!model.ok()) {
    return Fail(err, model.status());
  }
  StatusOr<std::vector<double>> pose = ParseDoubleList(args.pose, 6);
  if (!pose.ok()) {
    return Fail(err, InvalidArgument("--pose: {}", pose.status().message()));
  }
  StatusOr<JointVector> seed = ParseJoints(args.seed, *model, "--seed");
  StatusOr<IkOptions> options = MakeIkOptions(args);
  if (!seed.ok() || !options.ok()) {
    return Fail(err, !seed.ok() ? seed.status() : options.status());
  }
  const Pose target = PoseFromVector(Eigen::Map<const Vector6d>(pose->data()));
  const IkResult result = IkSolver(*model, *options).Solve(target, *seed);
  if (args.json) {
    Json json = {
        {"status", IkStatusName(result.status)},   {"q", ToVector(result.q)},
        {"position_error", result.position_error}, {"rotation_error", result.rotation_error},
        {"iterations", result.iterations},         {"restarts", result.restarts}};
    if (!result.message.empty()) {
      json["message"] = result.message;
    }
    out << json.dump() << "\n";
  } else {
    out << fmt::format(
        "status: {}\nq [rad]: {:.9f}\nposition error: {:.3g} m, rotation error: "
        "{:.3g} rad, {} iterations, {} restarts\n",
        IkStatusName(result.status), fmt::join(ToVector(result.q), " "), result.position_error,
        result.rotation_error, result.iterations, result.restarts);
    if (!result.message.empty()) {
      out << result.message << "\n";
    }
  }
  if (result.status == IkStatus::kInvalidInput || result.status == IkStatus::kSeedOutsideLimits) {
    return kExitInvalidInput;
  }
  return result.ok() ? kExitOk : kExitNotSolved;
}

// Success and timing statistics of one IK scenario.
struct Scenario {
  int solved = 0;
  int same_branch = 0;
  long iterations = 0;
  int max_restarts = 0;
  std::vector<double> microseconds;

  Json ToJson(int samples, bool with_branch) const {
    std::vector<double> t = microseconds;
    std::sort(t.begin(), t.end());
    const auto at = [&](double f) { return t[static_cast<size_t>(f * (t.size() - 1))]; };
    double total = 0.0;
    for (double v : t) {
      total += v;
    }
    Json json = {{"samples", samples},
                 {"success_rate", static_cast<double>(solved) / samples},
                 {"median_us", at(0.5)},
                 {"p95_us", at(0.95)},
                 {"max_us", t.back()},
                 {"mean_us", total / samples},
                 {"mean_iterations", static_cast<double>(iterations) / samples},
                 {"max_restarts", max_restarts}};
    if (with_branch) {
      json["same_branch_rate"] = static_cast<double>(same_branch) / samples;
    }
    return json;
  }
};

JointVector RandomWithin(const KinematicModel& model, std::mt19937_64& rng) {
  JointVector q(model.num_joints());
  for (int i = 0; i < q.size(); ++i) {
    const double lo = std::isfinite(model.lower_limits()[i]) ? model.lower_limits()[i] : -3.14159;
    const double hi = std::isfinite(model.upper_limits()[i]) ? model.upper_limits()[i] : 3.14159;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

void SolveAndRecord(const IkSolver& solver, const KinematicModel& model, const JointVector& truth,
                    const JointVector& seed, Scenario* scenario) {
  const Pose target = model.FlangePose(truth);
  const auto start = std::chrono::steady_clock::now();
  const IkResult result = solver.Solve(target, seed);
  const auto stop = std::chrono::steady_clock::now();
  scenario->microseconds.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
  scenario->iterations += result.iterations;
  scenario->max_restarts = std::max(scenario->max_restarts, result.restarts);
  // Success is judged on the solution's own FK, as in the acceptance tests.
  const PoseDistance d = Distance(model.FlangePose(result.q), target);
  if (result.ok() && model.WithinLimits(result.q) && d.position <= 1e-6 && d.rotation <= 1e-6) {
    ++scenario->solved;
  }
  if (SphericalWristConfiguration(model, truth) == SphericalWristConfiguration(model, result.q)) {
    ++scenario->same_branch;
  }
}

int RunIkReport(const IkReportArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<KinematicModel> model =
      LoadRobotModel(args.robot.robot, args.robot.base_link, args.robot.tip_link);
  if (!model.ok()) {
    return Fail(err, model.status());
  }
  if (args.samples < 1 || !(args.near_radius > 0.0)) {
    return Fail(err, InvalidArgument("--samples must be positive and --near-radius above 0"));
  }
  IkOptions any;
  any.branch_policy = IkBranchPolicy::kAny;
  const IkSolver near_solver(*model);
  const IkSolver far_solver(*model, any);
  std::mt19937_64 rng(args.seed);
  Scenario near;
  Scenario far;
  for (int k = 0; k < args.samples; ++k) {
    const JointVector truth = RandomWithin(*model, rng);
    JointVector seed = truth;
    for (int i = 0; i < seed.size(); ++i) {
      seed[i] = std::clamp(truth[i] + std::uniform_real_distribution<double>(-args.near_radius,
                                                                             args.near_radius)(rng),
                           model->lower_limits()[i], model->upper_limits()[i]);
    }
    SolveAndRecord(near_solver, *model, truth, seed, &near);
    SolveAndRecord(far_solver, *model, truth, RandomWithin(*model, rng), &far);
  }
  const Json report = {{"robot", model->name()},
                       {"criterion",
                        "position error <= 1e-6 m and rotation error <= 1e-6 rad, "
                        "within joint limits"},
                       {"near_seed", near.ToJson(args.samples, true)},
                       {"random_seed", far.ToJson(args.samples, false)}};
  if (args.json) {
    out << report.dump(2) << "\n";
    return kExitOk;
  }
  out << fmt::format("IK report for {} ({} random reachable poses, seed {})\n", model->name(),
                     args.samples, args.seed);
  for (const char* key : {"near_seed", "random_seed"}) {
    const Json& s = report[key];
    out << fmt::format(
        "  {:<12} success {:.2f} %  median {:.1f} us  p95 {:.1f} us  mean {:.2f} "
        "iterations\n",
        key, 100.0 * s["success_rate"].get<double>(), s["median_us"].get<double>(),
        s["p95_us"].get<double>(), s["mean_iterations"].get<double>());
  }
  out << fmt::format("  near seed on the generating branch: {:.2f} %\n",
                     100.0 * report["near_seed"]["same_branch_rate"].get<double>());
  return kExitOk;
}

}  // namespace

void RegisterRobotCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* robot = app.add_subcommand("robot", "Kinematics of the robot model");
  robot->require_subcommand(1);

  auto fk = std::make_shared<FkArgs>();
  CLI::App* fk_cmd = robot->add_subcommand("fk", "Flange pose in the base frame at joints q");
  AddRobotOptions(fk_cmd, &fk->robot);
  fk_cmd->add_option("--q", fk->q, "joint values q1,...,qn (rad, m)")->required();
  fk_cmd->add_flag("--json", fk->json, "print JSON");
  fk_cmd->callback([fk, &out, &err, exit_code] { *exit_code = RunFk(*fk, out, err); });

  auto ik = std::make_shared<IkArgs>();
  CLI::App* ik_cmd = robot->add_subcommand("ik", "Joints that put the flange at a pose");
  AddRobotOptions(ik_cmd, &ik->robot);
  ik_cmd->add_option("--pose", ik->pose, "flange pose tx,ty,tz,rx,ry,rz (m, rotation vector rad)")
      ->required();
  ik_cmd->add_option("--seed", ik->seed, "seed joints q1,...,qn")->required();
  ik_cmd->add_option("--window", ik->window, "search only within seed +- WINDOW (rad)");
  ik_cmd->add_option("--iteration", ik->iteration,
                     "ILC iteration n: window pi / (1 + 0.2 n) (thesis eq. 3.20)");
  ik_cmd->add_option("--branch", ik->branch, "arm branch: any | prefer (the seed's) | require")
      ->capture_default_str();
  ik_cmd->add_option("--max-restarts", ik->max_restarts, "random restarts")->capture_default_str();
  ik_cmd->add_flag("--json", ik->json, "print JSON");
  ik_cmd->callback([ik, &out, &err, exit_code] { *exit_code = RunIk(*ik, out, err); });

  auto report = std::make_shared<IkReportArgs>();
  CLI::App* report_cmd =
      robot->add_subcommand("ik-report", "IK success rates and timing on random poses");
  AddRobotOptions(report_cmd, &report->robot);
  report_cmd->add_option("--samples", report->samples, "random poses")->capture_default_str();
  report_cmd->add_option("--seed", report->seed, "random seed")->capture_default_str();
  report_cmd->add_option("--near-radius", report->near_radius, "near-seed radius per joint (rad)")
      ->capture_default_str();
  report_cmd->add_flag("--json", report->json, "print JSON");
  report_cmd->callback(
      [report, &out, &err, exit_code] { *exit_code = RunIkReport(*report, out, err); });
}

}  // namespace vilc
