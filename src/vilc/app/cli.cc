#include "vilc/app/cli.h"

#include <CLI/CLI.hpp>

#include <exception>

#include "vilc/app/bag_commands.h"
#include "vilc/app/camera_commands.h"
#include "vilc/app/camera_device_commands.h"
#include "vilc/app/ilc_commands.h"
#include "vilc/app/map_commands.h"
#include "vilc/app/metrics_commands.h"
#include "vilc/app/odometry_commands.h"
#include "vilc/app/robot_commands.h"
#include "vilc/app/session_commands.h"
#include "vilc/app/sim_commands.h"

namespace vilc {

int RunVilc(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"vilc: vision-based iterative learning control for robots", "vilc"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vilc 0.1.0");
  int exit_code = kExitOk;
  RegisterRobotCommands(app, out, err, &exit_code);
  RegisterCameraCommands(app, out, err, &exit_code);
  RegisterCameraDeviceCommands(app, out, err, &exit_code);
  RegisterSimCommands(app, out, err, &exit_code);
  RegisterMapCommands(app, out, err, &exit_code);
  RegisterMetricsCommands(app, out, err, &exit_code);
  RegisterIlcCommands(app, out, err, &exit_code);
  RegisterOdometryCommands(app, out, err, &exit_code);
  RegisterSessionCommands(app, out, err, &exit_code);
  RegisterBagCommands(app, out, err, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, out, err);
    return code == 0 ? kExitOk : kExitInvalidInput;
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return kExitInvalidInput;
  }
  return exit_code;
}

int ReportError(std::ostream& err, const Status& status, int code) {
  err << "error: " << status.message() << "\n";
  return code;
}

int PrintJson(std::ostream& out, std::ostream& err, const StatusOr<std::string>& json) {
  if (!json.ok()) {
    return ReportError(err, json.status(), kExitNotSolved);
  }
  out << *json << "\n";
  return kExitOk;
}

void ReportWarnings(std::ostream& err, const std::vector<std::string>& warnings) {
  for (const std::string& warning : warnings) {
    err << "warning: " << warning << "\n";
  }
}

}  // namespace vilc
