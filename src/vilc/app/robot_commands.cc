#include "vilc/app/robot_commands.h"

#include <memory>
#include <string>

#include "vilc/app/cli.h"
#include "vilc/robot/ik_report.h"
#include "vilc/robot/kinematics_text.h"
#include "vilc/robot/rig.h"

namespace vilc {
namespace {

struct RobotArgs {
  std::string robot = "irb120";
  std::string base_link;
  std::string tip_link;

  StatusOr<KinematicModel> Load() const { return LoadRobotModel(robot, base_link, tip_link); }
};

struct FkArgs {
  RobotArgs robot;
  std::string q;
  bool json = false;
};

struct IkArgs {
  RobotArgs robot;
  IkQuery query;
  bool json = false;
};

struct IkReportArgs {
  RobotArgs robot;
  IkReportOptions options;
  bool json = false;
};

void AddRobotOptions(CLI::App* command, RobotArgs* args) {
  command->add_option("--robot", args->robot, "'irb120' or a URDF file")->capture_default_str();
  command->add_option("--base-link", args->base_link, "URDF base link (default: the root)");
  command->add_option("--tip-link", args->tip_link,
                      "URDF tip link (default: the only leaf, or tool0)");
}

int RunFk(const FkArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<KinematicModel> model = args.robot.Load();
  StatusOr<JointVector> q = model.ok() ? ParseJointVector(args.q, *model, "--q") : model.status();
  if (!q.ok()) {
    return ReportError(err, q.status());
  }
  if (Status limits = model->CheckLimits(*q); !limits.ok()) {
    err << "warning: " << limits.message() << "\n";
  }
  const Pose flange = model->FlangePose(*q);
  if (Status finite = CheckFinitePose(flange, "the flange pose"); !finite.ok()) {
    return ReportError(err, finite);
  }
  if (args.json) {
    return PrintJson(out, err, FlangePoseJson(flange));
  }
  out << FlangePoseText(flange);
  return kExitOk;
}

int RunIk(const IkArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<KinematicModel> model = args.robot.Load();
  StatusOr<IkResult> result = model.ok() ? SolveIkQuery(*model, args.query) : model.status();
  if (!result.ok()) {
    return ReportError(err, result.status());
  }
  if (!args.json) {
    out << IkResultText(*result);
  } else if (const int printed = PrintJson(out, err, IkResultJson(*result)); printed != kExitOk) {
    return printed;
  }
  if (result->status == IkStatus::kInvalidInput || result->status == IkStatus::kSeedOutsideLimits) {
    return kExitInvalidInput;
  }
  return result->ok() ? kExitOk : kExitNotSolved;
}

int RunIkReport(const IkReportArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<KinematicModel> model = args.robot.Load();
  StatusOr<IkReport> report = model.ok() ? RunIkReport(*model, args.options) : model.status();
  if (!report.ok()) {
    return ReportError(err, report.status());
  }
  if (args.json) {
    return PrintJson(out, err, report->ToJson());
  }
  out << report->Text();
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
  ik_cmd
      ->add_option("--pose", ik->query.pose,
                   "flange pose tx,ty,tz,rx,ry,rz (m, rotation vector rad)")
      ->required();
  ik_cmd->add_option("--seed", ik->query.seed, "seed joints q1,...,qn")->required();
  ik_cmd->add_option("--window", ik->query.window, "search only within seed +- WINDOW (rad)");
  ik_cmd->add_option("--iteration", ik->query.iteration,
                     "ILC iteration n: window pi / (1 + 0.2 n) (thesis eq. 3.20)");
  ik_cmd
      ->add_option("--branch", ik->query.branch, "arm branch: any | prefer (the seed's) | require")
      ->capture_default_str();
  ik_cmd->add_option("--max-restarts", ik->query.max_restarts, "random restarts")
      ->capture_default_str();
  ik_cmd->add_flag("--json", ik->json, "print JSON");
  ik_cmd->callback([ik, &out, &err, exit_code] { *exit_code = RunIk(*ik, out, err); });

  auto report = std::make_shared<IkReportArgs>();
  CLI::App* report_cmd =
      robot->add_subcommand("ik-report", "IK success rates and timing on random poses");
  AddRobotOptions(report_cmd, &report->robot);
  report_cmd->add_option("--samples", report->options.samples, "random poses")
      ->capture_default_str();
  report_cmd->add_option("--seed", report->options.seed, "random seed")->capture_default_str();
  report_cmd
      ->add_option("--near-radius", report->options.near_radius, "near-seed radius per joint (rad)")
      ->capture_default_str();
  report_cmd->add_flag("--json", report->json, "print JSON");
  report_cmd->callback(
      [report, &out, &err, exit_code] { *exit_code = RunIkReport(*report, out, err); });
}

}  // namespace vilc
