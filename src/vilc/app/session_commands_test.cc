// End-to-end tests of sessions: the loop on a small simulated cell, kill -9
// and resume, the file-based workflow of a real cell, and bad input.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <random>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/app/cli_testing.h"
#include "vilc/app/session_commands.h"
#include "vilc/drivers/cell.h"
#include "vilc/geometry/pose_io.h"
#include "vilc/metrics/trajectory_error.h"
#include "vilc/metrics/trajectory_metrics.h"
#include "vilc/robot/joint_table.h"
#include "vilc/robot/rig.h"
#include "vilc/sim/sim_testing.h"
#include "vilc/util/file_io.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::Vilc;

// The cobot cell (small errors) seen by the 8x smaller camera, three runs.
std::string WriteSimConfig(const testing::TempDir& tmp, const std::string& extra = "") {
  const std::string camera = tmp.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  return tmp.Write("experiment.yaml", fmt::format(R"(scenario: cobot
camera: {}
law: norm-optimal
safety: {{max_step: 0.2}}
stop: {{max_runs: 3, position_ate: 1.0e-9, rotation_ate: 1.0e-9}}
map: {{max_features: 400}}
{})",
                                                  camera, extra));
}

std::string Read(const std::string& path) {
  StatusOr<std::string> text = ReadTextFile(path);
  return text.ok() ? *text : std::string("<missing ") + path + ">";
}

// Every file of a session by relative path, with its contents; session ids
// are replaced, so two sessions of the same configuration compare equal.
std::map<std::string, std::string> SessionFiles(const std::string& dir) {
  std::map<std::string, std::string> files;
  std::string id;
  {
    const std::string yaml = Read(dir + "/session.yaml");
    const size_t at = yaml.find("id: ");
    id = yaml.substr(at + 4, 32);
  }
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) {
      continue;
    }
    const std::string rel = fs::relative(entry.path(), dir).string();
    if (rel.rfind("report/", 0) == 0 || rel == "reference/map/summary.json") {
      continue;  // wall times
    }
    std::string text = Read(entry.path().string());
    for (size_t at = text.find(id); at != std::string::npos; at = text.find(id)) {
      text.replace(at, id.size(), "ID");
    }
    files[rel] = text;
  }
  return files;
}

nlohmann::json TrialOf(const std::string& session) {
  nlohmann::json summary = nlohmann::json::parse(Read(session + "/report/summary.json"));
  nlohmann::json trial = summary["trials"][0];
  trial.erase("session");
  return trial;
}

// Whole learning runs (rendering, SIFT, odometry) take minutes under the
// sanitizers; the sanitizer build runs the bad-input test only.
#ifdef VILC_SANITIZED
#define SKIP_WHEN_SANITIZED() GTEST_SKIP() << "whole runs are tested in the release build"
#else
#define SKIP_WHEN_SANITIZED() (void)0
#endif

// `creep: false` makes the thesis mount's disturbance repeat from run to run;
// `static_mount: true` gives every run the reference mount.
TEST(SessionConfig, CreepAndStaticMountOverridesReachTheSimulatedCell) {
  ExperimentConfig config;
  config.scenario = "thesis";
  const Scenario thesis = ScenarioOf(config).value();
  EXPECT_EQ(thesis.runs.mount.creep, 0.26);
  config.creep = false;
  const Scenario repeatable = ScenarioOf(config).value();
  EXPECT_EQ(repeatable.runs.mount.creep, 0.0);
  EXPECT_EQ(repeatable.runs.mount.rotational_stiffness, thesis.runs.mount.rotational_stiffness);
  EXPECT_EQ(repeatable.scene_changes.size(), thesis.scene_changes.size());
  config.creep = true;
  config.static_mount = true;
  const Scenario rigid = ScenarioOf(config).value();
  EXPECT_EQ(rigid.runs.mount.rotational_stiffness, thesis.reference.mount.rotational_stiffness);
  EXPECT_TRUE(rigid.scene_changes.empty());
}

// Table 4.7 from a session: the flange's |a| at the 4 waypoints where the
// reference camera accelerates most, by FK of each run's joint log and central
// differences, averaged over the runs; the inertia is the payload mass times it.
void ExpectTcpAccelerationOfTable47(const std::string& session, const std::string& rig_file,
                                    double payload_mass, const nlohmann::json& trial) {
  const Rig rig = LoadRig(rig_file).value();
  const auto accelerations = [&](const std::string& run_dir, bool camera) {
    const JointTable table = ReadJointTable(session + "/" + run_dir + "/joints.csv").value();
    std::vector<Pose> poses;
    for (const JointVector& q : table.joints) {
      poses.push_back(camera ? rig.WorldFromCamera(q) : rig.robot.FlangePose(q));
    }
    return FiniteDifferenceAccelerations(poses, table.times).value();
  };
  const std::vector<double> reference = accelerations("reference", true);
  std::vector<size_t> order(reference.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return reference[a] > reference[b]; });
  double sum = 0.0;
  const int runs = static_cast<int>(trial["runs"].size());
  for (int run = 1; run <= runs; ++run) {
    const std::vector<double> a = accelerations(fmt::format("iter_{:04d}", run), false);
    for (size_t k = 0; k < 4; ++k) {
      sum += a[order[k]] / (4.0 * runs);
    }
  }
  const nlohmann::json& dynamic = trial["dynamic_ate"];
  EXPECT_GT(sum, 0.01);
  EXPECT_NEAR(dynamic["tcp_acceleration_mps2"].get<double>(), sum, 1e-9 * sum);
  EXPECT_NEAR(dynamic["inertia_n"].get<double>(), payload_mass * sum, 1e-9 * sum);
}

TEST(SessionLoop, LearnsOnTheSimulatedCellAndResumeOfAFinishedSessionChangesNothing) {
  SKIP_WHEN_SANITIZED();
  testing::TempDir tmp;
  const std::string config = WriteSimConfig(tmp);
  const std::string session = tmp / "s";
  const testing::CommandRun run = Vilc({"run", "--config", config, "--out", session, "--quiet"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json trial = TrialOf(session);
  ASSERT_EQ(trial["runs"].size(), 3U);
  // The estimate follows the truth, and learning lowers the true error.
  for (const auto& r : trial["runs"]) {
    const double estimated = r["ate_estimated"]["position_m"].get<double>();
    const double truth = r["ate_true"]["position_m"].get<double>();
    EXPECT_NEAR(estimated, truth, 0.3 * truth + 2e-4) << r.dump();
  }
  // The trial counts every waypoint status other than "ok" of its runs.
  std::map<std::string, int> not_ok;
  for (const auto& r : trial["runs"]) {
    for (const auto& [name, n] : r["waypoint_status"].items()) {
      if (name != "ok") {
        not_ok[name] += n.get<int>();
      }
    }
  }
  using StatusCounts = std::map<std::string, int>;
  EXPECT_EQ(trial["counts"]["waypoint_status"].get<StatusCounts>(), not_ok);
  // The cobot scenario's camera: 0.3 kg.
  ExperimentConfig cobot;
  cobot.scenario = "cobot";
  ExpectTcpAccelerationOfTable47(session, ScenarioOf(cobot).value().rig_file, 0.3, trial);
  const double first = trial["runs"][0]["ate_true"]["rotation_rad"].get<double>();
  const double last = trial["runs"][2]["ate_true"]["rotation_rad"].get<double>();
  EXPECT_LT(last, 0.6 * first);
  for (const char* f :
       {"reference/map/map.vmap", "reference/camera_poses.tum", "iter_0001/commanded.mod",
        "iter_0003/deviations.csv", "iter_0003/update.csv", "iter_0003/result.json"}) {
    EXPECT_TRUE(fs::exists(session + "/" + f)) << f;
  }
  const auto before = SessionFiles(session);
  const testing::CommandRun resume = Vilc({"resume", session, "--quiet"});
  ASSERT_EQ(resume.code, 0) << resume.err;
  EXPECT_EQ(SessionFiles(session), before);
}

// Fig. 4.9: without learning, the thesis cell's mount creeps from run to run
// (1 + c ln(1 + j / tau) times its sag), and the trial reports the ATE of every
// run against run 1: exactly 0 at run 1, the truth's to the last digit, and an
// estimate that follows it.
TEST(SessionLoop, WithoutLearningTheTrialHasTheDriftFromRunOne) {
  SKIP_WHEN_SANITIZED();
  testing::TempDir tmp;
  // The demo's 512x272 camera: at 256x136 the odometry's error on a 0.3 rad
  // deviation is of the size of one run's creep.
  const std::string camera =
      std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_binned4.yaml";
  const std::string config = tmp.Write("experiment.yaml", fmt::format(R"(scenario: thesis
camera: {}
learning: false
stop: {{max_runs: 3, position_ate: 1.0e-9, rotation_ate: 1.0e-9}}
)",
                                                                      camera));
  const std::string session = tmp / "s";
  const testing::CommandRun run = Vilc({"run", "--config", config, "--out", session, "--quiet"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json trial = TrialOf(session);
  const nlohmann::json& drift = trial["drift_from_first_run"];
  ASSERT_EQ(drift.size(), 3U) << trial.dump();
  const auto truth = [&](int j) {
    const std::vector<StampedPose> stamped =
        ReadTumTrajectory(fmt::format("{}/iter_{:04d}/truth/camera_poses.tum", session, j)).value();
    std::vector<Pose> poses;
    for (const StampedPose& p : stamped) {
      poses.push_back(p.pose);
    }
    return poses;
  };
  for (const char* kind : {"ate_estimated", "ate_true"}) {
    EXPECT_NEAR(drift[0][kind]["position_m"].get<double>(), 0.0, 1e-12);
    EXPECT_NEAR(drift[0][kind]["rotation_rad"].get<double>(), 0.0, 1e-12);
  }
  for (int j = 2; j <= 3; ++j) {
    const nlohmann::json& entry = drift[j - 1];
    EXPECT_EQ(entry["run"], j);
    const TrajectoryError expected = ComputeTrajectoryError(truth(1), truth(j)).value();
    const double true_rotation = entry["ate_true"]["rotation_rad"].get<double>();
    EXPECT_NEAR(true_rotation, expected.ate_rotation, 1e-12);
    EXPECT_NEAR(entry["ate_true"]["position_m"].get<double>(), expected.ate_position, 1e-12);
    // The creep turns the camera by about 3 mrad per run here, well above the
    // odometry's error at this resolution; the ATE against the reference run
    // (about 0.3 rad) is far from it.
    EXPECT_GT(true_rotation, 2e-3);
    EXPECT_NEAR(entry["ate_estimated"]["rotation_rad"].get<double>(), true_rotation,
                0.1 * true_rotation);
    const double true_position = entry["ate_true"]["position_m"].get<double>();
    EXPECT_NEAR(entry["ate_estimated"]["position_m"].get<double>(), true_position,
                0.1 * true_position);
    EXPECT_GT(trial["runs"][j - 1]["ate_true"]["rotation_rad"].get<double>(), 20 * true_rotation);
  }
}

#ifndef VILC_SANITIZED
// Starts `vilc args...`, waits until `ready` holds (polled) plus `extra`,
// and kills it with SIGKILL. Returns false if the process ended first.
bool KillWhen(const std::vector<std::string>& args, const std::function<bool()>& ready,
              std::chrono::milliseconds extra) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string binary = VILC_BINARY;
    argv.push_back(binary.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) {
      argv.push_back(a.data());
    }
    argv.push_back(nullptr);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execv(binary.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (!ready()) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(extra);
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status);
}

bool HasStep(const std::string& session, const std::string& run_dir, const std::string& step) {
  const std::string status = session + "/" + run_dir + "/status.yaml";
  return fs::exists(status) && Read(status).find(step) != std::string::npos;
}

TEST(SessionLoop, KillNineAtFiveStepsThenResumeGivesTheUninterruptedResult) {
  testing::TempDir tmp;
  const std::string config = WriteSimConfig(tmp);
  const std::string clean = tmp / "clean";
  ASSERT_EQ(Vilc({"run", "--config", config, "--out", clean, "--quiet"}).code, 0);

  // Kill points: after these steps, plus a random delay that lands inside the
  // next step (rendering, writing images, SIFT, the update).
  const std::string s = tmp / "killed";
  const std::vector<std::pair<std::string, std::string>> points = {
      {"reference", "commanded"}, {"reference", "executed"}, {"iter_0001", "executed"},
      {"iter_0001", "estimated"}, {"iter_0002", "updated"},  {"iter_0003", "executed"}};
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> delay_ms(0, 150);
  int kills = 0;
  for (size_t k = 0; k < points.size(); ++k) {
    std::vector<std::string> args =
        k == 0 ? std::vector<std::string>{"run", "--config", config, "--out", s, "--quiet"}
               : std::vector<std::string>{"resume", s, "--quiet"};
    const auto& [dir, step] = points[k];
    if (KillWhen(
            args, [&] { return HasStep(s, dir, step); },
            std::chrono::milliseconds(delay_ms(rng)))) {
      ++kills;
    }
  }
  EXPECT_GE(kills, 5);
  const testing::CommandRun resume = Vilc({"resume", s, "--quiet"});
  ASSERT_EQ(resume.code, 0) << resume.err;
  EXPECT_EQ(TrialOf(s), TrialOf(clean));
  const auto killed = SessionFiles(s);
  const auto reference = SessionFiles(clean);
  EXPECT_EQ(killed.size(), reference.size());
  for (const auto& [name, text] : reference) {
    ASSERT_TRUE(killed.count(name)) << name;
    EXPECT_TRUE(killed.at(name) == text) << name << " differs";
  }
  for (const auto& entry : fs::recursive_directory_iterator(s)) {
    const std::string name = entry.path().filename().string();
    EXPECT_FALSE(name.find(".tmp.") != std::string::npos ||
                 name.find(".partial.") != std::string::npos)
        << entry.path();
  }
}

// The trials of a demo's summary without what differs between two demos of
// the same options: session paths and times.
nlohmann::json DemoTrialsOf(const std::string& out) {
  nlohmann::json trials = nlohmann::json::parse(Read(out + "/summary.json"))["trials"];
  for (auto& trial : trials) {
    trial.erase("session");
  }
  return trials;
}

// `vilc demo` with the 8x smaller camera and two runs per trial, killed with
// SIGKILL inside four steps of both trials, then `vilc demo --resume`: the
// same trials as an uninterrupted demo, and demo.json counts the invocations.
TEST(Demo, KilledAndResumedGivesTheUninterruptedTrials) {
  testing::TempDir tmp;
  const std::string camera = tmp.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  const std::string clean = tmp / "clean";
  const testing::CommandRun run =
      Vilc({"demo", "--camera", camera, "--runs", "2", "--out", clean, "--quiet"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json reference = DemoTrialsOf(clean);
  ASSERT_EQ(reference.size(), 3U);
  EXPECT_EQ(reference[0]["law"], "thesis");
  EXPECT_EQ(reference[1]["runs"].size(), 2U);
  EXPECT_EQ(reference[2]["law"], "norm-optimal+drift-prediction");

  const std::string out = tmp / "killed";
  const std::string thesis = out + "/sessions/learning_thesis_40";
  const std::string best = out + "/sessions/learning_norm-optimal_40";
  // Run 2 is the first whose update uses the drift prediction: a resume there
  // rebuilds the predictor from run 1.
  const std::string predicted = out + "/sessions/learning_norm-optimal+drift-prediction_40";
  const std::vector<std::pair<std::string, std::string>> points = {
      {thesis + "/reference", "executed"},
      {thesis + "/iter_0001", "estimated"},
      {best + "/reference", "commanded"},
      {best + "/iter_0001", "executed"},
      {predicted + "/iter_0002", "estimated"}};
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> delay_ms(0, 100);
  int kills = 0;
  for (size_t k = 0; k < points.size(); ++k) {
    std::vector<std::string> args = {"demo", "--out", out, "--quiet"};
    if (k == 0) {
      args.insert(args.end(), {"--camera", camera, "--runs", "2"});
    } else {
      args.push_back("--resume");
    }
    const auto& [dir, step] = points[k];
    if (KillWhen(
            args, [&] { return HasStep(dir, "", step); },
            std::chrono::milliseconds(delay_ms(rng)))) {
      ++kills;
    }
  }
  EXPECT_GE(kills, 4);
  const testing::CommandRun resume = Vilc({"demo", "--out", out, "--resume", "--quiet"});
  ASSERT_EQ(resume.code, 0) << resume.err;
  EXPECT_EQ(DemoTrialsOf(out), reference);
  const nlohmann::json state = nlohmann::json::parse(Read(out + "/demo.json"));
  EXPECT_EQ(state["invocations"].get<int>(), static_cast<int>(points.size()) + 1);
  const nlohmann::json summary = nlohmann::json::parse(Read(out + "/summary.json"));
  EXPECT_EQ(summary["invocations"], state["invocations"]);
  // The wall time is the trials' compute time over all invocations.
  double trial_time = 0.0;
  for (const auto& [name, seconds] : state["trial_time_s"].items()) {
    trial_time += seconds.get<double>();
  }
  EXPECT_EQ(state["trial_time_s"].size(), 3U);
  EXPECT_NEAR(summary["wall_time_s"].get<double>(), trial_time, 1e-9);
  EXPECT_GT(trial_time, 0.0);
  EXPECT_LE(trial_time, state["compute_time_s"].get<double>());
  EXPECT_FALSE(summary.contains("pending_trials"));
}

// A demo split over two places: each runs one trial (--trials) into its own
// directory; the second's record copied into the first completes it, and
// `--resume` there runs nothing again.
TEST(Demo, TrialsRunApartAreAssembledFromTheirRecords) {
  testing::TempDir tmp;
  const std::string camera = tmp.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  const std::string first = tmp / "first";
  const std::string second = tmp / "second";
  const std::string predicted = "learning_norm-optimal+drift-prediction_40";
  const testing::CommandRun a =
      Vilc({"demo", "--camera", camera, "--runs", "1", "--out", first, "--trials",
            "learning_norm-optimal_40," + predicted, "--quiet"});
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_THAT(a.out, HasSubstr("2 of 3 trials done"));
  nlohmann::json partial = nlohmann::json::parse(Read(first + "/summary.json"));
  EXPECT_EQ(partial["pending_trials"], nlohmann::json::array({"learning_thesis_40"}));
  ASSERT_EQ(partial["trials"].size(), 2U);
  EXPECT_EQ(partial["trials"][0]["law"], "norm-optimal");
  EXPECT_EQ(partial["trials"][1]["law"], "norm-optimal+drift-prediction");
  EXPECT_EQ(partial["config"]["laws"],
            nlohmann::json::array({"thesis", "norm-optimal", "norm-optimal+drift-prediction"}));
  EXPECT_TRUE(fs::exists(first + "/report.html"));
  EXPECT_FALSE(fs::exists(first + "/sessions/learning_thesis_40"));

  const testing::CommandRun b = Vilc({"demo", "--camera", camera, "--runs", "1", "--out", second,
                                      "--trials", "learning_thesis_40", "--quiet"});
  ASSERT_EQ(b.code, 0) << b.err;
  const std::string record = "/trials/learning_thesis_40.json";
  fs::copy_file(second + record, first + record);
  const testing::CommandRun resume = Vilc({"demo", "--out", first, "--resume", "--quiet"});
  ASSERT_EQ(resume.code, 0) << resume.err;
  EXPECT_THAT(resume.out, HasSubstr("demo done"));
  EXPECT_FALSE(fs::exists(first + "/sessions/learning_thesis_40"));
  const nlohmann::json whole = nlohmann::json::parse(Read(first + "/summary.json"));
  EXPECT_FALSE(whole.contains("pending_trials"));
  ASSERT_EQ(whole["trials"].size(), 3U);
  const nlohmann::json thesis = nlohmann::json::parse(Read(second + record));
  EXPECT_EQ(whole["trials"][0], thesis["summary"]);
  EXPECT_EQ(whole["trials"][1], partial["trials"][0]);
  EXPECT_EQ(whole["trials"][2], partial["trials"][1]);
  double time = thesis["compute_time_s"].get<double>();
  for (const std::string& name : {std::string("learning_norm-optimal_40"), predicted}) {
    time += nlohmann::json::parse(Read(first + "/trials/" + name + ".json"))["compute_time_s"]
                .get<double>();
  }
  EXPECT_NEAR(whole["wall_time_s"].get<double>(), time, 1e-9);

  // Run again here, without its record or session, the trial's compute time
  // starts anew: an earlier attempt's time in demo.json does not count.
  fs::remove(first + record);
  nlohmann::json state = nlohmann::json::parse(Read(first + "/demo.json"));
  state["trial_time_s"]["learning_thesis_40"] = 1.0e6;
  tmp.Write("first/demo.json", state.dump(2));
  const testing::CommandRun again =
      Vilc({"demo", "--out", first, "--resume", "--trials", "learning_thesis_40", "--quiet"});
  ASSERT_EQ(again.code, 0) << again.err;
  const double rerun = nlohmann::json::parse(Read(first + record))["compute_time_s"].get<double>();
  EXPECT_GT(rerun, 0.0);
  EXPECT_LT(rerun, 1.0e5);
}
#endif

#ifndef VILC_SANITIZED
// Fig. 4.9 of `vilc demo --full`: the drift trial's ATE against its run 1, and
// the static trial at the same speed as the rigid mount.
TEST(Demo, FullDemoTakesFigure49FromTheDriftAndStaticTrials) {
  testing::TempDir tmp;
  const std::string camera = tmp.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  const std::string out = tmp / "full";
  const testing::CommandRun run =
      Vilc({"demo", "--full", "--camera", camera, "--runs", "2", "--out", out, "--trials",
            "drift_thesis_40,static_thesis_40", "--quiet"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json summary = nlohmann::json::parse(Read(out + "/summary.json"));
  const nlohmann::json& drift = summary["drift"];
  EXPECT_EQ(drift["speed"], 0.4);
  for (const auto& [name, key] : {std::pair<std::string, std::string>{"drift_thesis_40", "runs"},
                                  {"static_thesis_40", "rigid"}}) {
    const nlohmann::json record =
        nlohmann::json::parse(Read(out + "/trials/" + name + ".json"))["summary"];
    const nlohmann::json& expected = record["drift_from_first_run"];
    ASSERT_EQ(expected.size(), 2U) << name;
    ASSERT_EQ(drift[key].size(), 2U) << key;
    for (size_t i = 0; i < 2; ++i) {
      EXPECT_EQ(drift[key][i]["run"], expected[i]["run"]);
      EXPECT_EQ(drift[key][i]["ate_estimated"], expected[i]["ate_estimated"]);
      EXPECT_EQ(drift[key][i]["ate_true"], expected[i]["ate_true"]);
    }
  }
  // The flexible mount creeps (run 2 against run 1); the rigid one does not,
  // and its run 2 differs from run 1 by the trigger jitter only.
  const double flexible = drift["runs"][1]["ate_true"]["rotation_rad"].get<double>();
  const double rigid = drift["rigid"][1]["ate_true"]["rotation_rad"].get<double>();
  EXPECT_GT(flexible, 1e-3);
  EXPECT_LT(rigid, 0.1 * flexible);
  EXPECT_THAT(Read(out + "/report.html"), HasSubstr("and rigid reference mount"));
}
#endif

TEST(Demo, BadResumeAndOutputDirectoriesAreClearErrors) {
  testing::TempDir tmp;
  const std::string camera = tmp.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  // Nothing to resume.
  const testing::CommandRun none = Vilc({"demo", "--out", tmp / "none", "--resume"});
  EXPECT_EQ(none.code, 2);
  EXPECT_THAT(none.err, HasSubstr("no demo.json"));
  // --resume takes the options of the demo it continues.
  const testing::CommandRun options =
      Vilc({"demo", "--out", tmp / "none", "--resume", "--runs", "3"});
  EXPECT_EQ(options.code, 2);
  EXPECT_THAT(options.err, HasSubstr("give no --full, --camera or --runs"));
  // A new demo never writes into a directory with files.
  const std::string busy = tmp / "busy";
  fs::create_directories(busy);
  const std::string kept = tmp.Write("busy/notes.txt", "mine");
  const testing::CommandRun fresh = Vilc({"demo", "--out", busy, "--camera", camera});
  EXPECT_EQ(fresh.code, 2);
  EXPECT_THAT(fresh.err, HasSubstr("--resume continues a demo there"));
  EXPECT_EQ(Read(kept), "mine");
  EXPECT_FALSE(fs::exists(busy + "/demo.json"));
  // A trial directory that holds a session of another experiment is neither
  // resumed nor touched.
  const std::string other = tmp / "other";
  fs::create_directories(other + "/sessions/learning_thesis_40");
  tmp.Write("other/demo.json",
            fmt::format(R"({{"schema": "vilc-demo/1", "mode": "default", "camera": "{}", "runs": 1,
"compute_time_s": 1.0, "invocations": 1}})",
                        camera));
  const std::string yaml =
      tmp.Write("other/sessions/learning_thesis_40/session.yaml",
                fmt::format("session: {{id: 0123456789abcdef0123456789abcdef}}\ndriver: sim\n"
                            "scenario: cobot\ncamera: {}\nlaw: thesis\n",
                            camera));
  const std::string before = Read(yaml);
  const testing::CommandRun foreign = Vilc({"demo", "--out", other, "--resume", "--quiet"});
  EXPECT_EQ(foreign.code, 2);
  EXPECT_THAT(foreign.err, HasSubstr("learning_thesis_40 is not a session of this demo"));
  EXPECT_EQ(Read(yaml), before);
  EXPECT_EQ(fs::directory_iterator(other + "/sessions/learning_thesis_40")->path().filename(),
            "session.yaml");
  // A directory another process works on is refused, and left as it is.
  {
    StatusOr<DirectoryLock> held = DirectoryLock::Acquire(other);
    ASSERT_TRUE(held.ok()) << held.status().ToString();
    const std::string state = Read(other + "/demo.json");
    const testing::CommandRun busy_demo = Vilc({"demo", "--out", other, "--resume", "--quiet"});
    EXPECT_EQ(busy_demo.code, 2);
    EXPECT_THAT(busy_demo.err, HasSubstr("is in use by another vilc process"));
    EXPECT_EQ(Read(other + "/demo.json"), state);
  }
  // --trials names trials of the demo.
  const testing::CommandRun unknown =
      Vilc({"demo", "--out", tmp / "unknown", "--camera", camera, "--trials", "learning_x_40"});
  EXPECT_EQ(unknown.code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("no trial 'learning_x_40' (its trials: learning_thesis_40, "
                                     "learning_norm-optimal_40, "
                                     "learning_norm-optimal+drift-prediction_40)"));
  EXPECT_FALSE(fs::exists(tmp / "unknown"));
  // A trial record made for other options is not taken as this demo's result.
  const std::string records = tmp / "records";
  fs::create_directories(records + "/trials");
  tmp.Write("records/demo.json", Read(other + "/demo.json"));
  const std::string foreign_record = tmp.Write(
      "records/trials/learning_thesis_40.json",
      R"({"schema": "vilc-demo-trial/1", "trial": {"name": "learning_thesis_40", "kind": "learning",
"law": "thesis", "speed": 0.4, "max_runs": 100, "learning": true, "static_mount": false,
"camera": "photonfocus.yaml"}, "compute_time_s": 1.0, "summary": {}})");
  const testing::CommandRun mismatch = Vilc({"demo", "--out", records, "--resume", "--quiet"});
  EXPECT_EQ(mismatch.code, 2);
  EXPECT_THAT(mismatch.err, HasSubstr(foreign_record + " is a trial of another demo"));
  EXPECT_FALSE(fs::exists(records + "/sessions"));
  tmp.Write("records/trials/learning_thesis_40.json", "{\"schema\": \"vilc-demo-trial/1\"");
  const testing::CommandRun truncated = Vilc({"demo", "--out", records, "--resume", "--quiet"});
  EXPECT_EQ(truncated.code, 2);
  EXPECT_THAT(truncated.err, HasSubstr(foreign_record));
}

// demo.json is read field by field with ranges: a bad value names the file
// and the field, not nlohmann's "[json.exception.type_error.302] ...".
TEST(Demo, ADemoJsonWithBadValuesIsAnErrorNamingTheField) {
  testing::TempDir tmp;
  int count = 0;
  for (
      const auto& [fields, expected] : std::vector<std::pair<std::string, std::string>>{
          {R"("mode": "default", "camera": "", "runs": -5, "compute_time_s": 1.0, "invocations": 1)",
           "demo.json: runs: must be in [0, 10000] runs, got -5"},
          {R"("mode": "default", "camera": "", "runs": 1, "compute_time_s": null, "invocations": 1)",
           "demo.json: compute_time_s: expected a number, got null"},
          {R"("mode": "default", "camera": "", "runs": 1, "compute_time_s": -3, "invocations": 1)",
           "demo.json: compute_time_s: must be in [0, 32000000] s, got -3"},
          {R"("mode": "fast", "camera": "", "runs": 1, "compute_time_s": 1, "invocations": 1)",
           "demo.json: mode: expected \"default\" or \"full\", got \"fast\""},
          {R"("mode": "default", "camera": "", "runs": 1, "compute_time_s": 1, "invocations": 4294967297)",
           "demo.json: invocations: expected an integer, got 4294967297"},
          {R"("mode": "default", "camera": "", "runs": 1, "compute_time_s": 1, "invocations": 1,
"trial_time_s": {"learning_thesis_40": "long"})",
           "demo.json: trial_time_s.learning_thesis_40: expected a number, got string"},
          {R"("mode": "default",, "runs": 1)",
           "demo.json: not valid JSON: parse error at line 1, column "}}) {
    const std::string name = fmt::format("d{}", ++count);
    const std::string dir = tmp / name;
    fs::create_directories(dir);
    tmp.Write(name + "/demo.json", "{\"schema\": \"vilc-demo/1\", " + fields + "}");
    const testing::CommandRun run = Vilc({"demo", "--out", dir, "--resume", "--quiet"});
    EXPECT_EQ(run.code, 2) << fields;
    EXPECT_THAT(run.err, HasSubstr(dir + "/" + expected)) << fields;
    EXPECT_THAT(run.err, Not(HasSubstr("json.exception"))) << fields;
    EXPECT_FALSE(fs::exists(dir + "/sessions")) << fields;
  }
}

// Copies what `vilc sim run` recorded into a session's run directory, as a
// user of a real cell drops the robot's images and joint log there.
void DropRecording(const std::string& recording, const std::string& run_dir) {
  fs::copy(recording + "/images", run_dir + "/images", fs::copy_options::recursive);
  fs::copy_file(recording + "/joints.csv", run_dir + "/joints.csv");
}

TEST(SessionFiles, TheFileWorkflowOfARealCellFromTheCommandLine) {
  SKIP_WHEN_SANITIZED();
  testing::TempDir tmp;
  // The simulated robot's camera, and the user's files of the cell.
  const std::string camera = tmp.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo);
  fs::create_directories(tmp / "cell");
  tmp.Write("cell/cam.yaml", testing::kSmallPhotonfocusCameraInfo);
  fs::copy_file(std::string(VILC_SOURCE_DIR) + "/configs/rigs/irb120_photonfocus.yaml",
                tmp / "cell/rig.yaml");
  ASSERT_EQ(Vilc({"sim", "path", "--scenario", "cobot", "--out", tmp / "cell/task.csv"}).code, 0);
  const std::string config = tmp.Write("cell/cell.yaml", R"(driver: files
camera: cam.yaml
rig: rig.yaml
trajectory: task.csv
payload_mass: 0.45
law: norm-optimal
safety: {max_step: 0.2}
stop: {max_runs: 2, position_ate: 1.0e-9, rotation_ate: 1.0e-9}
map: {max_features: 400}
)");
  const std::string created_in = tmp / "cell_session";
  const testing::CommandRun created =
      Vilc({"run", "--config", config, "--out", created_in, "--quiet"});
  ASSERT_EQ(created.code, 0) << created.err;
  EXPECT_THAT(created.out, HasSubstr("waiting for the recording of run 0"));
  // The session keeps copies of its files: the user's may go, and the
  // session may move (to the robot's PC, say) before the first recording.
  fs::remove_all(tmp / "cell");
  const std::string s = tmp / "moved_session";
  fs::rename(created_in, s);
  const testing::CommandRun next = Vilc({"session", "next", s, "--quiet"});
  ASSERT_EQ(next.code, 0) << next.err;
  EXPECT_THAT(next.out, HasSubstr(s + "/reference/commanded.csv"));
  EXPECT_TRUE(fs::exists(s + "/reference/commanded.mod"));

  // The "robot": the simulated cobot cell executes each command.
  std::vector<std::string> recordings;
  for (int run = 0; run <= 2; ++run) {
    const std::string dir = run == 0 ? s + "/reference" : fmt::format("{}/iter_{:04d}", s, run);
    const std::string recording = tmp / fmt::format("robot_run_{}", run);
    ASSERT_EQ(Vilc({"sim", "run", "--scenario", "cobot", "--camera", camera, "--commanded",
                    dir + "/commanded.csv", "--run", std::to_string(run), "--out", recording})
                  .code,
              0);
    DropRecording(recording, dir);
    recordings.push_back(recording);
    const testing::CommandRun update = Vilc({"session", "update", s, "--quiet"});
    ASSERT_EQ(update.code, 0) << update.err;
    if (run < 2) {
      EXPECT_THAT(update.out, HasSubstr(fmt::format("iter_{:04d}/commanded.csv", run + 1)));
    } else {
      EXPECT_THAT(update.out, HasSubstr("learning has stopped"));
    }
  }
  // The estimated ATE of each run against the truth the simulator kept.
  ASSERT_EQ(Vilc({"report", s}).code, 0);
  const nlohmann::json trial = TrialOf(s);
  ASSERT_EQ(trial["runs"].size(), 2U);
  for (int run = 1; run <= 2; ++run) {
    // Waypoint by waypoint (the runs' timestamps differ: no association).
    StatusOr<std::vector<StampedPose>> reference =
        ReadTumTrajectory(recordings[0] + "/truth/camera_poses.tum");
    StatusOr<std::vector<StampedPose>> current =
        ReadTumTrajectory(recordings[run] + "/truth/camera_poses.tum");
    ASSERT_TRUE(reference.ok() && current.ok());
    std::vector<Pose> a, b;
    for (size_t i = 0; i < reference->size(); ++i) {
      a.push_back((*reference)[i].pose);
      b.push_back((*current)[i].pose);
    }
    StatusOr<TrajectoryError> ate = ComputeTrajectoryError(a, b);
    ASSERT_TRUE(ate.ok());
    const double truth = ate->ate_position;
    const double estimated = trial["runs"][run - 1]["ate_estimated"]["position_m"].get<double>();
    EXPECT_NEAR(estimated, truth, 0.3 * truth + 2e-4) << "run " << run;
  }
  // Table 4.7 with the configured payload, from the session's copy of the rig.
  ExpectTcpAccelerationOfTable47(
      s, std::string(VILC_SOURCE_DIR) + "/configs/rigs/irb120_photonfocus.yaml", 0.45, trial);
}

// A files cell in a temporary directory: the small camera, the shipped rig
// and the cobot path as its task; `body` is its experiment configuration.
struct FilesCellDir {
  FilesCellDir()
      : camera(tmp.Write("small.yaml", testing::kSmallPhotonfocusCameraInfo)),
        rig(std::string(VILC_SOURCE_DIR) + "/configs/rigs/irb120_photonfocus.yaml"),
        body(fmt::format("driver: files\ncamera: {}\nrig: {}\ntrajectory: task.csv\n", camera,
                         rig)) {
    EXPECT_EQ(Vilc({"sim", "path", "--scenario", "cobot", "--out", tmp / "task.csv"}).code, 0);
  }
  testing::TempDir tmp;
  std::string camera, rig, body;
};

TEST(SessionFiles, BadConfigurationIsAClearErrorAndNoSessionIsMade) {
  const FilesCellDir cell;
  const testing::TempDir& tmp = cell.tmp;
  const std::string& camera = cell.camera;
  const std::string& rig = cell.rig;
  const std::string& body = cell.body;
  // Unknown keys and out-of-range gains: exit 2, no session.
  const std::string unknown = tmp.Write("unknown.yaml", body + "lawz: thesis\n");
  testing::CommandRun bad = Vilc({"run", "--config", unknown, "--out", tmp / "u"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("unknown.yaml"));
  EXPECT_THAT(bad.err, HasSubstr("lawz"));
  const std::string gain = tmp.Write("gain.yaml", body + "gains: {kp: 5}\n");
  bad = Vilc({"run", "--config", gain, "--out", tmp / "g"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("gains.kp"));
  // A file that does not load names itself (a missing one, a broken one).
  const std::string no_camera = tmp.Write(
      "no_camera.yaml", fmt::format("driver: files\ncamera: {}\nrig: {}\ntrajectory: task.csv\n",
                                    tmp / "none.yaml", rig));
  bad = Vilc({"run", "--config", no_camera, "--out", tmp / "c"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr(tmp / "none.yaml"));
  const std::string broken_task = tmp.Write("broken.csv", "t,q1\n0,0\n");
  const std::string broken =
      tmp.Write("broken.yaml", fmt::format("driver: files\ncamera: {}\nrig: {}\ntrajectory: {}\n",
                                           camera, rig, broken_task));
  bad = Vilc({"run", "--config", broken, "--out", tmp / "b"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr(broken_task));
  const std::string broken_camera = tmp.Write("broken_camera.yaml", "image_width: wide\n");
  const std::string sim = tmp.Write(
      "sim.yaml", fmt::format("driver: sim\nscenario: cobot\ncamera: {}\n", broken_camera));
  bad = Vilc({"run", "--config", sim, "--out", tmp / "m"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr(broken_camera));
  EXPECT_FALSE(fs::exists(tmp / "u") || fs::exists(tmp / "g") || fs::exists(tmp / "c") ||
               fs::exists(tmp / "b") || fs::exists(tmp / "m"));
}

// A task outside the joint limits is found when the cell opens: the session
// made for it is removed, and the corrected retry makes it.
TEST(SessionFiles, ATaskOutsideTheLimitsLeavesNoSessionAndTheRetryWorks) {
  const FilesCellDir cell;
  const testing::TempDir& tmp = cell.tmp;
  const std::string task = Read(tmp / "task.csv");
  // Joint 1 of the first waypoint at 10 rad (the IRB 120's limit is 2.87 rad).
  const size_t first = task.find('\n') + 1;
  const size_t q1 = task.find(',', first) + 1;
  const std::string outside = task.substr(0, q1) + "10.0" + task.substr(task.find(',', q1));
  tmp.Write("task.csv", outside);
  const std::string config = tmp.Write("cell.yaml", cell.body);
  testing::CommandRun bad = Vilc({"run", "--config", config, "--out", tmp / "s"});
  EXPECT_NE(bad.code, 0);
  EXPECT_THAT(bad.err, HasSubstr("limit"));
  EXPECT_FALSE(fs::exists(tmp / "s"));
  fs::create_directory(tmp / "empty");
  bad = Vilc({"run", "--config", config, "--out", tmp / "empty"});
  EXPECT_NE(bad.code, 0);
  EXPECT_TRUE(fs::exists(tmp / "empty"));
  EXPECT_TRUE(fs::is_empty(tmp / "empty"));
  tmp.Write("task.csv", task);
  const testing::CommandRun retry = Vilc({"run", "--config", config, "--out", tmp / "s"});
  EXPECT_EQ(retry.code, 0) << retry.err;
  EXPECT_TRUE(fs::exists(tmp / "s/reference/commanded.csv"));
}

TEST(SessionFiles, BadRecordingIsAClearErrorAndNothingIsOverwritten) {
  const FilesCellDir cell;
  const testing::TempDir& tmp = cell.tmp;
  const std::string config = tmp.Write("cell.yaml", cell.body + "stop: {max_runs: 2}\n");
  const std::string s = tmp / "s";
  ASSERT_EQ(Vilc({"run", "--config", config, "--out", s, "--quiet"}).code, 0);
  // An existing session is never overwritten by a new one.
  testing::CommandRun bad = Vilc({"run", "--config", config, "--out", s});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("not empty"));
  const std::string recording = tmp / "rec";
  ASSERT_EQ(Vilc({"sim", "run", "--scenario", "cobot", "--camera", cell.camera, "--run", "0",
                  "--out", recording})
                .code,
            0);
  DropRecording(recording, s + "/reference");
  // A missing image names the file; the status stays as it was.
  fs::remove(s + "/reference/images/0005.png");
  const std::string status = Read(s + "/reference/status.yaml");
  bad = Vilc({"session", "update", s});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("reference/images/0005.png is missing"));
  EXPECT_EQ(Read(s + "/reference/status.yaml"), status);
  fs::copy_file(recording + "/images/0005.png", s + "/reference/images/0005.png");
  // An edited command (here the robot program) is refused: the recording
  // would not be of the checked command.
  const std::string program = Read(s + "/reference/commanded.mod");
  tmp.Write("s/reference/commanded.mod", program + "! edited\n");
  bad = Vilc({"session", "update", s});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("reference/commanded.mod differs"));
  EXPECT_EQ(Read(s + "/reference/status.yaml"), status);
  tmp.Write("s/reference/commanded.mod", program);
  // A truncated joint log names the file.
  const std::string log = Read(s + "/reference/joints.csv");
  tmp.Write("s/reference/joints.csv", log.substr(0, log.size() / 2));
  bad = Vilc({"session", "update", s});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("reference/joints.csv"));
  EXPECT_EQ(Read(s + "/reference/status.yaml"), status);
  // A session another process works on is refused; a report may read it.
  {
    StatusOr<DirectoryLock> held = DirectoryLock::Acquire(s);
    ASSERT_TRUE(held.ok()) << held.status().ToString();
    bad = Vilc({"session", "update", s});
    EXPECT_EQ(bad.code, 2);
    EXPECT_THAT(bad.err, HasSubstr("is in use by another vilc process"));
    bad = Vilc({"resume", s});
    EXPECT_EQ(bad.code, 2);
    EXPECT_THAT(bad.err, HasSubstr("is in use by another vilc process"));
    EXPECT_EQ(Read(s + "/reference/status.yaml"), status);
  }
  // A run directory from another session is refused.
  const std::string other = tmp / "other";
  ASSERT_EQ(Vilc({"run", "--config", config, "--out", other, "--quiet"}).code, 0);
  fs::remove_all(s + "/reference");
  fs::copy(other + "/reference", s + "/reference", fs::copy_options::recursive);
  bad = Vilc({"session", "update", s});
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("another session"));
}

}  // namespace
}  // namespace vilc
