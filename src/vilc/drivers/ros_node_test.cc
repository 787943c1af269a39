// A session through vilc's ROS node and ros drivers against a real ROS
// master (Debian's rosmaster, on a free loopback port), with the simulated
// cell playing robot and camera on the standard topics in a process of its
// own (`vilc sim serve --protocol ros`). The node is paused, stepped through
// the reference run, stopped, and resumed to the end; every run must equal
// the same session through the sim drivers (the same deterministic cell
// stopping at each waypoint), and the waypoint-to-frame latency is reported.
#include "vilc/drivers/ros_node.h"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/drivers/ros_link.h"
#include "vilc/drivers/ros_testing.h"
#include "vilc/experiment/run_metrics.h"
#include "vilc/experiment/session_runner.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr int kRuns = 3;
constexpr int kWaypoints = 23;
constexpr double kDwell = 0.15;  // s
// The two sessions see the same images and joints (IEEE doubles on the
// wire): their estimates agree to rounding.
constexpr double kSameTolerance = 1e-9;

// `vilc ARGS...` in the background, its output in `log`; SIGINT, then
// SIGKILL after 10 s, when destroyed.
class Child {
 public:
  Child(const std::vector<std::string>& args, const std::string& log) {
    pid_ = fork();
    if (pid_ == 0) {
      std::string binary = VILC_BINARY;
      std::vector<std::string> copy = args;
      std::vector<char*> argv = {binary.data()};
      for (std::string& a : copy) {
        argv.push_back(a.data());
      }
      argv.push_back(nullptr);
      const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(out, 1);
      ::dup2(out, 2);
      ::execv(binary.c_str(), argv.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ <= 0) {
      return;
    }
    ::kill(pid_, SIGINT);
    int status = 0;
    for (int i = 0; i < 1000 && ::waitpid(pid_, &status, WNOHANG) == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (::waitpid(pid_, &status, WNOHANG) == 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

 private:
  pid_t pid_ = -1;
};

// The node's last state (JSON of ~state), and waiting for one.
class StateWatch {
 public:
  explicit StateWatch(ros_io::Link& link) {
    sub_ = link.SubscribeText("/vilc/state", [this](std::string text, int64_t) {
      const std::lock_guard<std::mutex> lock(mutex_);
      last_ = nlohmann::json::parse(text);
      changed_.notify_all();
    });
  }
  bool WaitFor(const std::function<bool(const nlohmann::json&)>& condition, double seconds) {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, std::chrono::duration<double>(seconds),
                             [&] { return !last_.is_null() && condition(last_); });
  }

 private:
  std::unique_ptr<ros_io::Subscription> sub_;
  std::mutex mutex_;
  std::condition_variable changed_;
  nlohmann::json last_;
};

// The thesis cell stopping at every waypoint (what a trajectory controller
// does with the node's stop-and-shoot trajectory), in a scenario file.
std::string WriteStopAndGoScenario(const testing::TempDir& tmp) {
  std::ifstream in(std::string(VILC_SOURCE_DIR) + "/configs/scenarios/thesis.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::string configs = std::string(VILC_SOURCE_DIR) + "/configs/";
  for (const std::string& from : {"../scenes/", "../cameras/", "../rigs/"}) {
    for (size_t at = s.find(from); at != std::string::npos; at = s.find(from)) {
      s.replace(at, 3, configs);
    }
  }
  const size_t profile = s.find("profile: fly-by");
  s.replace(profile, 15, "profile: stop-and-go");
  const std::string path = tmp / "thesis_stop_and_go.yaml";
  std::ofstream(path) << s;
  return path;
}

std::string Common() {
  return fmt::format(
      "law: norm-optimal\nsafety: {{max_step: 0.5}}\nspeed: 0.4\n"
      "stop: {{max_runs: {}, position_ate: 1.0e-9, rotation_ate: 1.0e-9}}\n",
      kRuns);
}

std::string Camera() {
  return std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_binned4.yaml";
}

std::string WriteSimConfig(const testing::TempDir& tmp, const std::string& scenario) {
  const std::string path = tmp / "sim.yaml";
  std::ofstream(path) << fmt::format(
      "scenario: {}\nrobot: {{driver: sim}}\n"
      "camera: {{driver: sim, file: {}}}\n{}",
      scenario, Camera(), Common());
  return path;
}

std::string WriteRosConfig(const testing::TempDir& tmp) {
  const std::string path = tmp / "ros.yaml";
  std::ofstream(path) << fmt::format(
      "robot: {{driver: ros, dwell_s: {}, min_move_s: 0.1, timeout_s: 60}}\n"
      "camera: {{driver: ros, file: {}, true_pose_topic: /vilc/true_camera_pose}}\n"
      "rig: {}/configs/rigs/irb120_photonfocus.yaml\n"
      "trajectory: {}/configs/experiments/thesis_path.csv\n"
      "payload_mass: 0.5\n{}",
      kDwell, Camera(), VILC_SOURCE_DIR, VILC_SOURCE_DIR, Common());
  return path;
}

Session Created(const std::string& dir, const std::string& config_path) {
  StatusOr<ExperimentConfig> config = LoadExperimentConfig(config_path);
  EXPECT_TRUE(config.ok()) << config.status().message();
  return CreateSession(dir, *config).value();
}

nlohmann::ordered_json Result(const std::string& dir, int run) {
  return ReadJson(fmt::format("{}/iter_{:04d}/result.json", dir, run)).value();
}

void ExpectSameRuns(const std::string& sim_dir, const std::string& ros_dir) {
  const Session sim = Session::Open(sim_dir, SessionAccess::kRead).value();
  const Session ros = Session::Open(ros_dir, SessionAccess::kRead).value();
  for (int run = 1; run <= kRuns; ++run) {
    const std::vector<CameraDeviation> a = sim.ReadDeviations(run, kWaypoints).value();
    const std::vector<CameraDeviation> b = ros.ReadDeviations(run, kWaypoints).value();
    double largest = 0.0;
    for (int k = 0; k < kWaypoints; ++k) {
      largest = std::max(
          largest, (a[k].current_from_reference.matrix() - b[k].current_from_reference.matrix())
                       .cwiseAbs()
                       .maxCoeff());
    }
    EXPECT_LT(largest, kSameTolerance) << "run " << run;
    for (const char* key : {"ate_estimated", "ate_true"}) {
      EXPECT_NEAR(Result(sim_dir, run)[key]["position_m"].get<double>(),
                  Result(ros_dir, run)[key]["position_m"].get<double>(), kSameTolerance)
          << key << " run " << run;
    }
    std::printf("run %d: true ATE %.4f m (ros) %.4f m (sim); deviations differ by %.2g\n", run,
                Result(ros_dir, run)["ate_true"]["position_m"].get<double>(),
                Result(sim_dir, run)["ate_true"]["position_m"].get<double>(), largest);
  }
  // Learning: the ATE falls from run 1 to the last.
  EXPECT_LT(Result(ros_dir, kRuns)["ate_true"]["position_m"].get<double>(),
            0.5 * Result(ros_dir, 1)["ate_true"]["position_m"].get<double>());
}

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::min<double>(v.size() - 1, std::floor(p * v.size())))];
}

// ros_timing.csv: every waypoint's frame stamped after it was reached and
// before its dwell ended; the figures printed.
void ExpectTimings(const std::string& ros_dir) {
  std::ifstream in(ros_dir + "/ros_timing.csv");
  std::string line;
  std::getline(in, line);
  std::vector<double> exposure_ms;
  std::vector<double> delivery_ms;
  while (std::getline(in, line)) {
    long long run = 0, k = 0, reached = 0, stamp = 0, received = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lld,%lld,%lld,%lld,%lld", &run, &k, &reached, &stamp,
                          &received),
              5);
    exposure_ms.push_back(static_cast<double>(stamp - reached) * 1e-6);
    delivery_ms.push_back(static_cast<double>(received - reached) * 1e-6);
  }
  ASSERT_EQ(exposure_ms.size(), static_cast<size_t>((kRuns + 1) * kWaypoints));
  EXPECT_GE(*std::min_element(exposure_ms.begin(), exposure_ms.end()), 0.0);
  EXPECT_LT(Percentile(delivery_ms, 1.0), kDwell * 1e3);
  std::printf(
      "latency from the joint state that reached a waypoint: frame stamp median %.1f ms, p99 "
      "%.1f ms; frame received median %.1f ms, p99 %.1f ms (%zu waypoints)\n",
      Percentile(exposure_ms, 0.5), Percentile(exposure_ms, 0.99), Percentile(delivery_ms, 0.5),
      Percentile(delivery_ms, 0.99), exposure_ms.size());
}

TEST(RosNodeSession, PausedSteppedStoppedAndResumedEqualsTheSimDriversSession) {
  StatusOr<std::unique_ptr<testing::RosMasterProcess>> master = testing::RosMasterProcess::Start();
  ASSERT_TRUE(master.ok()) << master.status().message();
  testing::TempDir tmp;
  const std::string scenario = WriteStopAndGoScenario(tmp);
  const std::string sim_config = WriteSimConfig(tmp, scenario);
  const std::string sim_dir = tmp / "sim";
  ASSERT_TRUE(RunSession(Created(sim_dir, sim_config), {}).ok());

  Child cell({"sim", "serve", "--protocol", "ros", "--config", sim_config}, tmp / "cell.log");
  std::string error;
  std::shared_ptr<ros_io::Link> link = ros_io::Link::Connect({}, &error);
  ASSERT_NE(link, nullptr) << error;
  StateWatch state(*link);
  const std::string ros_dir = tmp / "ros";
  std::atomic<bool> interrupt{false};
  RosSessionOptions paused;
  paused.autostart = false;
  SessionOutcome first;
  std::thread node([&] {
    first = RunRosSession(Created(ros_dir, WriteRosConfig(tmp)), paused, {}, &interrupt);
  });
  EXPECT_TRUE(state.WaitFor([](const auto& s) { return s["mode"] == "paused"; }, 30.0));
  ros_io::TriggerAnswer answer;
  ASSERT_TRUE(link->CallTrigger("/vilc/step", 5.0, &answer, &error)) << error;
  // One run (the reference and its map), then paused before run 1.
  EXPECT_TRUE(
      state.WaitFor([](const auto& s) { return s["run"] == 1 && s["mode"] == "paused"; }, 120.0));
  ASSERT_TRUE(link->CallTrigger("/vilc/stop", 5.0, &answer, &error)) << error;
  node.join();
  ASSERT_TRUE(first.ok()) << first.status.message();
  EXPECT_EQ(first.outcome, StepOutcome::kProgress);
  EXPECT_FALSE(fs::exists(ros_dir + "/iter_0001/joints.csv"));

  // Resumed: runs 1..3 to the end.
  const SessionOutcome resumed =
      RunRosSession(Session::Open(ros_dir).value(), RosSessionOptions{}, {}, &interrupt);
  ASSERT_TRUE(resumed.ok()) << resumed.status.message();
  EXPECT_EQ(resumed.outcome, StepOutcome::kDone);
  EXPECT_TRUE(state.WaitFor([](const auto& s) { return s["step"] == "done"; }, 5.0));
  ExpectSameRuns(sim_dir, ros_dir);
  ExpectTimings(ros_dir);
}

}  // namespace
}  // namespace vilc
