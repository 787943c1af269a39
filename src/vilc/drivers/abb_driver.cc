#include "vilc/drivers/abb_driver.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/drivers/abb_rapid.h"
#include "vilc/drivers/abb_rws_client.h"
#include "vilc/util/file_io.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

// How often the execution state is polled while the program runs (s).
constexpr double kPollIntervalS = 0.02;
// Event log messages quoted to explain a stop.
constexpr size_t kQuotedElogMessages = 2;

using Setter = std::function<Status(const std::string& value, AbbOptions* options)>;

Status NumberSetting(const std::string& key, const std::string& value, double low, double high,
                     double* out) {
  StatusOr<double> number = ParseDouble(value);
  if (!number.ok() || !(*number >= low && *number <= high)) {
    return InvalidArgument("robot.{}: '{}' is not a number in [{}, {}]", key, value, low, high);
  }
  *out = *number;
  return Status::Ok();
}

Setter Text(std::string AbbOptions::*field) {
  return [field](const std::string& value, AbbOptions* options) {
    options->*field = value;
    return Status::Ok();
  };
}

Setter Number(const char* key, double AbbOptions::*field, double low, double high) {
  return [=](const std::string& value, AbbOptions* options) {
    return NumberSetting(key, value, low, high, &(options->*field));
  };
}

Setter Integer(const char* key, int AbbOptions::*field, double low, double high) {
  return [=](const std::string& value, AbbOptions* options) {
    double number = 0.0;
    if (Status s = NumberSetting(key, value, low, high, &number); !s.ok()) {
      return s;
    }
    if (number != std::floor(number)) {
      return InvalidArgument("robot.{}: '{}' is not a whole number", key, value);
    }
    options->*field = static_cast<int>(number);
    return Status::Ok();
  };
}

const std::map<std::string, Setter>& Setters() {
  static const std::map<std::string, Setter> setters = {
      {"host", Text(&AbbOptions::host)},
      {"port", Integer("port", &AbbOptions::port, 1, 65535)},
      {"user", Text(&AbbOptions::user)},
      {"password", Text(&AbbOptions::password)},
      {"robotware", Integer("robotware", &AbbOptions::robotware, 6, 7)},
      {"zone", Text(&AbbOptions::zone)},
      {"trigger_output", Text(&AbbOptions::trigger_output)},
      {"pulse_ms", Number("pulse_ms", &AbbOptions::pulse_ms, 1.0, 2000.0)},
      {"task", Text(&AbbOptions::task)},
      {"speed_cap", Number("speed_cap", &AbbOptions::speed_cap, 1e-3, 1.0)},
      {"limit_margin", Number("limit_margin", &AbbOptions::limit_margin, 0.0, 1.0)},
      {"timeout_s", Number("timeout_s", &AbbOptions::timeout_s, 1e-3, 600.0)},
      {"run_timeout_s", Number("run_timeout_s", &AbbOptions::run_timeout_s, 1e-3, 86400.0)},
      {"verify_tls",
       [](const std::string& value, AbbOptions* options) {
         if (value != "true" && value != "false") {
           return InvalidArgument("robot.verify_tls: '{}' is not true or false", value);
         }
         options->verify_tls = value == "true";
         return Status::Ok();
       }},
  };
  return setters;
}

std::string ElogText(const RwsElogEntry& entry) {
  return fmt::format("elog {} {}: {}", entry.code, entry.title, entry.description);
}

// One run on the controller: the calls of Execute() in order.
class AbbRun {
 public:
  AbbRun(const AbbOptions& options, std::string address, const RunPlan& plan)
      : options_(options), address_(std::move(address)), plan_(plan) {}

  StatusOr<RobotMotion> Run(const std::string& program);

 private:
  Status Fail(const Status& cause) const {
    return {cause.code(), fmt::format("ABB controller {}: {}", address_, cause.message())};
  }
  Status CheckState();
  Status Start(const std::string& program);
  Status WaitUntilStopped();
  StatusOr<RobotMotion> Finish();
  // Why the program stopped before its end, at waypoint `waypoint`.
  Status ExplainStop(int waypoint);
  // Stops the program where it still runs, unloads it, releases mastership.
  void CleanUp();

  const AbbOptions& options_;
  std::string address_;
  const RunPlan& plan_;
  std::unique_ptr<RwsClient> client_;
  int elog_baseline_ = 0;
  bool mastership_ = false;
  bool loaded_ = false;
};

Status AbbRun::CheckState() {
  StatusOr<RwsControllerState> state = client_->ReadState();
  if (!state.ok()) {
    return state.status();
  }
  if (state->opmode != "AUTO") {
    return FailedPrecondition(
        "the controller is in manual mode ({}): switch it to automatic to run a program",
        state->opmode);
  }
  if (state->ctrlstate != "motoron") {
    return FailedPrecondition("the motors are off (controller state {}): switch them on",
                              state->ctrlstate);
  }
  if (state->execution != "stopped") {
    return FailedPrecondition("a RAPID program is {}: stop it first", state->execution);
  }
  if (state->speed_ratio != 100) {
    return FailedPrecondition(
        "the speed ratio is {} %: set it to 100 % (the program's VelSet gives the speed)",
        state->speed_ratio);
  }
  StatusOr<std::vector<RwsElogEntry>> elog = client_->ReadElog();
  if (!elog.ok()) {
    return elog.status();
  }
  for (const RwsElogEntry& entry : *elog) {
    elog_baseline_ = std::max(elog_baseline_, entry.sequence);
  }
  return Status::Ok();
}

Status AbbRun::Start(const std::string& program) {
  if (Status s = client_->RequestMastership(); !s.ok()) {
    return s;
  }
  mastership_ = true;
  const std::string file = RapidProgramFile(plan_.run);
  if (Status s = client_->UploadFile(file, program); !s.ok()) {
    return s;
  }
  if (Status s = client_->DeleteFile(RapidLogFile(plan_.run)); !s.ok()) {
    return s;
  }
  if (Status s = client_->LoadModule(options_.task, file); !s.ok()) {
    return Status(s.code(), "loading the module failed: " + s.message());
  }
  loaded_ = true;
  if (Status s = client_->ResetProgramPointer(); !s.ok()) {
    return s;
  }
  return client_->StartExecution();
}

Status AbbRun::WaitUntilStopped() {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.run_timeout_s);
  while (true) {
    StatusOr<std::string> execution = client_->ExecutionState();
    if (!execution.ok()) {
      return execution.status();
    }
    if (*execution == "stopped") {
      return Status::Ok();
    }
    if (std::chrono::steady_clock::now() > deadline) {
      return IoError("the program did not stop within {} s (run_timeout_s)",
                     options_.run_timeout_s);
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(kPollIntervalS));
  }
}

Status AbbRun::ExplainStop(int waypoint) {
  const int n = static_cast<int>(plan_.commanded.size());
  StatusOr<RwsControllerState> state = client_->ReadState();
  StatusOr<std::vector<RwsElogEntry>> elog = client_->ReadElog();
  std::string reasons;
  if (elog.ok()) {
    size_t quoted = 0;
    for (const RwsElogEntry& entry : *elog) {
      if (entry.sequence > elog_baseline_ && entry.type >= 2 && quoted < kQuotedElogMessages) {
        reasons += (quoted++ == 0 ? ": " : "; ") + ElogText(entry);
      }
    }
  }
  if (reasons.empty()) {
    reasons = " (no event log message)";
  }
  if (state.ok() && state->ctrlstate == "emergencystop") {
    return FailedPrecondition("emergency stop at waypoint {} of {} (motors off){}", waypoint, n,
                              reasons);
  }
  if (state.ok() && state->ctrlstate != "motoron") {
    return FailedPrecondition("protective stop at waypoint {} of {} (motors off, {}){}", waypoint,
                              n, state->ctrlstate, reasons);
  }
  return FailedPrecondition("the program stopped at waypoint {} of {}{}", waypoint, n, reasons);
}

StatusOr<RobotMotion> AbbRun::Finish() {
  const int n = static_cast<int>(plan_.commanded.size());
  StatusOr<std::string> text = client_->ReadFile(RapidLogFile(plan_.run));
  if (!text.ok()) {
    // No log: the program stopped before it opened it, or the link failed.
    return text.status().code() == StatusCode::kNotFound ? ExplainStop(0) : text.status();
  }
  StatusOr<RapidJointLog> log = ParseRapidJointLog(*text, plan_.run, n);
  if (!log.ok()) {
    return log.status();
  }
  if (!log->complete) {
    return ExplainStop(static_cast<int>(log->table.joints.size()));
  }
  RobotMotion motion;
  motion.measured = std::move(log->table);
  return motion;
}

void AbbRun::CleanUp() {
  if (!client_) {
    return;
  }
  // Stopped unless the controller says so (a slow or lost link included).
  StatusOr<std::string> execution = client_->ExecutionState();
  if (!execution.ok() || *execution != "stopped") {
    (void)client_->StopExecution();
  }
  if (loaded_) {
    (void)client_->UnloadModule(options_.task, kRapidModuleName);
  }
  if (mastership_) {
    (void)client_->ReleaseMastership();
  }
}

StatusOr<RobotMotion> AbbRun::Run(const std::string& program) {
  RwsClientOptions client;
  client.host = options_.host;
  client.port = options_.EffectivePort();
  client.user = options_.user;
  client.password = options_.password;
  client.robotware = options_.robotware;
  client.verify_tls = options_.verify_tls;
  client.timeout_s = options_.timeout_s;
  StatusOr<std::unique_ptr<RwsClient>> created = RwsClient::Create(client);
  if (!created.ok()) {
    return Fail(created.status());
  }
  client_ = std::move(created).value();
  if (Status s = CheckState(); !s.ok()) {
    return Fail(s);
  }
  Status s = Start(program);
  if (s.ok()) {
    s = WaitUntilStopped();
  }
  StatusOr<RobotMotion> motion = s.ok() ? Finish() : StatusOr<RobotMotion>(s);
  CleanUp();
  if (!motion.ok()) {
    return Fail(motion.status());
  }
  return motion;
}

}  // namespace

StatusOr<AbbOptions> AbbOptionsFromSettings(const DriverConfig& config) {
  AbbOptions options;
  for (const auto& [key, value] : config.settings) {
    const auto setter = Setters().find(key);
    if (setter == Setters().end()) {
      std::string known;
      for (const auto& entry : Setters()) {
        known += (known.empty() ? "" : ", ") + entry.first;
      }
      return InvalidArgument("robot.{}: unknown setting of the abb driver ({})", key, known);
    }
    if (Status s = setter->second(value, &options); !s.ok()) {
      return s;
    }
  }
  if (options.host.empty()) {
    return InvalidArgument("robot.host: the abb driver needs the controller's address");
  }
  if (!IsRapidZone(options.zone)) {
    return InvalidArgument("robot.zone: '{}' is not a RAPID zone (fine, z0, z1, z5, ... z200)",
                           options.zone);
  }
  if (options.task.empty() || options.trigger_output.empty()) {
    return InvalidArgument("robot.{}: empty", options.task.empty() ? "task" : "trigger_output");
  }
  return options;
}

StatusOr<std::unique_ptr<AbbRobotDriver>> AbbRobotDriver::Create(AbbOptions options,
                                                                 const CellModel& model,
                                                                 double speed) {
  StatusOr<CommandGuard> guard =
      CommandGuard::Create(model.rig.robot, options.speed_cap, options.limit_margin);
  if (!guard.ok()) {
    return guard.status();
  }
  return std::unique_ptr<AbbRobotDriver>(
      new AbbRobotDriver(std::move(options), std::move(guard).value(), speed));
}

std::string AbbRobotDriver::Address() const {
  return fmt::format("{}:{}", options_.host, options_.EffectivePort());
}

std::vector<AbbRobotDriver::Check> AbbRobotDriver::CheckCommand(const RunPlan& plan,
                                                                std::string* program) const {
  std::vector<Check> checks;
  checks.push_back({"command", guard_.CheckCommand(plan.commanded, speed_)});
  // VelSet's override scales every axis' speed: a joint move asks each
  // joint for at most speed x its velocity limit.
  const JointVector joint_speed = speed_ * guard_.limits().max_velocity;
  checks.push_back({"joint_speeds", guard_.CheckJointSpeeds(joint_speed)});
  RapidProgramSpec spec;
  spec.run = plan.run;
  spec.commanded = plan.commanded;
  spec.speed_override = speed_;
  spec.zone = options_.zone;
  spec.trigger_output = options_.trigger_output;
  spec.pulse_s = options_.pulse_ms / 1000.0;
  StatusOr<std::string> module = checks[0].status.ok() && checks[1].status.ok()
                                     ? GenerateRapidModule(spec)
                                     : StatusOr<std::string>(FailedPrecondition("not generated"));
  checks.push_back({"program", module.ok() ? Status::Ok() : module.status()});
  if (module.ok()) {
    *program = std::move(module).value();
  }
  return checks;
}

StatusOr<std::string> AbbRobotDriver::Program(const RunPlan& plan) const {
  std::string program;
  for (const Check& check : CheckCommand(plan, &program)) {
    if (!check.status.ok()) {
      return check.status;
    }
  }
  return program;
}

StatusOr<std::optional<RobotMotion>> AbbRobotDriver::Execute(const RunPlan& plan) {
  std::string program;
  for (const Check& check : CheckCommand(plan, &program)) {
    if (!check.status.ok()) {
      return check.status;
    }
  }
  AbbRun run(options_, Address(), plan);
  StatusOr<RobotMotion> motion = run.Run(program);
  if (!motion.ok()) {
    state_ = {DriverHealth::kFault, motion.status().message()};
    return motion.status();
  }
  state_ = DriverState::Ready();
  return std::optional<RobotMotion>(std::move(motion).value());
}

Status AbbRobotDriver::DryRun(const RunPlan& plan) const {
  std::string program;
  const std::vector<Check> checks = CheckCommand(plan, &program);
  nlohmann::ordered_json json = nlohmann::ordered_json::array();
  Status first_failure;
  for (const Check& check : checks) {
    json.push_back({{"check", check.name},
                    {"pass", check.status.ok()},
                    {"message", check.status.ok() ? "" : check.status.message()}});
    if (!check.status.ok() && first_failure.ok()) {
      first_failure = check.status;
    }
  }
  const std::filesystem::path dir(plan.run_dir);
  if (!program.empty()) {
    if (Status s = WriteFileAtomic((dir / "program.mod").string(), program); !s.ok()) {
      return s;
    }
  }
  if (Status s = WriteFileAtomic((dir / "command_checks.json").string(), json.dump(2) + "\n");
      !s.ok()) {
    return s;
  }
  return first_failure;
}

}  // namespace vilc
