#include "vilc/app/bag_commands.h"

#include <filesystem>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "vilc/app/cli.h"
#include "vilc/drivers/ros_bag.h"
#include "vilc/drivers/ros_bag_import.h"
#include "vilc/session/session.h"

namespace vilc {
namespace {

// Bad files and arguments are invalid input (2); a failure to write is 3.
int FailBag(std::ostream& err, const Status& status) {
  const StatusCode code = status.code();
  const bool input = code == StatusCode::kInvalidArgument || code == StatusCode::kNotFound ||
                     code == StatusCode::kParseError || code == StatusCode::kFailedPrecondition;
  return ReportError(err, status, input ? kExitInvalidInput : kExitNotSolved);
}

struct ExportArgs {
  std::string session;
  std::string bag;
  std::string compression = "lz4";
};

int RunExport(const ExportArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<BagCompression> compression = ParseBagCompression(args.compression);
  if (!compression.ok()) {
    return FailBag(err, compression.status());
  }
  StatusOr<Session> session = Session::Open(args.session, SessionAccess::kRead);
  if (!session.ok()) {
    return FailBag(err, session.status());
  }
  StatusOr<BagExportSummary> summary =
      ExportSessionBag(*session, args.bag, BagExportOptions{*compression});
  if (!summary.ok()) {
    return FailBag(err, summary.status());
  }
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(args.bag, ec);
  out << fmt::format(
      "{}: {} runs of {} ({} images, {} deviations; {} failed estimates not written), {} bytes\n",
      args.bag, summary->runs, args.session, summary->images, summary->deviations,
      summary->failed_deviations, ec ? 0 : bytes);
  return kExitOk;
}

struct ImportArgs {
  std::string bag;
  std::string out;
  BagImportOptions options;
};

int RunImport(const ImportArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<BagImportSummary> summary = ImportBagSession(args.bag, args.options, args.out);
  if (!summary.ok()) {
    return FailBag(err, summary.status());
  }
  ReportWarnings(err, summary->warnings);
  out << fmt::format(
      "{}: {} runs of {} waypoints from {}; `vilc resume {}` maps, estimates and learns\n",
      args.out, summary->runs, summary->waypoints, args.bag, args.out);
  return kExitOk;
}

void RegisterExport(CLI::App& bag, std::ostream& out, std::ostream& err, int* exit_code) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = bag.add_subcommand("export", "Write a session's runs into a ROS 1 bag");
  cmd->add_option("session", args->session, "session directory")->required();
  cmd->add_option("bag", args->bag, "the bag to write (replaced whole)")->required();
  cmd->add_option("--compression", args->compression, "chunk compression: none, lz4 or bz2")
      ->capture_default_str();
  cmd->callback([args, &out, &err, exit_code] { *exit_code = RunExport(*args, out, err); });
}

void RegisterImport(CLI::App& bag, std::ostream& out, std::ostream& err, int* exit_code) {
  auto args = std::make_shared<ImportArgs>();
  BagImportOptions& o = args->options;
  CLI::App* cmd = bag.add_subcommand("import", "Make a files-driver session of a ROS 1 bag");
  cmd->add_option("bag", args->bag, "the bag")->required();
  cmd->add_option("--out", args->out, "session directory (new)")->required();
  cmd->add_option("--image-topic", o.image_topic, "sensor_msgs/Image")->capture_default_str();
  cmd->add_option("--joint-topic", o.joint_topic, "sensor_msgs/JointState")->capture_default_str();
  cmd->add_option("--camera-info-topic", o.camera_info_topic, "sensor_msgs/CameraInfo")
      ->capture_default_str();
  cmd->add_option("--commanded-topic", o.commanded_topic,
                  "trajectory_msgs/JointTrajectory, one per run (optional)")
      ->capture_default_str();
  cmd->add_option("--waypoints", o.waypoints,
                  "the task's waypoints, CSV (default: run 0's commanded trajectory)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--rig", o.rig, "rig file (default: the bag's /vilc/rig)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--tolerance", o.tolerance, "joints within this of a waypoint reach it (rad)")
      ->capture_default_str();
  cmd->add_option("--run-gap", o.run_gap_s,
                  "without commanded trajectories, a pause this long separates runs (s)")
      ->capture_default_str();
  cmd->callback([args, &out, &err, exit_code] { *exit_code = RunImport(*args, out, err); });
}

}  // namespace

void RegisterBagCommands(CLI::App& app, std::ostream& out, std::ostream& err, int* exit_code) {
  CLI::App* bag = app.add_subcommand("bag", "Sessions to and from ROS 1 bags");
  bag->require_subcommand(1);
  RegisterExport(*bag, out, err, exit_code);
  RegisterImport(*bag, out, err, exit_code);
}

}  // namespace vilc
