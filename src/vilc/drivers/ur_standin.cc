#include "vilc/drivers/ur_standin.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <iterator>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <utility>

#include <fmt/format.h>

#include "vilc/drivers/ur_script.h"
#include "vilc/sim/simulated_cell.h"

namespace vilc {
namespace {

constexpr double kIdleFrequency = 125.0;  // Hz: the stream before any client asks
constexpr double kPollS = 0.02;           // s: how often idle loops look at `stopping_`
constexpr double kIoTimeoutS = 5.0;       // s: a client that reads nothing for this long is dropped
constexpr int kRegisters = 48;
constexpr int kJoints = 6;
// A joint speed may exceed the limit by this fraction (rounding of v in the program).
constexpr double kSpeedTolerance = 1e-9;

bool Readable(int fd, double timeout_s) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, static_cast<int>(timeout_s * 1000.0)) > 0;
}

// What one data package reports.
struct Snapshot {
  double timestamp = 0.0;
  std::array<double, 6> q{};
  uint64_t bits = 0;
  int32_t robot_mode = kUrRobotModeRunning;
  int32_t safety_mode = kUrSafetyModeNormal;
  uint32_t runtime_state = kUrRuntimeStopped;
  double speed_scaling = 1.0;
  std::array<int32_t, kRegisters> registers{};
};

// The type of an output variable the stand-in has, nullopt for NOT_FOUND.
std::optional<RtdeVariableType> OutputType(const std::string& name, bool e_series) {
  static const std::map<std::string, RtdeVariableType> types = {
      {"timestamp", RtdeVariableType::kDouble},
      {"actual_q", RtdeVariableType::kVector6d},
      {"target_q", RtdeVariableType::kVector6d},
      {"actual_digital_output_bits", RtdeVariableType::kUint64},
      {"robot_mode", RtdeVariableType::kInt32},
      {"safety_mode", RtdeVariableType::kInt32},
      {"runtime_state", RtdeVariableType::kUint32},
      {"speed_scaling", RtdeVariableType::kDouble},
      {"target_speed_fraction", RtdeVariableType::kDouble},
  };
  if (const auto found = types.find(name); found != types.end()) {
    return found->second;
  }
  const std::string prefix = "output_int_register_";
  if (name.rfind(prefix, 0) == 0 && name.size() > prefix.size() &&
      name.size() <= prefix.size() + 2 &&
      name.find_first_not_of("0123456789", prefix.size()) == std::string::npos) {
    const int n = std::stoi(name.substr(prefix.size()));
    if (n < (e_series ? kRegisters : kRegisters / 2)) {
      return RtdeVariableType::kInt32;
    }
  }
  return std::nullopt;
}

RtdeValue ValueOf(const std::string& name, RtdeVariableType type, const Snapshot& s) {
  RtdeValue v;
  v.type = type;
  if (name == "timestamp") {
    v.number = s.timestamp;
  } else if (name == "actual_q" || name == "target_q") {
    v.vector6d = s.q;
  } else if (name == "actual_digital_output_bits") {
    v.unsigned_integer = s.bits;
  } else if (name == "robot_mode") {
    v.signed_integer = s.robot_mode;
  } else if (name == "safety_mode") {
    v.signed_integer = s.safety_mode;
  } else if (name == "runtime_state") {
    v.unsigned_integer = s.runtime_state;
  } else if (name == "speed_scaling" || name == "target_speed_fraction") {
    v.number = s.speed_scaling;
  } else {
    v.signed_integer = s.registers[static_cast<size_t>(std::stoi(name.substr(20)))];
  }
  return v;
}

// One package of a running program, at time t from its start.
struct TimelineSample {
  double t = 0.0;
  JointVector q;
  int waypoint = -1;  // >= 0: the trigger instant of this waypoint
  std::vector<std::pair<int, int64_t>> writes;
};

struct Running {
  UrScriptProgram program;
  std::vector<TimelineSample> samples;
  size_t next = 0;
  double start_clock = 0.0;
  std::vector<double> trigger_times;
  double pulse_s = 0.0;
  int output = 0;
  bool slow = false;
  double delay_s = 0.0;
  uint64_t serial = 0;  // which program this is
};

// The RTDE state of one client connection.
struct RtdeSessionState {
  int id = 0;
  int protocol = 1;
  bool configured = false;
  bool started = false;
  std::vector<std::string> names;
  std::vector<RtdeVariableType> types;
  size_t message_cursor = 0;
};

class UrStandInImpl : public UrStandIn {
 public:
  UrStandInImpl(StandInOptions options, UrStandInConfig config)
      : options_(std::move(options)), config_(config), cells_(options_.scenario) {}
  ~UrStandInImpl() override { Stop(); }

  Status Start();
  std::string protocol() const override { return "ur"; }
  std::map<std::string, int> ports() const override { return ports_; }
  void Stop() override;
  int connections() const override { return connections_.load(); }
  std::optional<UrScriptProgram> last_program() const override {
    std::lock_guard<std::mutex> lock(m_);
    return last_program_;
  }

 private:
  Status Listen(const std::string& role, int port);
  void AcceptLoop(size_t index);
  void Serve(const std::string& role, UrTcpSocket socket);
  // Controller.
  void ControllerLoop();
  bool Step();
  bool Playing() const;
  void Pace(std::unique_lock<std::mutex>& lock, bool program_tick, double dt);
  bool FireFault(const TimelineSample& sample);
  void Message(const std::string& text, int level);
  void AbortProgram();
  void CloseAllConnections();
  // Programs.
  void LoadProgram(const std::string& text);
  Status CheckProgram(const UrScriptProgram& program) const;
  StatusOr<Running> Prepare(const UrScriptProgram& program, double frequency) const;
  // The cell that runs `program`: the scenario at the program's speed
  // override, with the profile its blend radii ask for.
  StatusOr<const SimulatedCell*> CellFor(const UrScriptProgram& program) const;
  // Sessions.
  void RtdeSession(const UrTcpSocket& socket);
  Status RtdeRequest(const UrTcpSocket& socket, RtdeSessionState* session);
  Status SetupOutputs(const UrTcpSocket& socket, const RtdePackage& request,
                      RtdeSessionState* session);
  Status StreamOne(const UrTcpSocket& socket, RtdeSessionState* session);
  void ScriptSession(const UrTcpSocket& socket);
  void DashboardSession(const UrTcpSocket& socket);
  std::string DashboardAnswer(const std::string& command);

  StandInOptions options_;
  UrStandInConfig config_;
  std::unique_ptr<SimulatedCell> cell_;
  // The cells of the programs' speed overrides and profiles.
  mutable StandInCells cells_;
  std::map<std::string, int> ports_;
  struct ListenSocket {
    std::string role;
    int fd = -1;
  };
  std::vector<ListenSocket> listeners_;
  std::vector<std::thread> accept_threads_;
  std::thread controller_;
  std::atomic<bool> stopping_{false};
  std::atomic<int> connections_{0};

  mutable std::mutex m_;
  std::condition_variable cv_;
  Snapshot state_;      // the controller now
  Snapshot published_;  // what the packages of tick_ report
  uint64_t tick_ = 0;
  double frequency_ = kIdleFrequency;
  std::optional<Running> running_;
  std::optional<UrScriptProgram> last_program_;
  std::string program_name_ = "<unnamed>";
  uint64_t program_serial_ = 0;
  std::vector<StandInFault> faults_;
  bool first_run_done_ = false;
  std::vector<RtdeTextMessage> messages_;
  std::map<int, uint64_t> streaming_;  // session id -> last tick sent
  int next_session_ = 0;
  std::set<int> open_fds_;
  struct SessionThread {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::vector<SessionThread> sessions_;
};

// ---------------------------------------------------------------- serving

Status UrStandInImpl::Listen(const std::string& role, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return IoError("UR stand-in: socket: {}", std::strerror(errno));
  }
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  if (::inet_pton(AF_INET, options_.host.c_str(), &address.sin_addr) != 1) {
    ::close(fd);
    return InvalidArgument("UR stand-in: host '{}' is not an IPv4 address", options_.host);
  }
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast)
  sockaddr* raw = reinterpret_cast<sockaddr*>(&address);
  if (::bind(fd, raw, sizeof(address)) != 0 || ::listen(fd, 8) != 0) {
    const std::string error = std::strerror(errno);
    ::close(fd);
    return IoError("UR stand-in: {} port {}:{}: {}", role, options_.host, port, error);
  }
  socklen_t size = sizeof(address);
  ::getsockname(fd, raw, &size);
  ports_[role] = ntohs(address.sin_port);
  listeners_.push_back({role, fd});
  return Status::Ok();
}

Status UrStandInImpl::Start() {
  StatusOr<std::unique_ptr<SimulatedCell>> cell =
      SimulatedCell::Create(options_.scenario, /*render=*/false);
  if (!cell.ok()) {
    return cell.status();
  }
  cell_ = std::move(cell).value();
  if (cell_->rig().robot.num_joints() != kJoints) {
    return InvalidArgument("UR stand-in: the scenario's robot has {} joints, a UR has 6",
                           cell_->rig().robot.num_joints());
  }
  faults_ = options_.faults;
  const JointVector& q0 = cell_->nominal_waypoints().front();
  std::copy(q0.data(), q0.data() + kJoints, state_.q.begin());
  published_ = state_;
  const char* roles[] = {"rtde", "script", "dashboard"};
  for (int i = 0; i < 3; ++i) {
    if (Status s = Listen(roles[i], options_.port == 0 ? 0 : options_.port + i); !s.ok()) {
      Stop();
      return s;
    }
  }
  controller_ = std::thread([this] { ControllerLoop(); });
  for (size_t i = 0; i < listeners_.size(); ++i) {
    accept_threads_.emplace_back([this, i] { AcceptLoop(i); });
  }
  return Status::Ok();
}

void UrStandInImpl::AcceptLoop(size_t index) {
  const ListenSocket listener = listeners_[index];
  while (!stopping_) {
    if (!Readable(listener.fd, kPollS)) {
      continue;
    }
    UrTcpSocket socket(::accept4(listener.fd, nullptr, nullptr, SOCK_CLOEXEC));
    if (!socket.is_open()) {
      continue;
    }
    ++connections_;
    std::vector<SessionThread> finished;
    std::unique_lock<std::mutex> lock(m_);
    // Threads of closed connections are joined here, so that a long serve
    // does not pile them up.
    const auto end = std::partition(sessions_.begin(), sessions_.end(),
                                    [](const SessionThread& s) { return !s.done->load(); });
    std::move(end, sessions_.end(), std::back_inserter(finished));
    sessions_.erase(end, sessions_.end());
    open_fds_.insert(socket.fd());
    auto done = std::make_shared<std::atomic<bool>>(false);
    sessions_.push_back(
        {std::thread([this, done, role = listener.role, s = std::move(socket)]() mutable {
           Serve(role, std::move(s));
           *done = true;
         }),
         done});
    lock.unlock();
    for (SessionThread& s : finished) {
      s.thread.join();
    }
  }
}

void UrStandInImpl::Serve(const std::string& role, UrTcpSocket socket) {
  if (role == "rtde") {
    RtdeSession(socket);
  } else if (role == "script") {
    ScriptSession(socket);
  } else {
    DashboardSession(socket);
  }
  std::lock_guard<std::mutex> lock(m_);
  open_fds_.erase(socket.fd());
  socket.Close();
}

void UrStandInImpl::Stop() {
  if (stopping_.exchange(true)) {
    return;
  }
  cv_.notify_all();
  for (std::thread& t : accept_threads_) {
    t.join();
  }
  CloseAllConnections();
  if (controller_.joinable()) {
    controller_.join();
  }
  std::vector<SessionThread> sessions;
  {
    std::lock_guard<std::mutex> lock(m_);
    sessions.swap(sessions_);
  }
  for (SessionThread& s : sessions) {
    s.thread.join();
  }
  for (const ListenSocket& l : listeners_) {
    ::close(l.fd);
  }
  listeners_.clear();
}

void UrStandInImpl::CloseAllConnections() {
  std::lock_guard<std::mutex> lock(m_);
  for (int fd : open_fds_) {
    ::shutdown(fd, SHUT_RDWR);
  }
}

// ---------------------------------------------------------------- controller

void UrStandInImpl::Message(const std::string& text, int level) {
  messages_.push_back({text, "Controller", level});
}

void UrStandInImpl::AbortProgram() {
  running_.reset();
  state_.runtime_state = kUrRuntimeStopped;
  state_.bits = 0;
}

// Applies the fault planned for this trigger, if any: true when the
// sample is not to be published now.
bool UrStandInImpl::FireFault(const TimelineSample& sample) {
  const int run = running_->program.run;
  for (auto it = faults_.begin(); it != faults_.end(); ++it) {
    const bool run_matches = it->run < 0 ? !first_run_done_ : it->run == run;
    if (!run_matches || it->waypoint != sample.waypoint) {
      continue;
    }
    const StandInFault fault = *it;
    faults_.erase(it);
    switch (fault.kind) {
      case StandInFaultKind::kSlow:
        // Held back: the controller loop delays this package and every later one.
        running_->slow = true;
        running_->delay_s = fault.delay_s;
        return true;
      case StandInFaultKind::kDropConnection:
        AbortProgram();
        for (int fd : open_fds_) {
          ::shutdown(fd, SHUT_RDWR);
        }
        return true;
      case StandInFaultKind::kControllerError:
        Message(fmt::format("{}: runtime error at waypoint {}: controller fault simulated by the "
                            "stand-in",
                            program_name_, sample.waypoint),
                1);
        AbortProgram();
        return true;
      case StandInFaultKind::kProtectiveStop:
        state_.safety_mode = kUrSafetyModeProtectiveStop;
        state_.runtime_state = kUrRuntimePaused;
        state_.bits = 0;
        Message("protective stop simulated by the stand-in", 1);
        return true;
    }
  }
  return false;
}

// One tick: the next package of the running program, or the robot at rest.
bool UrStandInImpl::Step() {
  if (!running_ || state_.runtime_state != kUrRuntimePlaying) {
    state_.timestamp += 1.0 / frequency_;
    return true;
  }
  const TimelineSample& sample = running_->samples[running_->next];
  if (sample.waypoint >= 0 && FireFault(sample)) {
    // A slow fault holds the package back; the others publish the stopped state.
    return !running_ || !running_->slow;
  }
  Running& r = *running_;
  state_.timestamp = r.start_clock + sample.t;
  std::copy(sample.q.data(), sample.q.data() + kJoints, state_.q.begin());
  bool on = false;
  for (double t : r.trigger_times) {
    on = on || (t <= sample.t && sample.t < t + r.pulse_s);
  }
  state_.bits = on ? (uint64_t{1} << r.output) : 0;
  for (const auto& [reg, value] : sample.writes) {
    state_.registers[static_cast<size_t>(reg)] = static_cast<int32_t>(value);
  }
  if (++r.next == r.samples.size()) {
    running_.reset();
    first_run_done_ = true;
    state_.runtime_state = kUrRuntimeStopped;
  }
  return true;
}

void UrStandInImpl::Pace(std::unique_lock<std::mutex>& lock, bool program_tick, double dt) {
  const auto interrupted = [this] { return stopping_.load(); };
  if (!program_tick) {
    cv_.wait_for(lock, std::chrono::duration<double>(1.0 / frequency_), interrupted);
    return;
  }
  if (options_.time_scale > 0.0) {
    cv_.wait_for(lock, std::chrono::duration<double>(dt * options_.time_scale), interrupted);
  }
  // Never ahead of the clients (a real controller would drop packages a slow
  // client misses; the stand-in waits, so that no trigger instant is lost):
  // until every streaming client has sent this tick.
  cv_.wait(lock, [this] {
    return stopping_.load() || std::all_of(streaming_.begin(), streaming_.end(),
                                           [this](const auto& s) { return s.second == tick_; });
  });
}

bool UrStandInImpl::Playing() const {
  return running_ && state_.runtime_state == kUrRuntimePlaying;
}

void UrStandInImpl::ControllerLoop() {
  std::unique_lock<std::mutex> lock(m_);
  while (!stopping_) {
    if (Playing() && running_->slow) {
      // A slow controller: the next package comes delay_s late (unless the
      // program is stopped meanwhile).
      const uint64_t serial = running_->serial;
      cv_.wait_for(lock, std::chrono::duration<double>(running_->delay_s),
                   [&] { return stopping_.load() || !Playing() || running_->serial != serial; });
      if (!Playing() || running_->serial != serial) {
        continue;
      }
    }
    const bool program_tick = Playing();
    const double before = state_.timestamp;
    if (!Step()) {
      continue;
    }
    published_ = state_;
    ++tick_;
    cv_.notify_all();
    Pace(lock, program_tick, state_.timestamp - before);
    // Let the sessions in when no client paces the program.
    lock.unlock();
    std::this_thread::yield();
    lock.lock();
  }
}

// ---------------------------------------------------------------- programs

Status UrStandInImpl::CheckProgram(const UrScriptProgram& p) const {
  if (!p.has_run) {
    return InvalidArgument("the program sets no vilc_run (the stand-in needs the run)");
  }
  if (p.moves.size() < 2 || p.pulses.size() != p.moves.size()) {
    return InvalidArgument(
        "{} moves and {} trigger pulses: the stand-in runs one pulse after "
        "each of at least 2 moves",
        p.moves.size(), p.pulses.size());
  }
  const JointVector& vmax = cell_->rig().robot.max_velocities();
  for (size_t i = 0; i < p.moves.size(); ++i) {
    const UrScriptPulse& pulse = p.pulses[i];
    if (pulse.after_move != static_cast<int>(i) || pulse.output != p.pulses[0].output ||
        pulse.length_s != p.pulses[0].length_s || !(pulse.length_s > 0.0)) {
      return InvalidArgument("line {}: pulse {} is not the trigger of move {} (output {}, {} s)",
                             pulse.line, i, i, p.pulses[0].output, p.pulses[0].length_s);
    }
    if (i == 0) {
      continue;
    }
    // movej: joint k moves at v * |dq_k| / max_j |dq_j|.
    const JointVector delta = (p.moves[i].q - p.moves[i - 1].q).cwiseAbs();
    const double lead = delta.maxCoeff();
    for (int k = 0; k < kJoints && lead > 0.0; ++k) {
      const double speed = p.moves[i].v * delta[k] / lead;
      if (speed > vmax[k] * (1.0 + kSpeedTolerance)) {
        return InvalidArgument("line {}: movej makes joint {} move at {} rad/s, above its limit {}",
                               p.moves[i].line, k + 1, speed, vmax[k]);
      }
    }
  }
  return Status::Ok();
}

// The speed override a program's movej speeds stand for: each move's v is
// the override times the largest leading-axis speed within every joint's
// limit (UrMoveSpeeds), so v / UrMoveSpeeds(override 1).v is the override,
// the same for every move (read to 1e-6, as a controller's speed slider).
StatusOr<int64_t> UrSpeedOverrideMicros(const UrScriptProgram& p, const JointVector& vmax) {
  std::vector<JointVector> commanded;
  for (const UrScriptMove& m : p.moves) {
    commanded.push_back(m.q);
  }
  const std::vector<UrMoveSpeed> full = UrMoveSpeeds(commanded, 1.0, vmax);
  int64_t micros = -1;
  for (size_t i = 0; i < p.moves.size(); ++i) {
    const int64_t here = std::llround(p.moves[i].v / full[i].v * 1e6);
    if (micros >= 0 && here != micros) {
      return InvalidArgument(
          "line {}: movej v = {} is speed override {:.6f}, the moves before it {:.6f}: the "
          "stand-in runs a program at one speed override",
          p.moves[i].line, p.moves[i].v, static_cast<double>(here) * 1e-6,
          static_cast<double>(micros) * 1e-6);
    }
    micros = here;
  }
  if (micros <= 0 || micros > 1'000'000) {
    return InvalidArgument("movej speeds of speed override {:.6f}: outside (0, 1]",
                           static_cast<double>(micros) * 1e-6);
  }
  return micros;
}

// Whether the blend radii ask to pass the waypoints on the fly: r = 0 at
// every interior waypoint stops at each (stop-and-go), r > 0 at every one
// passes them (fly-by); the last move stops.
StatusOr<bool> UrFliesBy(const UrScriptProgram& p) {
  const UrScriptMove& last = p.moves.back();
  if (last.r != 0.0) {
    return InvalidArgument("line {}: the last movej blends (r = {}): the run ends at rest",
                           last.line, last.r);
  }
  const bool blend = p.moves.size() > 2 && p.moves[1].r > 0.0;
  for (size_t i = 1; i + 1 < p.moves.size(); ++i) {
    if ((p.moves[i].r > 0.0) != blend) {
      return InvalidArgument(
          "line {}: r = {} where the moves before it have r {} 0: the stand-in runs a program "
          "either stop-and-go or fly-by",
          p.moves[i].line, p.moves[i].r, blend ? ">" : "=");
    }
  }
  return blend;
}

StatusOr<const SimulatedCell*> UrStandInImpl::CellFor(const UrScriptProgram& p) const {
  StatusOr<int64_t> micros = UrSpeedOverrideMicros(p, cell_->rig().robot.max_velocities());
  if (!micros.ok()) {
    return micros.status();
  }
  StatusOr<bool> fly_by = UrFliesBy(p);
  if (!fly_by.ok()) {
    return fly_by.status();
  }
  return cells_.For(static_cast<double>(*micros) / 1e6, *fly_by);
}

StatusOr<Running> UrStandInImpl::Prepare(const UrScriptProgram& p, double frequency) const {
  if (Status s = CheckProgram(p); !s.ok()) {
    return s;
  }
  std::vector<JointVector> commanded;
  for (const UrScriptMove& m : p.moves) {
    commanded.push_back(m.q);
  }
  StatusOr<const SimulatedCell*> cell = CellFor(p);
  if (!cell.ok()) {
    return cell.status();
  }
  StatusOr<JointTrajectory> trajectory = (*cell)->Plan(commanded);
  if (!trajectory.ok()) {
    return trajectory.status();
  }
  StatusOr<SimulatedRun> executed = (*cell)->Execute(commanded, p.run, RunRequest{.images = false});
  if (!executed.ok()) {
    return executed.status();
  }
  Running r;
  r.program = p;
  r.pulse_s = p.pulses[0].length_s;
  r.output = p.pulses[0].output;
  std::vector<TimelineSample> samples;
  for (size_t i = 0; i < executed->waypoints.size(); ++i) {
    const SimulatedWaypoint& w = executed->waypoints[i];
    r.trigger_times.push_back(w.time);
    samples.push_back({w.time, w.measured_joints, static_cast<int>(i), {}});
    const double end = std::min(w.time + r.pulse_s, trajectory->duration());
    samples.push_back({w.time + r.pulse_s, trajectory->Sample(end).position, -1, {}});
  }
  const double last = std::max(trajectory->duration(), r.trigger_times.back() + r.pulse_s);
  for (int k = 0; k / frequency <= last; ++k) {
    const double t = k / frequency;
    if (std::none_of(samples.begin(), samples.end(),
                     [t](const TimelineSample& s) { return s.t == t; })) {
      samples.push_back(
          {t, trajectory->Sample(std::min(t, trajectory->duration())).position, -1, {}});
    }
  }
  std::stable_sort(samples.begin(), samples.end(),
                   [](const TimelineSample& a, const TimelineSample& b) { return a.t < b.t; });
  // Register writes: before the first move at the start, after move i at its
  // trigger, after the last move at the end.
  for (const UrScriptRegisterWrite& w : p.register_writes) {
    const bool at_end = w.after_move == static_cast<int>(p.moves.size()) - 1;
    TimelineSample* target = &samples.front();
    if (at_end) {
      target = &samples.back();
    } else if (w.after_move >= 0) {
      target = &*std::find_if(samples.begin(), samples.end(),
                              [&](const TimelineSample& s) { return s.waypoint == w.after_move; });
    }
    target->writes.emplace_back(w.reg, w.value);
  }
  r.samples = std::move(samples);
  return r;
}

void UrStandInImpl::LoadProgram(const std::string& text) {
  StatusOr<UrScriptProgram> program = InterpretUrScript(text);
  std::unique_lock<std::mutex> lock(m_);
  if (!program.ok()) {
    Message("Compile error: " + program.status().message(), 0);
    return;
  }
  last_program_ = *program;
  if (state_.safety_mode != kUrSafetyModeNormal || state_.robot_mode != kUrRobotModeRunning) {
    Message(
        fmt::format("{}: cannot start the program: safety mode {}, robot mode {}", program->name,
                    UrSafetyModeName(state_.safety_mode), UrRobotModeName(state_.robot_mode)),
        1);
    return;
  }
  // A program received replaces the running one.
  AbortProgram();
  const double frequency = frequency_;
  lock.unlock();
  StatusOr<Running> running = Prepare(*program, frequency);
  lock.lock();
  if (!running.ok()) {
    Message(fmt::format("{}: runtime error: {}", program->name, running.status().message()), 0);
    return;
  }
  program_name_ = program->name;
  running_ = std::move(running).value();
  running_->serial = ++program_serial_;
  running_->start_clock = state_.timestamp + 1.0 / frequency_;
  state_.runtime_state = kUrRuntimePlaying;
  cv_.notify_all();
}

// ---------------------------------------------------------------- RTDE

Status UrStandInImpl::SetupOutputs(const UrTcpSocket& socket, const RtdePackage& request,
                                   RtdeSessionState* session) {
  RtdeReader r(request.payload);
  const double frequency = session->protocol >= 2 ? r.F64() : kIdleFrequency;
  const std::vector<std::string> names = SplitRtdeNames(r.Rest());
  const double max_frequency = config_.version.e_series() ? 500.0 : 125.0;
  std::string types;
  bool found_all = true;
  for (const std::string& name : names) {
    const std::optional<RtdeVariableType> type = OutputType(name, config_.version.e_series());
    if (!types.empty()) {
      types += ',';
    }
    types += type ? RtdeVariableTypeName(*type) : "NOT_FOUND";
    found_all = found_all && type.has_value();
    if (type) {
      session->types.push_back(*type);
    }
  }
  const bool valid = r.ok() && found_all && frequency > 0.0 && frequency <= max_frequency;
  session->configured = valid;
  session->names = valid ? names : std::vector<std::string>{};
  if (!valid) {
    session->types.clear();
  }
  if (valid) {
    std::lock_guard<std::mutex> lock(m_);
    frequency_ = std::max(frequency_ == kIdleFrequency ? 0.0 : frequency_, frequency);
  }
  RtdeWriter answer;
  if (session->protocol >= 2) {
    answer.U8(valid ? 1 : 0);
  }
  answer.Bytes(types);
  return socket.WriteAll(EncodeRtdePackage(RtdePackageType::kSetupOutputs, answer.data()),
                         kIoTimeoutS);
}

Status UrStandInImpl::RtdeRequest(const UrTcpSocket& socket, RtdeSessionState* session) {
  StatusOr<RtdePackage> request = ReadRtdePackage(socket, kIoTimeoutS);
  if (!request.ok()) {
    return request.status();
  }
  const auto reply = [&](RtdePackageType type, const std::string& payload) {
    return socket.WriteAll(EncodeRtdePackage(type, payload), kIoTimeoutS);
  };
  switch (static_cast<RtdePackageType>(request->type)) {
    case RtdePackageType::kRequestProtocolVersion: {
      const uint16_t version = RtdeReader(request->payload).U16();
      const bool accepted = version >= 1 && version <= config_.max_protocol;
      session->protocol = accepted ? version : session->protocol;
      return reply(RtdePackageType::kRequestProtocolVersion, RtdeWriter().U8(accepted).data());
    }
    case RtdePackageType::kGetUrControlVersion: {
      const UrControlVersion& v = config_.version;
      return reply(RtdePackageType::kGetUrControlVersion,
                   RtdeWriter().U32(v.major).U32(v.minor).U32(v.bugfix).U32(v.build).data());
    }
    case RtdePackageType::kSetupOutputs:
      return SetupOutputs(socket, *request, session);
    case RtdePackageType::kStart: {
      std::lock_guard<std::mutex> lock(m_);
      session->started = session->configured;
      if (session->started) {
        streaming_[session->id] = tick_;
        session->message_cursor = messages_.size();
      }
      return reply(RtdePackageType::kStart, RtdeWriter().U8(session->started).data());
    }
    case RtdePackageType::kPause: {
      std::lock_guard<std::mutex> lock(m_);
      session->started = false;
      streaming_.erase(session->id);
      cv_.notify_all();
      return reply(RtdePackageType::kPause, RtdeWriter().U8(1).data());
    }
    default:
      return reply(RtdePackageType::kTextMessage,
                   EncodeRtdeTextMessage(session->protocol,
                                         {fmt::format("RTDE: package type {} not supported",
                                                      static_cast<int>(request->type)),
                                          "RTDE", 2}));
  }
}

// Sends the pending text messages and the package of the latest tick.
Status UrStandInImpl::StreamOne(const UrTcpSocket& socket, RtdeSessionState* session) {
  std::unique_lock<std::mutex> lock(m_);
  cv_.wait_for(lock, std::chrono::duration<double>(kPollS),
               [&] { return stopping_.load() || streaming_[session->id] != tick_; });
  if (stopping_ || streaming_[session->id] == tick_) {
    return Status::Ok();
  }
  std::string out;
  for (; session->message_cursor < messages_.size(); ++session->message_cursor) {
    out += EncodeRtdePackage(
        RtdePackageType::kTextMessage,
        EncodeRtdeTextMessage(session->protocol, messages_[session->message_cursor]));
  }
  std::vector<RtdeValue> values;
  for (size_t i = 0; i < session->names.size(); ++i) {
    values.push_back(ValueOf(session->names[i], session->types[i], published_));
  }
  out += EncodeRtdePackage(RtdePackageType::kDataPackage,
                           EncodeRtdeData(session->protocol, 1, values));
  const uint64_t tick = tick_;
  lock.unlock();
  Status sent = socket.WriteAll(out, kIoTimeoutS);
  lock.lock();
  if (streaming_.count(session->id) != 0) {
    streaming_[session->id] = tick;
  }
  cv_.notify_all();
  return sent;
}

void UrStandInImpl::RtdeSession(const UrTcpSocket& socket) {
  RtdeSessionState session;
  {
    std::lock_guard<std::mutex> lock(m_);
    session.id = next_session_++;
  }
  while (!stopping_) {
    Status s = Status::Ok();
    if (Readable(socket.fd(), session.started ? 0.0 : kPollS)) {
      s = RtdeRequest(socket, &session);
    } else if (session.started) {
      s = StreamOne(socket, &session);
    }
    if (!s.ok()) {
      break;
    }
  }
  std::lock_guard<std::mutex> lock(m_);
  streaming_.erase(session.id);
  cv_.notify_all();
}

// ---------------------------------------------------------------- script and dashboard

void UrStandInImpl::ScriptSession(const UrTcpSocket& socket) {
  std::string text;
  while (!stopping_) {
    if (!Readable(socket.fd(), kPollS)) {
      continue;
    }
    char buffer[4096];
    const ssize_t n = ::recv(socket.fd(), buffer, sizeof(buffer), 0);
    if (n <= 0) {
      break;
    }
    text.append(buffer, static_cast<size_t>(n));
    // A program is complete at its unindented `end` line (the client may
    // keep the connection open); it runs at once, as on a controller.
    const size_t end = text.find("\nend\n");
    if (end != std::string::npos) {
      LoadProgram(text.substr(0, end + 5));
      text.erase(0, end + 5);
    }
  }
  if (!stopping_ && text.find_first_not_of(" \t\r\n") != std::string::npos) {
    LoadProgram(text);  // what came before the connection closed
  }
}

std::string UrStandInImpl::DashboardAnswer(const std::string& command) {
  std::lock_guard<std::mutex> lock(m_);
  if (command == "robotmode") {
    return "Robotmode: " + UrRobotModeName(state_.robot_mode);
  }
  if (command == "safetystatus" || command == "safetymode") {
    return (command == "safetystatus" ? "Safetystatus: " : "Safetymode: ") +
           UrSafetyModeName(state_.safety_mode);
  }
  if (command == "programState") {
    const char* state = state_.runtime_state == kUrRuntimePlaying  ? "PLAYING"
                        : state_.runtime_state == kUrRuntimePaused ? "PAUSED"
                                                                   : "STOPPED";
    return fmt::format("{} {}", state, program_name_);
  }
  if (command == "stop") {
    AbortProgram();
    cv_.notify_all();
    return "Stopped";
  }
  if (command == "unlock protective stop") {
    if (state_.safety_mode != kUrSafetyModeProtectiveStop) {
      return "Cannot unlock protective stop: the robot is not protective stopped";
    }
    state_.safety_mode = kUrSafetyModeNormal;
    return "Protective stop releasing";
  }
  if (command == "close safety popup") {
    return "closing safety popup";
  }
  if (command == "quit") {
    return "Disconnected";
  }
  return fmt::format("could not understand: '{}'", command);
}

void UrStandInImpl::DashboardSession(const UrTcpSocket& socket) {
  if (!socket.WriteAll("Connected: Universal Robots Dashboard Server\n", kIoTimeoutS).ok()) {
    return;
  }
  while (!stopping_) {
    if (!Readable(socket.fd(), kPollS)) {
      continue;
    }
    StatusOr<std::string> command = socket.ReadLine(kIoTimeoutS);
    if (!command.ok()) {
      return;
    }
    const std::string answer = DashboardAnswer(*command);
    if (!socket.WriteAll(answer + "\n", kIoTimeoutS).ok() || answer == "Disconnected") {
      return;
    }
  }
}

}  // namespace

StatusOr<std::unique_ptr<UrStandIn>> StartUrStandIn(const StandInOptions& options,
                                                    const UrStandInConfig& config) {
  auto standin = std::make_unique<UrStandInImpl>(options, config);
  if (Status s = standin->Start(); !s.ok()) {
    return s;
  }
  return std::unique_ptr<UrStandIn>(std::move(standin));
}

StatusOr<std::unique_ptr<ControllerStandIn>> StartUrStandIn(const StandInOptions& options) {
  StatusOr<std::unique_ptr<UrStandIn>> standin = StartUrStandIn(options, UrStandInConfig{});
  if (!standin.ok()) {
    return standin.status();
  }
  return std::unique_ptr<ControllerStandIn>(std::move(standin).value());
}

}  // namespace vilc
