#include "vilc/drivers/ur_driver.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/drivers/ur_rtde.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

using UrJson = nlohmann::ordered_json;
using UrClock = std::chrono::steady_clock;

constexpr int kUrJoints = 6;
constexpr double kCb3MaxFrequency = 125.0;
constexpr double kESeriesMaxFrequency = 500.0;
constexpr int kMaxPort = 65535;

// The output recipe, in this order (the end marker register is appended).
const std::vector<std::string> kUrRecipe = {
    "timestamp",     "actual_q",     "actual_digital_output_bits", "robot_mode", "safety_mode",
    "runtime_state", "speed_scaling"};

// One data package of the recipe.
struct UrSample {
  double timestamp = 0.0;
  JointVector q;
  uint64_t bits = 0;
  int robot_mode = 0;
  int safety_mode = 0;
  uint32_t runtime_state = 0;
  int done_register = 0;
};

UrClock::time_point UrAfter(double seconds) {
  return UrClock::now() +
         std::chrono::duration_cast<UrClock::duration>(std::chrono::duration<double>(seconds));
}

UrSample UrSampleOf(const std::vector<RtdeValue>& v) {
  UrSample s;
  s.timestamp = v[0].number;
  s.q = Eigen::Map<const Eigen::VectorXd>(v[1].vector6d.data(), kUrJoints);
  s.bits = v[2].unsigned_integer;
  s.robot_mode = v[3].signed_integer;
  s.safety_mode = v[4].signed_integer;
  s.runtime_state = static_cast<uint32_t>(v[5].unsigned_integer);
  s.done_register = v[7].signed_integer;
  return s;
}

Status UrParseNumber(const std::string& key, const std::string& text, double* value) {
  size_t used = 0;
  try {
    *value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(*value)) {
    return ParseError("robot: {} '{}' is not a number", key, text);
  }
  return Status::Ok();
}

Status UrParseInt(const std::string& key, const std::string& text, int* value) {
  double number = 0.0;
  if (Status s = UrParseNumber(key, text, &number); !s.ok()) {
    return s;
  }
  if (number != std::floor(number) || std::abs(number) > std::numeric_limits<int>::max()) {
    return InvalidArgument("robot: {} {} must be an integer", key, text);
  }
  *value = static_cast<int>(number);
  return Status::Ok();
}

std::string UrMessagesText(const std::vector<RtdeTextMessage>& messages) {
  std::string out;
  for (const RtdeTextMessage& m : messages) {
    out += fmt::format("{}controller message ({}): {}", out.empty() ? "" : "; ",
                       m.source.empty() ? "level " + std::to_string(m.level) : m.source, m.message);
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------- options

Status UrRobotOptions::Validate() const {
  if (host.empty()) {
    return InvalidArgument("robot: the ur driver needs a 'host' (the controller's address)");
  }
  for (const auto& [key, value] : {std::pair<const char*, int>{"port", port},
                                   {"script_port", script_port},
                                   {"dashboard_port", dashboard_port}}) {
    if (value < 1 || value > kMaxPort) {
      return InvalidArgument("robot: {} {} is not a TCP port", key, value);
    }
  }
  if (!(frequency > 0.0) || frequency > kESeriesMaxFrequency) {
    return InvalidArgument("robot: frequency {} Hz is outside (0, {}]", frequency,
                           kESeriesMaxFrequency);
  }
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s)) {
    return InvalidArgument("robot: timeout_s {} must be > 0", timeout_s);
  }
  if (!(run_timeout_s > 0.0) || !std::isfinite(run_timeout_s)) {
    return InvalidArgument("robot: run_timeout_s {} must be > 0", run_timeout_s);
  }
  if (!(speed_cap > 0.0) || speed_cap > 1.0) {
    return InvalidArgument("robot: speed_cap {} is outside (0, 1]", speed_cap);
  }
  if (!(limit_margin >= 0.0) || !std::isfinite(limit_margin)) {
    return InvalidArgument("robot: limit_margin {} must be >= 0", limit_margin);
  }
  if (Status s = script.Validate(); !s.ok()) {
    return InvalidArgument("robot: {}", s.message());
  }
  return Status::Ok();
}

StatusOr<UrRobotOptions> UrRobotOptionsFromSettings(const DriverConfig& config) {
  UrRobotOptions o;
  for (const auto& [key, value] : config.settings) {
    Status s = Status::Ok();
    double number = 0.0;
    if (key == "host") {
      o.host = value;
    } else if (key == "port" || key == "script_port" || key == "dashboard_port") {
      s = UrParseInt(key, value,
                     key == "port"          ? &o.port
                     : key == "script_port" ? &o.script_port
                                            : &o.dashboard_port);
    } else if (key == "trigger_output" || key == "done_register") {
      s = UrParseInt(key, value,
                     key == "trigger_output" ? &o.script.trigger_output : &o.script.done_register);
    } else if (key == "frequency" || key == "blend_radius" || key == "acceleration" ||
               key == "pulse_ms" || key == "speed_cap" || key == "limit_margin" ||
               key == "timeout_s" || key == "run_timeout_s") {
      s = UrParseNumber(key, value, &number);
      (key == "frequency"       ? o.frequency
       : key == "blend_radius"  ? o.script.blend_radius
       : key == "acceleration"  ? o.script.acceleration
       : key == "pulse_ms"      ? o.script.pulse_s
       : key == "speed_cap"     ? o.speed_cap
       : key == "limit_margin"  ? o.limit_margin
       : key == "run_timeout_s" ? o.run_timeout_s
                                : o.timeout_s) = key == "pulse_ms" ? number / 1000.0 : number;
    } else {
      s = InvalidArgument(
          "robot: the ur driver has no setting '{}' (host, port, script_port, dashboard_port, "
          "frequency, blend_radius, acceleration, trigger_output, pulse_ms, done_register, "
          "speed_cap, limit_margin, timeout_s, run_timeout_s)",
          key);
    }
    if (!s.ok()) {
      return s;
    }
  }
  if (Status s = o.Validate(); !s.ok()) {
    return s;
  }
  return o;
}

// ---------------------------------------------------------------- checks and program

UrRobotDriver::UrRobotDriver(UrRobotOptions options, const KinematicModel& robot, double speed)
    : options_(std::move(options)),
      guard_(CommandGuard::Create(robot, options_.speed_cap, options_.limit_margin)),
      max_velocity_(robot.max_velocities()),
      joints_(robot.num_joints()),
      speed_(speed) {}

std::string UrRobotDriver::Where() const {
  return fmt::format("UR controller {}:{}", options_.host, options_.port);
}

StatusOr<std::string> UrRobotDriver::Program(const RunPlan& plan,
                                             std::vector<UrCommandCheck>* checks) const {
  const auto check = [&](const std::string& name, const Status& s) {
    checks->push_back({name, s.ok(), s.ok() ? "ok" : s.message()});
    return s;
  };
  if (Status s =
          check("robot", guard_.ok() && joints_ == kUrJoints
                             ? Status::Ok()
                             : InvalidArgument("{}", guard_.ok() ? fmt::format("a UR has 6 joints, "
                                                                               "the model {}",
                                                                               joints_)
                                                                 : guard_.status().message()));
      !s.ok()) {
    return s;
  }
  if (Status s = check("speed override", guard_->CheckSpeed(speed_)); !s.ok()) {
    return s;
  }
  if (Status s = check("waypoints", guard_->CheckWaypoints(plan.commanded)); !s.ok()) {
    return s;
  }
  const std::vector<UrMoveSpeed> speeds = UrMoveSpeeds(plan.commanded, speed_, max_velocity_);
  for (size_t i = 0; i < speeds.size(); ++i) {
    Status s = guard_->CheckJointSpeeds(speeds[i].joint_speed);
    if (!s.ok()) {
      s = InvalidArgument("movej to waypoint {} (v = {} rad/s): {}", i, speeds[i].v, s.message());
    }
    const std::string name = fmt::format("joint speeds of the move to waypoint {}", i);
    if (!s.ok()) {
      return check(name, s);
    }
    checks->push_back(
        {name, true,
         speeds[i].leading_joint < 0
             ? fmt::format("v = {:.4f} rad/s for every joint (unknown start)", speeds[i].v)
             : fmt::format("v = {:.4f} rad/s, leading joint {}", speeds[i].v,
                           speeds[i].leading_joint + 1)});
  }
  return WriteUrScript(plan.commanded, plan.run, speeds, options_.script);
}

Status UrRobotDriver::DryRun(const RunPlan& plan) const {
  std::vector<UrCommandCheck> checks;
  StatusOr<std::string> program = Program(plan, &checks);
  UrJson list = UrJson::array();
  for (const UrCommandCheck& c : checks) {
    list.push_back({{"check", c.name}, {"passed", c.passed}, {"message", c.message}});
  }
  const UrJson report = {{"driver", "ur"},
                         {"run", plan.run},
                         {"speed_override", speed_},
                         {"passed", program.ok()},
                         {"checks", list}};
  std::error_code error;
  std::filesystem::create_directories(plan.run_dir, error);
  const std::filesystem::path dir(plan.run_dir);
  if (program.ok()) {
    if (Status s = WriteFileAtomic((dir / "program.script").string(), *program); !s.ok()) {
      return s;
    }
  }
  if (Status s = WriteFileAtomic((dir / "command_checks.json").string(), report.dump(2) + "\n");
      !s.ok()) {
    return s;
  }
  return program.ok() ? Status::Ok() : program.status();
}

// ---------------------------------------------------------------- execution

Status UrRobotDriver::Fail(const Status& cause, bool stop_program) {
  std::string message = fmt::format("{}: {}", Where(), cause.message());
  if (stop_program) {
    StatusOr<UrDashboardClient> dashboard =
        UrDashboardClient::Connect(options_.host, options_.dashboard_port, options_.timeout_s);
    const Status stopped = dashboard.ok() ? dashboard->StopProgram() : dashboard.status();
    message += stopped.ok() ? "; the program was stopped over the dashboard"
                            : fmt::format(
                                  "; stopping the program over the dashboard failed ({}): "
                                  "it may still be running",
                                  stopped.message());
  }
  state_ = {DriverHealth::kFault, message};
  return Status(cause.code(), message);
}

// One run on the controller: the RTDE link, the program, the recording.
class UrRobotDriver::Session {
 public:
  Session(UrRobotDriver* driver, const RunPlan& plan) : d_(*driver), plan_(plan) {}

  // Connects and checks the robot; a failure leaves nothing running.
  Status Open();
  // Sends the program and records until it ends.
  Status Run(const std::string& program);
  RobotMotion TakeMotion() { return std::move(motion_); }
  bool program_sent() const { return program_sent_; }
  void Close();

 private:
  Status Receive(UrSample* sample);
  Status CheckSafety(const UrSample& s) const;
  Status Record(const UrSample& s);
  std::string Reached() const {
    if (!playing_) {
      return "before the program started";
    }
    return fmt::format("at waypoint {} ({} of {} waypoints reached)", reached(), reached(),
                       plan_.commanded.size());
  }
  int reached() const { return static_cast<int>(motion_.measured.joints.size()); }

  UrRobotDriver& d_;
  const RunPlan& plan_;
  std::optional<RtdeClient> rtde_;
  std::vector<RtdeTextMessage> errors_;
  RobotMotion motion_;
  bool program_sent_ = false;
  bool playing_ = false;
  bool trigger_on_ = false;
  double t0_ = 0.0;
};

Status UrRobotDriver::Session::Open() {
  const UrRobotOptions& o = d_.options_;
  StatusOr<RtdeClient> rtde = RtdeClient::Connect(o.host, o.port, o.timeout_s);
  if (!rtde.ok()) {
    return IoError("RTDE: {}", rtde.status().message());
  }
  rtde_.emplace(std::move(rtde).value());
  if (Status s = rtde_->NegotiateProtocol(); !s.ok()) {
    return s;
  }
  StatusOr<UrControlVersion> version = rtde_->GetControllerVersion();
  if (!version.ok()) {
    return version.status();
  }
  const double max_frequency = version->e_series() ? kESeriesMaxFrequency : kCb3MaxFrequency;
  if (o.frequency > max_frequency) {
    return InvalidArgument("frequency {} Hz is above the {} Hz of a {} controller (version {})",
                           o.frequency, max_frequency, version->e_series() ? "e-Series" : "CB3",
                           version->ToString());
  }
  std::vector<std::string> recipe = kUrRecipe;
  recipe.push_back(fmt::format("output_int_register_{}", o.script.done_register));
  if (Status s = rtde_->SetupOutputs(o.frequency, recipe); !s.ok()) {
    return s;
  }
  if (Status s = rtde_->Start(); !s.ok()) {
    return s;
  }
  UrSample first;
  if (Status s = Receive(&first); !s.ok()) {
    return s;
  }
  if (Status s = CheckSafety(first); !s.ok()) {
    return s;
  }
  if (first.runtime_state != kUrRuntimeStopped) {
    return FailedPrecondition("a program is {} on the controller: stop it first",
                              UrRuntimeStateName(static_cast<int>(first.runtime_state)));
  }
  return Status::Ok();
}

Status UrRobotDriver::Session::Receive(UrSample* sample) {
  StatusOr<std::vector<RtdeValue>> values = rtde_->Receive(d_.options_.timeout_s);
  for (RtdeTextMessage& m : rtde_->TakeMessages()) {
    if (m.level <= 1) {  // exception or error
      errors_.push_back(std::move(m));
    }
  }
  if (!values.ok()) {
    if (values.status().message().rfind("timeout", 0) == 0) {
      return IoError("timeout {}: no RTDE data package for {} s", Reached(), d_.options_.timeout_s);
    }
    return IoError("RTDE connection lost {}: {}", Reached(), values.status().message());
  }
  *sample = UrSampleOf(*values);
  return Status::Ok();
}

Status UrRobotDriver::Session::CheckSafety(const UrSample& s) const {
  if (s.safety_mode == kUrSafetyModeProtectiveStop) {
    return FailedPrecondition(
        "protective stop {}: safety mode PROTECTIVE_STOP; inspect the cell, then unlock it on "
        "the teach pendant or with the dashboard's 'unlock protective stop' (vilc never unlocks "
        "it)",
        Reached());
  }
  if (s.safety_mode != kUrSafetyModeNormal && s.safety_mode != kUrSafetyModeReduced) {
    return FailedPrecondition("safety stop {}: safety mode {}", Reached(),
                              UrSafetyModeName(s.safety_mode));
  }
  if (s.robot_mode != kUrRobotModeRunning) {
    return FailedPrecondition("the robot is not running {}: robot mode {}", Reached(),
                              UrRobotModeName(s.robot_mode));
  }
  return Status::Ok();
}

// Records a rising edge of the trigger output as the next waypoint reached.
Status UrRobotDriver::Session::Record(const UrSample& s) {
  const bool on = ((s.bits >> d_.options_.script.trigger_output) & 1U) != 0;
  const bool rising = on && !trigger_on_;
  trigger_on_ = on;
  if (!rising) {
    return Status::Ok();
  }
  if (reached() >= static_cast<int>(plan_.commanded.size())) {
    return FailedPrecondition("more trigger pulses than the {} waypoints", plan_.commanded.size());
  }
  motion_.measured.joints.push_back(s.q);
  motion_.measured.times.push_back(s.timestamp - t0_);
  if (Status n = d_.NotifyWaypointReached(reached() - 1); !n.ok()) {
    return Status(n.code(),
                  fmt::format("run {}: waypoint {}: {}", plan_.run, reached() - 1, n.message()));
  }
  return Status::Ok();
}

Status UrRobotDriver::Session::Run(const std::string& program) {
  const UrRobotOptions& o = d_.options_;
  if (Status s = SendUrScript(o.host, o.script_port, program, o.timeout_s); !s.ok()) {
    return s;
  }
  program_sent_ = true;
  const UrClock::time_point start_deadline = UrAfter(o.timeout_s);
  const UrClock::time_point run_deadline = UrAfter(o.run_timeout_s);
  const std::string name = UrProgramName(plan_.run);
  while (true) {
    UrSample s;
    if (Status r = Receive(&s); !r.ok()) {
      return r;
    }
    if (UrClock::now() > run_deadline) {
      return IoError("the run did not end within run_timeout_s = {} s {}", o.run_timeout_s,
                     Reached());
    }
    if (Status r = CheckSafety(s); !r.ok()) {
      return r;
    }
    if (!playing_) {
      if (!errors_.empty() || UrClock::now() > start_deadline) {
        return FailedPrecondition("the controller did not start {} within {} s{}{}", name,
                                  o.timeout_s, errors_.empty() ? "" : ": ",
                                  UrMessagesText(errors_));
      }
      if (s.runtime_state != kUrRuntimePlaying) {
        continue;
      }
      playing_ = true;
      t0_ = s.timestamp;  // time 0 of the run: its first package
    }
    if (Status r = Record(s); !r.ok()) {
      return r;
    }
    if (s.runtime_state == kUrRuntimeStopped) {
      if (s.done_register != UrDoneMarker(plan_.run)) {
        return FailedPrecondition("program {} stopped {} without its end marker{}{}", name,
                                  Reached(), errors_.empty() ? "" : ": ", UrMessagesText(errors_));
      }
      if (reached() != static_cast<int>(plan_.commanded.size())) {
        return FailedPrecondition("program {} ended after {} trigger pulses for {} waypoints", name,
                                  reached(), plan_.commanded.size());
      }
      return Status::Ok();
    }
    if (s.runtime_state == kUrRuntimePaused) {
      return FailedPrecondition("program {} paused {}", name, Reached());
    }
  }
}

void UrRobotDriver::Session::Close() {
  if (rtde_) {
    (void)rtde_->Pause();
    rtde_->Close();
  }
}

StatusOr<std::optional<RobotMotion>> UrRobotDriver::Execute(const RunPlan& plan) {
  std::vector<UrCommandCheck> checks;
  StatusOr<std::string> program = Program(plan, &checks);
  if (!program.ok()) {
    return program.status();  // refused before anything is sent
  }
  Session session(this, plan);
  if (Status s = session.Open(); !s.ok()) {
    session.Close();
    return Fail(s, false);
  }
  state_ = DriverState::Ready();
  if (Status s = session.Run(*program); !s.ok()) {
    session.Close();
    return Fail(s, session.program_sent());
  }
  session.Close();
  state_ = DriverState::Ready();
  return std::optional<RobotMotion>(session.TakeMotion());
}

}  // namespace vilc
