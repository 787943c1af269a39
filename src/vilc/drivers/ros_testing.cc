#include "vilc/drivers/ros_testing.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>
#include <vector>

#include <fmt/format.h>

extern char** environ;  // NOLINT(readability-redundant-declaration): POSIX names it, no header

namespace vilc::testing {
namespace {

constexpr int kAttempts = 5;             // free ports tried before giving up
constexpr double kStartTimeoutS = 20.0;  // rosmaster is a Python program: seconds on a busy host
constexpr double kStopTimeoutS = 5.0;    // after SIGTERM, before SIGKILL
constexpr auto kPoll = std::chrono::milliseconds(20);

sockaddr_in Loopback(int port) {
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return address;
}

// A TCP port that was free a moment ago (bound to port 0, read back, closed).
StatusOr<int> FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return IoError("socket: {}", std::strerror(errno));
  }
  sockaddr_in address = Loopback(0);
  socklen_t length = sizeof(address);
  const bool bound = ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
                     ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0;
  const int error = errno;
  ::close(fd);
  if (!bound) {
    return IoError("bind to a free loopback port: {}", std::strerror(error));
  }
  return static_cast<int>(ntohs(address.sin_port));
}

bool Accepts(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return false;
  }
  const sockaddr_in address = Loopback(port);
  const bool connected =
      ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
  ::close(fd);
  return connected;
}

// `rosmaster --core -p PORT` with ROS_LOG_DIR=log_dir, its output into
// log_dir/rosmaster.out.
StatusOr<pid_t> SpawnMaster(int port, const std::string& log_dir) {
  const std::string port_text = std::to_string(port);
  std::vector<std::string> args = {"rosmaster", "--core", "-p", port_text};
  std::vector<std::string> env = {"ROS_LOG_DIR=" + log_dir, "ROS_HOME=" + log_dir};
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    if (entry.rfind("ROS_LOG_DIR=", 0) != 0 && entry.rfind("ROS_HOME=", 0) != 0) {
      env.push_back(entry);
    }
  }
  std::vector<char*> argv;
  std::vector<char*> envp;
  argv.reserve(args.size() + 1);
  envp.reserve(env.size() + 1);
  for (std::string& a : args) {
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);
  for (std::string& e : env) {
    envp.push_back(e.data());
  }
  envp.push_back(nullptr);
  const std::string out = log_dir + "/rosmaster.out";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = -1;
  const int error = posix_spawnp(&pid, "rosmaster", &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (error != 0) {
    return IoError("cannot start rosmaster: {}", std::strerror(error));
  }
  return pid;
}

// True once the master accepts connections; false when it exits first or
// does not come up in time (then it is killed).
bool WaitUntilServing(pid_t pid, int port) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(kStartTimeoutS);
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      return false;  // e.g. the port was taken in the meantime
    }
    if (Accepts(port)) {
      return true;
    }
    std::this_thread::sleep_for(kPoll);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return false;
}

}  // namespace

StatusOr<std::unique_ptr<RosMasterProcess>> RosMasterProcess::Start() {
  std::string log_template =
      (std::filesystem::temp_directory_path() / "vilc_rosmaster_XXXXXX").string();
  if (::mkdtemp(log_template.data()) == nullptr) {
    return IoError("mkdtemp: {}", std::strerror(errno));
  }
  const std::string log_dir = log_template;
  std::string last_error = "no attempt";
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    StatusOr<int> port = FreePort();
    if (!port.ok()) {
      return port.status();
    }
    StatusOr<pid_t> pid = SpawnMaster(*port, log_dir);
    if (!pid.ok()) {
      std::filesystem::remove_all(log_dir);
      return pid.status();
    }
    if (WaitUntilServing(*pid, *port)) {
      auto master = std::unique_ptr<RosMasterProcess>(new RosMasterProcess(*pid, *port, log_dir));
      ::setenv("ROS_MASTER_URI", master->uri().c_str(), 1);
      ::setenv("ROS_IP", "127.0.0.1", 1);
      return master;
    }
    last_error =
        fmt::format("rosmaster on port {} did not come up (see {}/rosmaster.out)", *port, log_dir);
  }
  return IoError("no ROS master after {} attempts: {}", kAttempts, last_error);
}

RosMasterProcess::~RosMasterProcess() {
  ::kill(pid_, SIGTERM);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(kStopTimeoutS);
  while (::waitpid(pid_, nullptr, WNOHANG) != pid_) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      break;
    }
    std::this_thread::sleep_for(kPoll);
  }
  std::error_code ignored;
  std::filesystem::remove_all(log_dir_, ignored);
}

std::string RosMasterProcess::uri() const { return fmt::format("http://127.0.0.1:{}/", port_); }

}  // namespace vilc::testing
