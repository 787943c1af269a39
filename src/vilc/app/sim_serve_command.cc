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

// Serves until SIGINT or SIGTERM. The signals are blocked before the
// stand-in starts its threads (which inherit the mask) and taken here.
int RunServe(const ServeArgs& args, std::ostream& out, std::ostream& err) {
  StatusOr<StandInOptions> options = OptionsOf(args);
  if (!options.ok()) {
    return ReportError(err, options.status());
  }
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  StatusOr<std::unique_ptr<ControllerStandIn>> standin = StartStandIn(args.protocol, *options);
  if (!standin.ok()) {
    pthread_sigmask(SIG_UNBLOCK, &stop_signals, nullptr);
    return ReportError(err, standin.status(), kExitNotSolved);
  }
  std::string ports;
  for (const auto& [role, port] : (*standin)->ports()) {
    ports += fmt::format(" {} {}:{}", role, args.host, port);
  }
  out << fmt::format("serving the {} cell as an {} controller:{} (Ctrl-C stops)\n",
                     options->scenario.name, args.protocol, ports)
      << std::flush;
  int signal = 0;
  sigwait(&stop_signals, &signal);
  (*standin)->Stop();
  out << fmt::format("stopped ({})\n", signal == SIGINT ? "SIGINT" : "SIGTERM");
  pthread_sigmask(SIG_UNBLOCK, &stop_signals, nullptr);
  return kExitOk;
}

}  // namespace

void RegisterSimServeCommand(CLI::App* sim, std::ostream& out, std::ostream& err, int* exit_code) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* serve = sim->add_subcommand(
      "serve", "Serve the simulated cell behind a robot controller's protocol (ABB RWS, UR RTDE)");
  serve->add_option("--protocol", args->protocol, "abb (RWS + RAPID) or ur (RTDE + URScript)")
      ->required()
      ->check(CLI::IsMember({"abb", "ur"}));
  serve
      ->add_option("--port", args->port,
                   "the port (abb: RWS; ur: RTDE, script port + 1, dashboard + 2); 0 = free")
      ->required()
      ->check(CLI::Range(0, 65535));
  serve->add_option("--host", args->host, "address to listen on")->capture_default_str();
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
  serve
      ->add_option("--time-scale", args->time_scale,
                   "wall seconds per simulated second (0 = as fast as possible, 1 = real time)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  serve->add_option("--user", args->user, "abb: the RWS user accepted")->capture_default_str();
  serve->add_option("--password", args->password, "abb: the RWS password accepted");
  serve->callback([args, &out, &err, exit_code] { *exit_code = RunServe(*args, out, err); });
}

}  // namespace vilc
