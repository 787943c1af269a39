#include "vilc/drivers/abb_standin.h"

#include <httplib.h>
#include <openssl/evp.h>
#include <openssl/x509.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/drivers/abb_digest.h"
#include "vilc/sim/simulated_cell.h"

namespace vilc {
namespace {

using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

// How long RWS stays down after a dropped link (wall s), and how long an
// idle keep-alive connection is kept (s): stopping the server waits for it.
constexpr double kDropDownS = 0.2;
constexpr time_t kKeepAliveS = 1;
constexpr size_t kElogPage = 20;
constexpr const char* kTask = "T_ROB1";
constexpr const char* kSessionCookie = "-http-session-";
// Event log codes (RobotWare's numbering: 2xxxx system, 4xxxx RAPID). The
// texts are the stand-in's.
constexpr int kElogLoadError = 40192;
constexpr int kElogExecutionError = 40223;
constexpr int kElogProtectiveStop = 20205;
constexpr int kElogWaitTimeout = 41617;
constexpr int kElogInfo = 1;
constexpr int kElogWarning = 2;
constexpr int kElogError = 3;

std::string StateBody(const std::string& type, const std::string& field, const std::string& value) {
  Json state = {{"_type", type}, {"_title", field}, {field, value}};
  return Json{{"_embedded", {{"_state", Json::array({state})}}}}.dump();
}

void Reject(httplib::Response& res, int code, const std::string& message) {
  res.status = code;
  res.set_content(Json{{"status", {{"code", -1073445859}, {"msg", message}}}}.dump(),
                  "application/json");
}

std::string Param(const httplib::Request& req, const char* key) {
  return req.has_param(key) ? req.get_param_value(key) : "";
}

// RWS' `?action=start`, RWS 2's `/start`.
std::string ActionOf(const httplib::Request& req) {
  if (req.has_param("action")) {
    return req.get_param_value("action");
  }
  return req.path.substr(req.path.rfind('/') + 1);
}

bool IsUnder(const httplib::Request& req, const char* path) { return req.path.rfind(path, 0) == 0; }

// RWS 2 serves HTTPS: a self-signed certificate made at start (EC P-256,
// a day long), which a client checking certificates refuses.
bool MakeCertificate(X509** cert, EVP_PKEY** key) {
  *key = EVP_EC_gen("P-256");
  *cert = X509_new();
  if (*key == nullptr || *cert == nullptr) {
    return false;
  }
  constexpr long kValidS = 86400;
  X509_set_version(*cert, 2);
  ASN1_INTEGER_set(X509_get_serialNumber(*cert), 1);
  X509_gmtime_adj(X509_getm_notBefore(*cert), 0);
  X509_gmtime_adj(X509_getm_notAfter(*cert), kValidS);
  X509_set_pubkey(*cert, *key);
  X509_NAME* name = X509_get_subject_name(*cert);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>("vilc ABB stand-in"), -1, -1,
                             0);
  X509_set_issuer_name(*cert, name);
  return X509_sign(*cert, *key, EVP_sha256()) > 0;
}

std::string Base64(const std::string& text) {
  std::string out(4 * ((text.size() + 2) / 3) + 1, '\0');
  const int size = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()),
                                   reinterpret_cast<const unsigned char*>(text.data()),
                                   static_cast<int>(text.size()));
  out.resize(static_cast<size_t>(size));
  return out;
}

std::string SessionOf(const httplib::Request& req) {
  const std::string cookies = req.get_header_value("Cookie");
  const std::string key = std::string(kSessionCookie) + "=";
  const size_t at = cookies.find(key);
  if (at == std::string::npos) {
    return "";
  }
  const size_t end = cookies.find(';', at);
  return cookies.substr(at + key.size(), end == std::string::npos ? end : end - at - key.size());
}

// The zone of the program's timed moves: the stand-in's cell runs one
// profile, so every move but the last (which ends at rest) has the same.
StatusOr<std::string> ProgramZone(const RapidProgram& program) {
  std::vector<const RapidStep*> moves;
  for (const RapidStep& step : program.steps) {
    if (step.kind == RapidStep::Kind::kTriggMove) {
      moves.push_back(&step);
    }
  }
  if (moves.empty() || moves.back()->zone != "fine") {
    return ParseError("the stand-in's last TriggJ ends at rest (fine)");
  }
  for (size_t i = 1; i + 1 < moves.size(); ++i) {
    if (moves[i]->zone != moves[0]->zone) {
      return ParseError("line {}: zone {}, the stand-in runs every move with zone {}",
                        moves[i]->line, moves[i]->zone, moves[0]->zone);
    }
  }
  return moves.size() == 1 ? std::string("fine") : moves[0]->zone;
}

struct ElogMessage {
  int sequence = 0;
  int type = kElogInfo;
  int code = 0;
  std::string title;
  std::string description;
};

class AbbStandInImpl : public AbbStandIn {
 public:
  AbbStandInImpl(StandInOptions options, int robotware)
      : options_(std::move(options)), robotware_(robotware), cells_(options_.scenario) {
    faults_fired_.assign(options_.faults.size(), false);
  }
  ~AbbStandInImpl() override {
    Stop();
    X509_free(cert_);
    EVP_PKEY_free(key_);
  }

  Status Serve();
  std::map<std::string, int> ports() const override { return {{"rws", port_}}; }
  void Stop() override;

  void SetOperatingMode(const std::string& opmode) override {
    std::lock_guard lock(mutex_);
    opmode_ = opmode;
  }
  void SetControllerState(const std::string& ctrlstate) override {
    std::lock_guard lock(mutex_);
    ctrlstate_ = ctrlstate;
  }
  int requests() const override { return requests_; }
  std::optional<RapidProgram> last_program() const override {
    std::lock_guard lock(mutex_);
    return last_program_;
  }
  std::vector<std::pair<int, double>> trigger_edges() const override {
    std::lock_guard lock(mutex_);
    return edges_;
  }
  bool WaitServing(double timeout_s) const override;

 private:
  // The program's execution, on its own thread.
  struct Execution {
    RapidProgram program;
    std::vector<StandInFault> faults;
    SimulatedRun run;
    Clock::time_point start = Clock::now();
    int current = -1;  // the waypoint the robot is at
    int counter = 0;   // log lines
    bool output_high = false;
  };

  bool StartServer();
  void StopServer();
  void Register(httplib::Server& server);
  httplib::Server::HandlerResponse PreRoute(const httplib::Request& req, httplib::Response& res);
  bool Authorize(const httplib::Request& req, httplib::Response& res);
  void Challenge(httplib::Response& res, bool stale);
  void AddElog(int type, int code, const std::string& title, const std::string& description);
  bool HasMastership(const httplib::Request& req, httplib::Response& res) const;

  void Panel(const httplib::Request& req, httplib::Response& res);
  void Mastership(const httplib::Request& req, httplib::Response& res);
  void Files(const httplib::Request& req, httplib::Response& res);
  void Task(const httplib::Request& req, httplib::Response& res);
  void LoadModule(const httplib::Request& req, httplib::Response& res);
  void ExecutionAction(const httplib::Request& req, httplib::Response& res);
  void StartProgram(httplib::Response& res);
  void ElogAnswer(httplib::Response& res);

  StatusOr<const SimulatedCell*> CellFor(const RapidProgram& program);
  void RunProgram(Execution execution);
  bool RunStep(const RapidStep& step, Execution& e);
  // The robot reaches waypoint `k`: paced, stopped or faulted here.
  bool Reach(int k, Execution& e);
  bool Fault(const StandInFault& fault, int k, Execution& e);
  void DropLink();
  void EndProgram(int type, int code, const std::string& title, const std::string& description);
  void AppendLog(const std::string& file, const std::string& text) {
    std::lock_guard lock(mutex_);
    files_[file] += text;
  }

  StandInOptions options_;
  int robotware_ = 6;
  X509* cert_ = nullptr;  // RobotWare 7's
  EVP_PKEY* key_ = nullptr;
  int port_ = 0;
  std::mutex server_mutex_;
  std::unique_ptr<httplib::Server> server_;
  std::thread listen_thread_;
  std::atomic<bool> stopping_{false};
  std::atomic<int> requests_{0};

  mutable std::mutex mutex_;  // everything below
  std::condition_variable wake_;
  std::string opmode_ = "AUTO";
  std::string ctrlstate_ = "motoron";
  std::string execution_ = "stopped";
  bool serving_ = false;
  bool stop_requested_ = false;
  double slow_delay_s_ = 0.0;
  std::set<std::string> sessions_;
  std::set<std::string> nonces_;
  int next_id_ = 1;
  std::string master_;  // the session holding mastership
  bool has_master_ = false;
  std::map<std::string, std::string> files_;
  std::optional<RapidProgram> loaded_;
  bool pp_set_ = false;
  std::optional<RapidProgram> last_program_;
  std::vector<std::pair<int, double>> edges_;
  std::vector<ElogMessage> elog_;
  std::vector<bool> faults_fired_;
  int starts_ = 0;

  std::mutex executor_mutex_;
  std::thread executor_;
  StandInCells cells_;
};

Status AbbStandInImpl::Serve() {
  if (robotware_ != 6 && robotware_ != 7) {
    return InvalidArgument("ABB stand-in: robotware {} is not 6 or 7", robotware_);
  }
  if (robotware_ == 7 && !MakeCertificate(&cert_, &key_)) {
    return IoError("ABB stand-in: OpenSSL could not make a certificate");
  }
  if (!StartServer()) {
    return IoError("ABB stand-in: cannot listen on {}:{}", options_.host, options_.port);
  }
  return Status::Ok();
}

bool AbbStandInImpl::StartServer() {
  std::lock_guard lock(server_mutex_);
  std::unique_ptr<httplib::Server> server = robotware_ == 7
                                                ? std::make_unique<httplib::SSLServer>(cert_, key_)
                                                : std::make_unique<httplib::Server>();
  server->set_keep_alive_timeout(kKeepAliveS);
  Register(*server);
  if (port_ == 0) {
    port_ = options_.port == 0
                ? server->bind_to_any_port(options_.host)
                : (server->bind_to_port(options_.host, options_.port) ? options_.port : -1);
    if (port_ <= 0) {
      port_ = 0;
      return false;
    }
  } else if (!server->bind_to_port(options_.host, port_)) {
    return false;
  }
  server_ = std::move(server);
  httplib::Server* serving = server_.get();
  listen_thread_ = std::thread([serving] { serving->listen_after_bind(); });
  // stop() before the accept loop runs would be lost: wait for it.
  while (!serving->is_running()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::lock_guard state(mutex_);
  serving_ = true;
  return true;
}

void AbbStandInImpl::StopServer() {
  std::lock_guard lock(server_mutex_);
  {
    std::lock_guard state(mutex_);
    serving_ = false;
  }
  if (server_) {
    server_->stop();
  }
  if (listen_thread_.joinable()) {
    listen_thread_.join();
  }
  server_.reset();
}

void AbbStandInImpl::Stop() {
  stopping_ = true;
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  wake_.notify_all();
  {
    std::lock_guard lock(executor_mutex_);
    if (executor_.joinable()) {
      executor_.join();
    }
  }
  StopServer();
}

bool AbbStandInImpl::WaitServing(double timeout_s) const {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  std::unique_lock lock(mutex_);
  while (!(serving_ && execution_ == "stopped")) {
    if (Clock::now() > deadline) {
      return false;
    }
    lock.unlock();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    lock.lock();
  }
  return true;
}

void AbbStandInImpl::Register(httplib::Server& server) {
  server.set_pre_routing_handler(
      [this](const httplib::Request& req, httplib::Response& res) { return PreRoute(req, res); });
  auto bind = [this](void (AbbStandInImpl::*handler)(const httplib::Request&, httplib::Response&)) {
    return [this, handler](const httplib::Request& req, httplib::Response& res) {
      (this->*handler)(req, res);
    };
  };
  server.Get("/rw/panel/(ctrlstate|ctrl-state|opmode|speedratio)", bind(&AbbStandInImpl::Panel));
  server.Get("/rw/rapid/execution", bind(&AbbStandInImpl::Panel));
  if (robotware_ == 7) {
    server.Post("/rw/rapid/execution/(start|stop|resetpp)", bind(&AbbStandInImpl::ExecutionAction));
    server.Post("/rw/mastership/(request|release)", bind(&AbbStandInImpl::Mastership));
    server.Post(R"(/rw/rapid/tasks/(\w+)/(loadmod|unloadmod))", bind(&AbbStandInImpl::Task));
  } else {
    server.Post("/rw/rapid/execution", bind(&AbbStandInImpl::ExecutionAction));
    server.Post("/rw/mastership", bind(&AbbStandInImpl::Mastership));
    server.Post(R"(/rw/rapid/tasks/(\w+))", bind(&AbbStandInImpl::Task));
  }
  server.Get(R"(/fileservice/\$HOME/([\w.]+))", bind(&AbbStandInImpl::Files));
  server.Put(R"(/fileservice/\$HOME/([\w.]+))", bind(&AbbStandInImpl::Files));
  server.Delete(R"(/fileservice/\$HOME/([\w.]+))", bind(&AbbStandInImpl::Files));
  server.Get("/rw/elog/0",
             [this](const httplib::Request&, httplib::Response& res) { ElogAnswer(res); });
}

httplib::Server::HandlerResponse AbbStandInImpl::PreRoute(const httplib::Request& req,
                                                          httplib::Response& res) {
  ++requests_;
  double delay_s = 0.0;
  {
    std::lock_guard lock(mutex_);
    delay_s = slow_delay_s_;
    const std::string action = ActionOf(req);
    if ((IsUnder(req, "/rw/rapid/execution") && action == "stop") ||
        (IsUnder(req, "/rw/mastership") && action == "release")) {
      slow_delay_s_ = 0.0;  // the client gave up on this run
    }
  }
  if (delay_s > 0.0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
  }
  std::lock_guard lock(mutex_);
  return Authorize(req, res) ? httplib::Server::HandlerResponse::Unhandled
                             : httplib::Server::HandlerResponse::Handled;
}

void AbbStandInImpl::Challenge(httplib::Response& res, bool stale) {
  const std::string nonce =
      Md5Hex(fmt::format("{}:{}:{}", next_id_++, port_, Clock::now().time_since_epoch().count()));
  nonces_.insert(nonce);
  res.status = 401;
  res.set_header("WWW-Authenticate",
                 fmt::format("Digest realm=\"{}\", domain=\"/\", qop=\"auth\", nonce=\"{}\", "
                             "algorithm=MD5, stale={}",
                             kRwsRealm, nonce, stale ? "TRUE" : "FALSE"));
  res.set_header("Connection", "close");
  res.set_content("", "text/plain");
}

// RobotWare 6: a session cookie from an earlier answer, or a digest answer
// (RFC 2617, qop=auth) to one of our nonces, which opens a session.
bool AbbStandInImpl::Authorize(const httplib::Request& req, httplib::Response& res) {
  if (sessions_.count(SessionOf(req)) != 0) {
    return true;
  }
  if (robotware_ == 7) {
    // RobotWare 7: basic authentication (over TLS).
    if (req.get_header_value("Authorization") !=
        "Basic " + Base64(options_.user + ":" + options_.password)) {
      res.status = 401;
      res.set_header("WWW-Authenticate", fmt::format("Basic realm=\"{}\"", kRwsRealm));
      res.set_header("Connection", "close");
      return false;
    }
    const std::string session = Md5Hex(fmt::format("session:{}:{}", next_id_++, port_));
    sessions_.insert(session);
    res.set_header("Set-Cookie", fmt::format("{}={}; Path=/; HttpOnly", kSessionCookie, session));
    return true;
  }
  std::map<std::string, std::string> auth =
      ParseDigestAuthorization(req.get_header_value("Authorization"));
  if (auth.empty()) {
    Challenge(res, false);
    return false;
  }
  if (nonces_.count(auth["nonce"]) == 0) {
    Challenge(res, true);
    return false;
  }
  const std::string expected =
      DigestResponse({options_.user, kRwsRealm, options_.password, req.method, auth["uri"],
                      auth["nonce"], auth["nc"], auth["cnonce"], auth["qop"]});
  if (auth["username"] != options_.user || auth["realm"] != kRwsRealm ||
      (!req.target.empty() && auth["uri"] != req.target) || auth["response"] != expected) {
    Challenge(res, false);
    return false;
  }
  const std::string session = Md5Hex(fmt::format("session:{}:{}", next_id_++, port_));
  sessions_.insert(session);
  res.set_header("Set-Cookie", fmt::format("{}={}; Path=/; HttpOnly", kSessionCookie, session));
  return true;
}

void AbbStandInImpl::AddElog(int type, int code, const std::string& title,
                             const std::string& description) {
  const int sequence = elog_.empty() ? 1 : elog_.back().sequence + 1;
  elog_.push_back({sequence, type, code, title, description});
}

bool AbbStandInImpl::HasMastership(const httplib::Request& req, httplib::Response& res) const {
  if (!has_master_ || master_ != SessionOf(req)) {
    Reject(res, 403, "Operation rejected: the client does not hold mastership");
    return false;
  }
  return true;
}

void AbbStandInImpl::Panel(const httplib::Request& req, httplib::Response& res) {
  std::lock_guard lock(mutex_);
  if (req.path == "/rw/rapid/execution") {
    res.set_content(StateBody("rap-execution", "ctrlexecstate", execution_), "application/json");
  } else if (req.path == "/rw/panel/ctrlstate" || req.path == "/rw/panel/ctrl-state") {
    res.set_content(StateBody("pnl-ctrlstate", "ctrlstate", ctrlstate_), "application/json");
  } else if (req.path == "/rw/panel/opmode") {
    res.set_content(StateBody("pnl-opmode", "opmode", opmode_), "application/json");
  } else {
    res.set_content(StateBody("pnl-speedratio", "speedratio", "100"), "application/json");
  }
}

void AbbStandInImpl::Mastership(const httplib::Request& req, httplib::Response& res) {
  std::lock_guard lock(mutex_);
  const std::string action = ActionOf(req);
  if (action == "request") {
    if (has_master_ && master_ != SessionOf(req) && sessions_.count(master_) != 0) {
      Reject(res, 409, "Mastership is held by another client");
      return;
    }
    has_master_ = true;
    master_ = SessionOf(req);
  } else if (action == "release") {
    has_master_ = false;
    if (ctrlstate_ == "guardstop") {
      ctrlstate_ = "motoron";  // the operator has reset the stop
    }
  } else {
    Reject(res, 400, "unknown mastership action '" + action + "'");
    return;
  }
  res.status = 204;
}

void AbbStandInImpl::Files(const httplib::Request& req, httplib::Response& res) {
  std::lock_guard lock(mutex_);
  const std::string name = req.matches[1];
  const auto file = files_.find(name);
  if (req.method == "PUT") {
    res.status = file == files_.end() ? 201 : 200;
    files_[name] = req.body;
  } else if (file == files_.end()) {
    Reject(res, 404, "File not found: $HOME/" + name);
  } else if (req.method == "GET") {
    res.set_content(file->second, "text/plain");
  } else {
    files_.erase(file);
  }
}

void AbbStandInImpl::Task(const httplib::Request& req, httplib::Response& res) {
  std::lock_guard lock(mutex_);
  if (req.matches[1] != kTask) {
    Reject(res, 400, fmt::format("No task {} (the stand-in has {})", req.matches[1].str(), kTask));
    return;
  }
  if (!HasMastership(req, res)) {
    return;
  }
  if (execution_ != "stopped") {
    Reject(res, 400, "Operation rejected: the program is running");
    return;
  }
  const std::string action = ActionOf(req);
  if (action == "loadmod") {
    LoadModule(req, res);
  } else if (action == "unloadmod") {
    if (!loaded_ || Param(req, "module") != loaded_->module) {
      Reject(res, 400, "Module not loaded: " + Param(req, "module"));
      return;
    }
    loaded_.reset();
    pp_set_ = false;
    res.status = 204;
  } else {
    Reject(res, 400, "unknown task action '" + action + "'");
  }
}

// Loads $HOME/FILE: the interpreter's load errors, and what the stand-in's
// execution needs of the program (the moves at vmax, one zone).
void AbbStandInImpl::LoadModule(const httplib::Request& req, httplib::Response& res) {
  const std::string path = Param(req, "modulepath");
  const std::string home = "$HOME/";
  const auto file = path.rfind(home, 0) == 0 ? files_.find(path.substr(home.size())) : files_.end();
  if (file == files_.end()) {
    Reject(res, 400, "Load error: no file " + path);
    return;
  }
  StatusOr<RapidProgram> program = InterpretRapidModule(file->second, path);
  Status semantic = Status::Ok();
  if (program.ok()) {
    StatusOr<std::string> zone = ProgramZone(*program);
    semantic = !zone.ok() ? ParseError("{}: {}", path, zone.status().message())
               : program->move_speed != "vmax"
                   ? ParseError("{}: the stand-in runs its TriggJ moves at vmax", path)
                   : Status::Ok();
  }
  const Status& error = program.ok() ? semantic : program.status();
  if (!error.ok()) {
    AddElog(kElogError, kElogLoadError, "Load error", error.message());
    Reject(res, 400, "Load error: " + error.message());
    return;
  }
  if (loaded_ && (loaded_->module != program->module || Param(req, "replace") != "true")) {
    Reject(res, 400, "Load error: module " + loaded_->module + " is loaded in " + kTask);
    return;
  }
  loaded_ = std::move(program).value();
  pp_set_ = false;
  res.status = 204;
}

void AbbStandInImpl::ExecutionAction(const httplib::Request& req, httplib::Response& res) {
  const std::string action = ActionOf(req);
  if (action == "stop") {
    {
      std::lock_guard lock(mutex_);
      stop_requested_ = true;
    }
    wake_.notify_all();
    res.status = 204;
    return;
  }
  {
    std::lock_guard lock(mutex_);
    if (!HasMastership(req, res)) {
      return;
    }
    if (action == "resetpp") {
      if (!loaded_ || execution_ != "stopped") {
        Reject(res, 400,
               loaded_ ? "Operation rejected: the program is running"
                       : "No program: the task has no main");
        return;
      }
      pp_set_ = true;
      res.status = 204;
      return;
    }
    if (action != "start") {
      Reject(res, 400, "unknown execution action '" + action + "'");
      return;
    }
  }
  StartProgram(res);
}

void AbbStandInImpl::StartProgram(httplib::Response& res) {
  Execution execution;
  {
    std::lock_guard lock(mutex_);
    std::string refusal;
    if (opmode_ != "AUTO") {
      refusal = "Operation rejected: the controller is in manual mode";
    } else if (ctrlstate_ != "motoron") {
      refusal = "Operation rejected: the motors are off";
    } else if (execution_ != "stopped") {
      refusal = "Operation rejected: the program is running";
    } else if (!loaded_ || !pp_set_) {
      refusal = "Operation rejected: the program pointer is not set";
    }
    if (!refusal.empty()) {
      Reject(res, 400, refusal);
      return;
    }
    execution.program = *loaded_;
    for (size_t i = 0; i < options_.faults.size(); ++i) {
      const StandInFault& fault = options_.faults[i];
      if (!faults_fired_[i] &&
          (fault.run == execution.program.run || (fault.run == -1 && starts_ == 0))) {
        faults_fired_[i] = true;
        execution.faults.push_back(fault);
      }
    }
    ++starts_;
    execution_ = "running";
    stop_requested_ = false;
    last_program_ = execution.program;
    edges_.clear();
  }
  std::lock_guard lock(executor_mutex_);
  if (executor_.joinable()) {
    executor_.join();
  }
  executor_ = std::thread([this, e = std::move(execution)]() mutable { RunProgram(std::move(e)); });
  res.status = 204;
}

void AbbStandInImpl::ElogAnswer(httplib::Response& res) {
  std::lock_guard lock(mutex_);
  Json list = Json::array();
  for (auto it = elog_.rbegin(); it != elog_.rend() && list.size() < kElogPage; ++it) {
    list.push_back({{"_type", "elog-message"},
                    {"_title", fmt::format("/rw/elog/0/{}", it->sequence)},
                    {"msgtype", std::to_string(it->type)},
                    {"code", std::to_string(it->code)},
                    {"title", it->title},
                    {"desc", it->description}});
  }
  res.set_content(Json{{"_embedded", {{"_state", list}}}}.dump(), "application/json");
}

// The program's cell: the scenario at the program's speed, with the profile
// its zone asks for.
StatusOr<const SimulatedCell*> AbbStandInImpl::CellFor(const RapidProgram& program) {
  StatusOr<std::string> zone = ProgramZone(program);
  if (!zone.ok()) {
    return zone.status();
  }
  return cells_.For(static_cast<double>(program.speed_percent) / 100.0, *zone != "fine");
}

void AbbStandInImpl::EndProgram(int type, int code, const std::string& title,
                                const std::string& description) {
  std::lock_guard lock(mutex_);
  if (code != 0) {
    AddElog(type, code, title, description);
  }
  execution_ = "stopped";
}

void AbbStandInImpl::RunProgram(Execution e) {
  StatusOr<const SimulatedCell*> cell = CellFor(e.program);
  StatusOr<SimulatedRun> run =
      cell.ok() ? (*cell)->Execute(e.program.waypoints, e.program.run, RunRequest{.images = false})
                : StatusOr<SimulatedRun>(cell.status());
  if (!run.ok()) {
    EndProgram(kElogError, kElogExecutionError, "Execution error",
               "Task " + std::string(kTask) + ": the motion failed: " + run.status().message());
    return;
  }
  e.run = std::move(run).value();
  for (const RapidStep& step : e.program.steps) {
    if (!RunStep(step, e)) {
      return;
    }
  }
  EndProgram(kElogInfo, 0, "", "");
}

bool AbbStandInImpl::RunStep(const RapidStep& step, Execution& e) {
  const SimulatedWaypoint* at =
      e.current >= 0 ? &e.run.waypoints[static_cast<size_t>(e.current)] : nullptr;
  switch (step.kind) {
    case RapidStep::Kind::kWriteLine:
      AppendLog(e.program.log_file, step.text + "\n");
      return true;
    case RapidStep::Kind::kClockStart:
      e.start = Clock::now();
      return true;
    case RapidStep::Kind::kPulse: {
      std::lock_guard lock(mutex_);
      if (!e.output_high && at != nullptr) {
        edges_.emplace_back(e.current, at->time);
      }
      e.output_high = false;  // PulseDO \High: low again after \PLength
      return true;
    }
    case RapidStep::Kind::kLogPoint:
      ++e.counter;
      AppendLog(e.program.log_file,
                e.program.log_format.Format(e.counter, at->time, at->measured_joints));
      return true;
    case RapidStep::Kind::kApproach:
    case RapidStep::Kind::kTriggMove:
      break;
    case RapidStep::Kind::kWaitLogged:
      if (e.counter != static_cast<int>(e.program.waypoints.size())) {
        EndProgram(kElogError, kElogWaitTimeout, "Execution error",
                   fmt::format("ERR_WAIT_MAXTIME at line {}: {} of {} waypoints logged", step.line,
                               e.counter, e.program.waypoints.size()));
        return false;
      }
      return true;
    case RapidStep::Kind::kCloseLog:
      return true;
  }
  if (step.waypoint != e.current + 1) {
    EndProgram(kElogError, kElogExecutionError, "Execution error",
               fmt::format("line {}: the stand-in runs the waypoints in order, from the first",
                           step.line));
    return false;
  }
  if (!Reach(step.waypoint, e)) {
    return false;
  }
  if (step.output_trigger) {
    std::lock_guard lock(mutex_);
    edges_.emplace_back(e.current, e.run.waypoints[static_cast<size_t>(e.current)].time);
    e.output_high = true;
  }
  if (step.log_trap) {
    for (const RapidStep& trap : e.program.trap_steps) {
      RunStep(trap, e);
    }
  }
  return true;
}

bool AbbStandInImpl::Reach(int k, Execution& e) {
  const double t = e.run.waypoints[static_cast<size_t>(k)].time;
  {
    std::unique_lock lock(mutex_);
    wake_.wait_until(lock,
                     e.start + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(options_.time_scale * t)),
                     [this] { return stop_requested_; });
    if (stop_requested_) {
      execution_ = "stopped";
      return false;
    }
  }
  e.current = k;
  for (const StandInFault& fault : e.faults) {
    if (fault.waypoint == k && !Fault(fault, k, e)) {
      return false;
    }
  }
  return true;
}

bool AbbStandInImpl::Fault(const StandInFault& fault, int k, Execution& e) {
  const std::string where =
      fmt::format("Task {}, run {}, waypoint {} (stand-in fault)", kTask, e.program.run, k);
  switch (fault.kind) {
    case StandInFaultKind::kDropConnection:
      DropLink();
      return true;
    case StandInFaultKind::kControllerError:
      EndProgram(kElogError, kElogExecutionError, "Execution error", where);
      return false;
    case StandInFaultKind::kProtectiveStop: {
      {
        std::lock_guard lock(mutex_);
        ctrlstate_ = "guardstop";
      }
      EndProgram(kElogWarning, kElogProtectiveStop, "Auto stop open",
                 where + ": a protective stop input opened; the motors are off");
      return false;
    }
    case StandInFaultKind::kSlow: {
      std::lock_guard lock(mutex_);
      slow_delay_s_ = fault.delay_s;
      return true;
    }
  }
  return true;
}

// The link goes down: the server stops (its connections closed), the
// sessions and mastership are gone, and it comes back after kDropDownS.
void AbbStandInImpl::DropLink() {
  if (stopping_) {
    return;
  }
  StopServer();
  {
    std::unique_lock lock(mutex_);
    sessions_.clear();
    nonces_.clear();
    has_master_ = false;
    wake_.wait_for(lock, std::chrono::duration<double>(kDropDownS),
                   [this] { return stopping_.load(); });
  }
  if (!stopping_) {
    StartServer();
  }
}

}  // namespace

StatusOr<std::unique_ptr<AbbStandIn>> StartAbbStandInWithPanel(const StandInOptions& options,
                                                               int robotware) {
  auto stand_in = std::make_unique<AbbStandInImpl>(options, robotware);
  if (Status s = stand_in->Serve(); !s.ok()) {
    return s;
  }
  return std::unique_ptr<AbbStandIn>(std::move(stand_in));
}

StatusOr<std::unique_ptr<ControllerStandIn>> StartAbbStandIn(const StandInOptions& options) {
  StatusOr<std::unique_ptr<AbbStandIn>> stand_in = StartAbbStandInWithPanel(options);
  if (!stand_in.ok()) {
    return stand_in.status();
  }
  return std::unique_ptr<ControllerStandIn>(std::move(stand_in).value());
}

}  // namespace vilc
