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
// The two sessions see the images of the same cell, and the joints of all
// but one waypoint to the bit (IEEE doubles on the wire). Waypoint 0 of each
// run is where the robot already stands (the path is closed): the node takes
// the encoder reading of the robot standing there, which differs from the
// sim driver's reading by the encoder noise (2e-5 rad). Through the map and
// the learning that moves later commands by micro-radians, and the
// estimates by up to a few tenths of a millimetre (within the odometry's
// noise, 0.13 mm RMS per waypoint, docs/results.md), the ATE much less.
// The cell reports its joints to its encoder noise (2e-5 rad), so the node
// is run with reach_tolerance 1e-4 rad: with the default 1e-3 a small first
// move (after the learning changed u_0 by 4e-4 rad) would count as reached
// before it started, because the cell starts a trajectory only once its
// images are rendered (a controller with a start latency).
//
// Waypoints 1..22: the reach criterion (all speeds below settle_velocity v)
// may pass in the last milliseconds of a move, where the cubic of a move of
// du over T is at most v^2 T^2 / (12 du) from its end, and the frame may come
// before the dwell starts: below 1e-6 rad for the moves here.
constexpr double kSameJoints = 1e-6;      // rad
constexpr double kEncoderNoise = 1e-4;    // rad, waypoint 0 (5 sigma)
constexpr double kSameDeviations = 1e-3;  // largest matrix entry difference
constexpr double kSameAte = 2e-4;         // m, rad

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
  for (const std::string from : {"../scenes/", "../cameras/", "../rigs/"}) {
    for (size_t at = s.find(from); at != std::string::npos; at = s.find(from)) {
      s.replace(at, 3, configs);
    }
  }
  const size_t profile = s.find("profile: fly-by");
  s.replace(profile, 15, "profile: stop-and-go");
  // One render per image: the cell's stop-and-go timing has no dwell, so the
  // automatic motion blur would render each image some 8 times (the same
  // in both sessions; only slower).
  const size_t blur = s.find("blur_samples: 0");
  s.replace(blur, 15, "blur_samples: 1");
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
      "robot: {{driver: ros, dwell_s: {}, min_move_s: 0.1, timeout_s: 60, reach_tolerance: "
      "1.0e-4}}\n"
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

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

nlohmann::ordered_json Result(const std::string& dir, int run) {
  return ReadJson(fmt::format("{}/iter_{:04d}/result.json", dir, run)).value();
}

void ExpectSameRuns(const std::string& sim_dir, const std::string& ros_dir) {
  const Session sim = Session::Open(sim_dir, SessionAccess::kRead).value();
  const Session ros = Session::Open(ros_dir, SessionAccess::kRead).value();
  // The joints the robot reports, less the command (the cell's encoder
  // noise and joint deflection, the same in both), are carried over.
  for (int run = 0; run <= kRuns; ++run) {
    const RunRecord a = sim.ReadRecord(run, kWaypoints, 6).value();
    const RunRecord b = ros.ReadRecord(run, kWaypoints, 6).value();
    const std::vector<JointVector> ua = sim.ReadCommand(run, 6).value();
    const std::vector<JointVector> ub = ros.ReadCommand(run, 6).value();
    for (int k = 0; k < kWaypoints; ++k) {
      const JointVector noise_a = a.joints.joints[k] - ua[k];
      const JointVector noise_b = b.joints.joints[k] - ub[k];
      EXPECT_LT((noise_a - noise_b).cwiseAbs().maxCoeff(), k == 0 ? kEncoderNoise : kSameJoints)
          << "run " << run << " waypoint " << k;
    }
  }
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
    EXPECT_LT(largest, kSameDeviations) << "run " << run;
    for (const char* key : {"ate_estimated", "ate_true"}) {
      ASSERT_TRUE(Result(ros_dir, run)[key].is_object()) << key << " of run " << run;
      for (const char* part : {"position_m", "rotation_rad"}) {
        EXPECT_NEAR(Result(sim_dir, run)[key][part].get<double>(),
                    Result(ros_dir, run)[key][part].get<double>(), kSameAte)
            << key << " " << part << " run " << run;
      }
    }
    std::printf(
        "run %d: true ATE %.6f m %.6f rad (ros), %.6f m %.6f rad (sim); deviations differ by "
        "%.2g\n",
        run, Result(ros_dir, run)["ate_true"]["position_m"].get<double>(),
        Result(ros_dir, run)["ate_true"]["rotation_rad"].get<double>(),
        Result(sim_dir, run)["ate_true"]["position_m"].get<double>(),
        Result(sim_dir, run)["ate_true"]["rotation_rad"].get<double>(), largest);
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
  // Kept until the process ends (ros_testing.h says why).
  static const StatusOr<std::unique_ptr<testing::RosMasterProcess>> master =
      testing::RosMasterProcess::Start();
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
  {
    // The cell is ready when its camera publishes (its textures take seconds).
    std::atomic<bool> ready{false};
    const std::unique_ptr<ros_io::Subscription> info = link->SubscribeCameraInfo(
        "/camera/camera_info",
        [&ready](const ros_io::CameraInfoMessage&, int64_t) { ready = true; });
    for (int i = 0; i < 1200 && !ready; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_TRUE(ready) << ReadText(tmp / "cell.log");
  }
  const std::string ros_dir = tmp / "ros";
  std::atomic<bool> interrupt{false};
  RosSessionOptions paused;
  paused.autostart = false;
  SessionOutcome first;
  const auto print = [](const Progress& p) {
    std::printf("node: run %d %s: %s\n", p.run, ProgressStepName(p.step), p.message.c_str());
  };
  std::thread node([&] {
    first = RunRosSession(Created(ros_dir, WriteRosConfig(tmp)), paused, print, &interrupt);
  });
  // Whatever happens below, the node thread ends before the test does.
  const auto finish = [&] {
    interrupt = true;
    node.join();
    ASSERT_TRUE(first.ok()) << first.status.message() << "\n" << ReadText(tmp / "cell.log");
  };
  EXPECT_TRUE(state.WaitFor([](const auto& s) { return s["mode"] == "paused"; }, 30.0));
  ros_io::TriggerAnswer answer;
  ASSERT_TRUE(link->CallTrigger("/vilc/step", 5.0, &answer, &error)) << error;
  // One run (the reference and its map), then paused before run 1.
  if (!state.WaitFor(
          [](const auto& s) {
            return s["run"] == 1 && s["step"] == "waiting" && s["mode"] == "paused";
          },
          120.0)) {
    finish();
    FAIL() << "the node did not pause after the reference run";
  }
  ASSERT_TRUE(link->CallTrigger("/vilc/stop", 5.0, &answer, &error)) << error;
  finish();
  EXPECT_EQ(first.outcome, StepOutcome::kProgress);
  EXPECT_FALSE(fs::exists(ros_dir + "/iter_0001/joints.csv"));

  // Resumed: runs 1..3 to the end.
  interrupt = false;
  const SessionOutcome resumed =
      RunRosSession(Session::Open(ros_dir).value(), RosSessionOptions{}, print, &interrupt);
  ASSERT_TRUE(resumed.ok()) << resumed.status.message() << "\n" << ReadText(tmp / "cell.log");
  EXPECT_EQ(resumed.outcome, StepOutcome::kDone);
  EXPECT_TRUE(state.WaitFor([](const auto& s) { return s["step"] == "done"; }, 5.0));
  ExpectSameRuns(sim_dir, ros_dir);
  ExpectTimings(ros_dir);
}

}  // namespace
}  // namespace vilc
