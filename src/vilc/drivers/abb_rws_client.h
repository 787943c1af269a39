#pragma once

// A Robot Web Services client for ABB controllers, on libcurl: the
// resources abb_driver.h needs (controller state, mastership, the file
// service, RAPID modules and execution, the event log).
//
//   RobotWare 6 (IRC5): HTTP, digest authentication, form-encoded posts,
//     `?json=1` answers, actions as queries (`/rw/rapid/execution?action=start`);
//     the session cookie (-http-session-, ABBCX) is kept between calls.
//   RobotWare 7 (OmniCore): HTTPS with basic authentication, the
//     certificate checked unless verify_tls is off, `Accept:
//     application/hal+json;v=2.0`, actions as paths (`/rw/rapid/execution/start`).
//
// Every call has a timeout; a failed call is a Status naming the request and
// the cause: "connection lost", "no answer within ...", "wrong user or
// password", or the controller's HTTP error with its message. Not
// thread-safe (one easy handle, one session).

#include <memory>
#include <string>
#include <vector>

#include "vilc/util/status.h"

namespace vilc {

struct RwsClientOptions {
  std::string host = "127.0.0.1";
  int port = 80;
  std::string user = "Default User";
  std::string password = "robotics";
  int robotware = 6;  // 6 or 7
  bool verify_tls = true;
  double timeout_s = 5.0;  // of every call, connecting included
};

// The state the driver checks before it starts a program.
struct RwsControllerState {
  std::string ctrlstate;  // motoron, motoroff, guardstop, emergencystop, ...
  std::string opmode;     // AUTO, MANR (manual reduced speed), MANF (manual full speed)
  std::string execution;  // running, stopped
  int speed_ratio = 100;  // %, the override on the FlexPendant
};

// An event log message (domain 0, common).
struct RwsElogEntry {
  int sequence = 0;  // grows with every message
  int type = 0;      // 1 information, 2 warning, 3 error
  int code = 0;      // e.g. 20205
  std::string title;
  std::string description;
};

class RwsClient {
 public:
  static StatusOr<std::unique_ptr<RwsClient>> Create(const RwsClientOptions& options);
  ~RwsClient();
  RwsClient(const RwsClient&) = delete;
  RwsClient& operator=(const RwsClient&) = delete;

  const RwsClientOptions& options() const { return options_; }

  StatusOr<RwsControllerState> ReadState();
  StatusOr<std::string> ExecutionState();  // running / stopped
  Status RequestMastership();
  Status ReleaseMastership();
  // Files in the controller's HOME directory ($HOME).
  Status UploadFile(const std::string& name, const std::string& contents);
  StatusOr<std::string> ReadFile(const std::string& name);
  Status DeleteFile(const std::string& name);  // a missing file is fine
  // Loads $HOME/`file` into `task`, replacing a module of the same name.
  Status LoadModule(const std::string& task, const std::string& file);
  Status UnloadModule(const std::string& task, const std::string& module);
  Status ResetProgramPointer();  // to main
  Status StartExecution();       // once, from the program pointer
  Status StopExecution();
  // The newest messages first (at most the controller's page).
  StatusOr<std::vector<RwsElogEntry>> ReadElog();

 private:
  struct Response {
    long code = 0;
    std::string body;
  };
  explicit RwsClient(RwsClientOptions options) : options_(std::move(options)) {}
  StatusOr<Response> Send(const std::string& method, const std::string& path,
                          const std::string& body = "");
  // A call that succeeds with one of the 2xx codes, else a Status naming it.
  Status Call(const std::string& method, const std::string& path, const std::string& body = "");
  StatusOr<std::string> StateField(const std::string& path, const std::string& field);
  std::string Path(const char* rw6, const char* rw7) const {
    return options_.robotware == 7 ? rw7 : rw6;
  }

  RwsClientOptions options_;
  void* curl_ = nullptr;  // CURL*
};

// A message of a controller's HTTP error answer (RWS puts it in
// `status.msg`, RWS 2 in `status.msg` or the body's text), for the errors.
std::string RwsErrorMessage(const std::string& body);

}  // namespace vilc
