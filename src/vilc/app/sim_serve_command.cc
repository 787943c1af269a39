#include "vilc/app/sim_serve_command.h"

#include <pthread.h>
#include <signal.h>

#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "vilc/app/cli.h"
#include "vilc/drivers/abb_standin.h"
#include "vilc/drivers/cell.h"
#include "vilc/drivers/controller_standin.h"
#include "vilc/drivers/ros_link.h"
#include "vilc/drivers/ros_standin.h"
#include "vilc/drivers/ur_standin.h"
#include "vilc/session/experiment_config.h"
#include "vilc/sim/run_files.h"

namespace vilc {
namespace {

struct ServeArgs {
  std::string protocol;
  int port = 0;
  std::string host = "127.0.0.1";
  ScenarioChoice scenario;
  std::string config;  // an experiment configuration whose scenario is served
  std::vector<std::string> faults;
  double time_scale = 0.0;
  std::string user = "Default User";
  std::string password = "robotics";
  std::string master;  // ros: the master's URI (empty: ROS_MASTER_URI)
  // Which of the options that apply to some protocols only were given.
  bool port_given = false;
  bool host_given = false;
  bool time_scale_given = false;
};

// SIGINT and SIGTERM blocked while the object lives, so that the threads a
// stand-in starts (which inherit the mask) leave them to Wait().
class StopSignals {
 public:
  StopSignals() {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
  }
  ~StopSignals() { pthread_sigmask(SIG_UNBLOCK, &signals_, nullptr); }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // "SIGINT" or "SIGTERM", whichever came.
  const char* Wait() {
    int signal = 0;
    sigwait(&signals_, &signal);
    return signal == SIGINT ? "SIGINT" : "SIGTERM";
  }

 private:
  sigset_t signals_;
};

// The scenario behind the controller: an experiment configuration's (as the
// session's simulated camera sees it), else the chosen one.
StatusOr<Scenario> ServedScenario(const ServeArgs& args) {
  if (args.config.empty()) {
    return ResolveScenario(args.scenario);
  }
  StatusOr<ExperimentConfig> config = LoadExperimentConfig(args.config);
  if (!config.ok()) {
    return config.status();
  }
  return ScenarioOf(*config);
}

StatusOr<StandInOptions> OptionsOf(const ServeArgs& args) {
  StatusOr<Scenario> scenario = ServedScenario(args);
  if (!scenario.ok()) {
    return scenario.status();
  }
  StandInOptions options;
  options.scenario = std::move(scenario).value();
  options.host = args.host;
  options.port = args.port;
  options.user = args.user;
  options.password = args.password;
  options.time_scale = args.time_scale;
  for (const std::string& text : args.faults) {
    StatusOr<StandInFault> fault = ParseStandInFault(text);
    if (!fault.ok()) {
      return fault.status();
    }
    options.faults.push_back(*fault);
  }
  return options;
}

StatusOr<std::unique_ptr<ControllerStandIn>> StartStandIn(const std::string& protocol,
                                                          const StandInOptions& options) {
  if (protocol == "abb") {
    return StartAbbStandIn(options);
  }
  if (protocol == "ur") {
    return StartUrStandIn(options);
  }
  return InvalidArgument("no stand-in for protocol '{}'", protocol);
}

// The options that do not apply to `args.protocol`, as an error.
Status CheckProtocolOptions(const ServeArgs& args) {
  if (args.protocol != "ros") {
    if (!args.port_given) {
      return InvalidArgument("--port is required for --protocol {}", args.protocol);
    }
    if (!args.master.empty()) {
      return InvalidArgument("--master applies to --protocol ros only");
    }
    return Status::Ok();
  }
  if (args.port_given) {
    return InvalidArgument(
        "--port does not apply to --protocol ros: its topics are found through the ROS master "
        "(--master, else ROS_MASTER_URI)");
  }
  if (!args.faults.empty() || args.time_scale_given) {
    return InvalidArgument(
        "--fault and --time-scale do not apply to --protocol ros (the cell on ROS topics moves in "
        "real time and injects no faults)");
  }
  return Status::Ok();
}

// Serves until SIGINT or SIGTERM.
int RunControllerServe(const ServeArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<StandInOptions> options = OptionsOf(args);
  if (!options.ok()) {
    return ReportError(err, options.status());
  }
  StopSignals signals;
  StatusOr<std::unique_ptr<ControllerStandIn>> standin = StartStandIn(args.protocol, *options);
  if (!standin.ok()) {
    return ReportError(err, standin.status(), kExitNotSolved);
  }
  std::string ports;
  for (const auto& [role, port] : (*standin)->ports()) {
    ports += fmt::format(" {} {}:{}", role, args.host, port);
  }
  out << fmt::format("serving the {} cell as an {} controller:{} (Ctrl-C stops)\n",
                     options->scenario.name, args.protocol, ports)
      << std::flush;
  const char* signal = signals.Wait();
  (*standin)->Stop();
  out << fmt::format("stopped ({})\n", signal);
  return kExitOk;
}

// The cell on ROS topics as node /vilc_cell, until SIGINT or SIGTERM.
int RunRosServe(const ServeArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<Scenario> scenario = ServedScenario(args);
  if (!scenario.ok()) {
    return ReportError(err, scenario.status());
  }
  StopSignals signals;  // before roscpp starts its threads
  ros_io::LinkOptions link_options;
  link_options.node_name = "vilc_cell";
  link_options.master_uri = args.master;
  link_options.ip = args.host_given ? args.host : "";
  std::string error;
  std::shared_ptr<ros_io::Link> link = ros_io::Link::Connect(link_options, &error);
  if (link == nullptr) {
    return ReportError(err, FailedPrecondition("{}", error), kExitNotSolved);
  }
  RosStandInOptions options;
  options.scenario = std::move(scenario).value();
  StatusOr<std::unique_ptr<RosCellStandIn>> standin = RosCellStandIn::Start(link, options);
  if (!standin.ok()) {
    return ReportError(err, standin.status(), kExitNotSolved);
  }
  const RosStandInOptions& o = (*standin)->options();
  out << fmt::format(
             "serving the {} cell on ROS topics as node {} of master {}: trajectories on {}, "
             "state on {}; publishing {} at {} Hz, {} and {} at {} Hz (Ctrl-C stops)\n",
             o.scenario.name, link->node_name(), link->master_uri(), o.trajectory_topic,
             o.state_topic, o.joint_states_topic, o.joint_rate_hz, o.image_topic,
             o.camera_info_topic, o.camera_fps)
      << std::flush;
  const char* signal = signals.Wait();
  (*standin)->Stop();
  out << fmt::format("stopped ({})\n", signal) << std::flush;
  return kExitOk;
}

int RunServe(const ServeArgs& args, std::ostream& out, std::ostream& err) {
  if (Status s = CheckProtocolOptions(args); !s.ok()) {
    return ReportError(err, s);
  }
  return args.protocol == "ros" ? RunRosServe(args, out, err) : RunControllerServe(args, out, err);
}

}  // namespace

void RegisterSimServeCommand(CLI::App* sim, std::ostream& out, std::ostream& err, int* exit_code) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* serve = sim->add_subcommand(
      "serve",
      "Serve the simulated cell behind a robot controller's protocol (ABB RWS, UR RTDE) or on "
      "ROS 1 topics");
  serve
      ->add_option("--protocol", args->protocol,
                   "abb (RWS + RAPID), ur (RTDE + URScript) or ros (ROS 1 topics: "
                   "/arm_controller/command in; /joint_states, /camera/image_raw, "
                   "/camera/camera_info out)")
      ->required()
      ->check(CLI::IsMember({"abb", "ur", "ros"}));
  CLI::Option* port =
      serve
          ->add_option("--port", args->port,
                       "the port (abb: RWS; ur: RTDE, script port + 1, dashboard + 2); 0 = free; "
                       "required for abb and ur, refused for ros")
          ->check(CLI::Range(0, 65535));
  CLI::Option* host = serve
                          ->add_option("--host", args->host,
                                       "address to listen on (ros: the address other nodes reach "
                                       "this one at, ROS_IP; default: the environment's)")
                          ->capture_default_str();
  serve->add_option("--master", args->master,
                    "ros: the ROS master, http://HOST:PORT/ (default: ROS_MASTER_URI)");
  serve->add_option("--scenario", args->scenario.scenario, "preset name or scenario YAML")
      ->capture_default_str();
  serve->add_option("--speed", args->scenario.speed, "speed override instead of the scenario's");
  serve
      ->add_option("--config", args->config,
                   "an experiment configuration: serve its scenario (as its camera sees it)")
      ->excludes("--scenario");
  serve->add_option("--fault", args->faults,
                    "inject a fault once: KIND[@RUN][:WAYPOINT][+DELAY_S], KIND = drop | error | "
                    "stop | slow (repeatable)");
  CLI::Option* time_scale =
      serve
          ->add_option("--time-scale", args->time_scale,
                       "wall seconds per simulated second (0 = as fast as possible, 1 = real time)")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 100.0));
  serve->add_option("--user", args->user, "abb: the RWS user accepted")->capture_default_str();
  serve->add_option("--password", args->password, "abb: the RWS password accepted");
  serve->callback([args, port, host, time_scale, &out, &err, exit_code] {
    args->port_given = port->count() > 0;
    args->host_given = host->count() > 0;
    args->time_scale_given = time_scale->count() > 0;
    *exit_code = RunServe(*args, out, err);
  });
}

}  // namespace vilc
