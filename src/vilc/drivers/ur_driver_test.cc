#include "vilc/drivers/ur_driver.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "vilc/drivers/ur_rtde.h"
#include "vilc/drivers/ur_standin.h"
#include "vilc/sim/simulated_cell.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// RTDE carries joints and timestamps as IEEE binary64, so the joints arrive
// bit-exact; a time is the difference of two controller timestamps
// (uptime + t), which rounds t to the spacing of doubles near the uptime.
constexpr double kJointTolerance = 0.0;
constexpr double kTimeTolerance = 1e-9;  // s
// s: the driver's timeout in the fault tests, long enough for a loaded or
// sanitized build's stand-in to stream without a gap that long.
constexpr double kFaultTimeout = 1.5;

// A blend radius at the interior waypoints (m): the stand-in runs the cell fly-by.
constexpr double kFlyByBlend = 0.01;

class UrDriverTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    StatusOr<Scenario> scenario = LoadScenarioByName("thesis");
    VILC_CHECK(scenario.ok(), "{}", scenario.status().ToString());
    scenario_ = new Scenario(*scenario);
    StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(*scenario, false);
    VILC_CHECK(cell.ok(), "{}", cell.status().ToString());
    cell_ = std::move(cell).value().release();
  }
  static void TearDownTestSuite() {
    delete cell_;
    delete scenario_;
  }

  void StartStandIn(std::vector<StandInFault> faults = {}, UrStandInConfig config = {},
                    double time_scale = 0.0) {
    StandInOptions options;
    options.time_scale = time_scale;
    options.scenario = *scenario_;
    options.faults = std::move(faults);
    StatusOr<std::unique_ptr<UrStandIn>> standin = StartUrStandIn(options, config);
    ASSERT_TRUE(standin.ok()) << standin.status().ToString();
    standin_ = std::move(standin).value();
  }
  void TearDown() override {
    if (standin_) {
      standin_->Stop();
    }
  }

  UrRobotOptions Options(double timeout_s = 2.0) const {
    UrRobotOptions o;
    o.host = "127.0.0.1";
    const std::map<std::string, int> ports = standin_->ports();
    o.port = ports.at("rtde");
    o.script_port = ports.at("script");
    o.dashboard_port = ports.at("dashboard");
    o.timeout_s = timeout_s;
    // The thesis scenario passes its waypoints on the fly: blended moves.
    o.script.blend_radius = kFlyByBlend;
    return o;
  }
  std::unique_ptr<UrRobotDriver> Driver(UrRobotOptions o, double speed = -1.0) const {
    return std::make_unique<UrRobotDriver>(std::move(o), cell_->rig().robot,
                                           speed > 0.0 ? speed : scenario_->timing.speed_override);
  }
  RunPlan Plan(int run) const { return {run, cell_->nominal_waypoints(), ""}; }
  std::string Where() const { return fmt::format("UR controller 127.0.0.1:{}", Options().port); }

  // The motion equals what the simulated cell gives for the same command and run.
  void ExpectSimulatedMotion(const RobotMotion& motion, int run) const {
    StatusOr<SimulatedRun> truth =
        cell_->Execute(cell_->nominal_waypoints(), run, RunRequest{.images = false});
    ASSERT_TRUE(truth.ok());
    ASSERT_EQ(motion.measured.joints.size(), truth->waypoints.size());
    ASSERT_EQ(motion.measured.times.size(), truth->waypoints.size());
    for (size_t i = 0; i < truth->waypoints.size(); ++i) {
      EXPECT_LE(
          (motion.measured.joints[i] - truth->waypoints[i].measured_joints).cwiseAbs().maxCoeff(),
          kJointTolerance)
          << i;
      EXPECT_NEAR(motion.measured.times[i], truth->waypoints[i].time, kTimeTolerance) << i;
    }
    EXPECT_TRUE(motion.true_camera_poses.empty());
  }

  // Executes `plan` expecting success and the simulated motion.
  void ExpectRunSucceeds(UrRobotDriver& driver, int run) const {
    StatusOr<std::optional<RobotMotion>> motion = driver.Execute(Plan(run));
    ASSERT_TRUE(motion.ok()) << motion.status().ToString();
    ASSERT_TRUE(motion->has_value());
    ExpectSimulatedMotion(**motion, run);
    EXPECT_TRUE(driver.State().ready());
  }

  static Scenario* scenario_;
  static SimulatedCell* cell_;
  std::unique_ptr<UrStandIn> standin_;
};
Scenario* UrDriverTest::scenario_ = nullptr;
SimulatedCell* UrDriverTest::cell_ = nullptr;

TEST_F(UrDriverTest, ExecutesTheThesisCommandLikeTheSimulatedCell) {
  StartStandIn();
  std::unique_ptr<UrRobotDriver> driver = Driver(Options());
  EXPECT_EQ(driver->State().health, DriverHealth::kDisconnected);
  std::vector<int> reported;
  driver->SetWaypointListener([&](int w, int64_t /*ns*/) {
    reported.push_back(w);
    return Status::Ok();
  });
  ExpectRunSucceeds(*driver, 1);
  ASSERT_EQ(reported.size(), 23U);
  for (int w = 0; w < 23; ++w) {
    EXPECT_EQ(reported[static_cast<size_t>(w)], w);
  }
  ASSERT_TRUE(standin_->last_program().has_value());
  EXPECT_EQ(standin_->last_program()->run, 1);
  // Another run right after, the reference run with its own truth.
  ExpectRunSucceeds(*driver, 0);
  // An e-Series streams at up to 500 Hz: the same joints and times.
  UrRobotOptions fast = Options();
  fast.frequency = 500.0;
  ExpectRunSucceeds(*Driver(fast), 1);
}

// Paced: the run takes time_scale x the motion's duration of wall time.
// The program's speeds and blend radii shape the stand-in's motion: r = 0
// stops at every waypoint (the cell runs stop-and-go), and another speed
// override is another timing.
TEST_F(UrDriverTest, TheProgramsSpeedAndBlendShapeTheMotion) {
  StartStandIn();
  Scenario stop_and_go = *scenario_;
  stop_and_go.timing.profile = TimingProfile::kQuinticStopAndGo;
  stop_and_go.timing.speed_override = 0.25;
  const std::unique_ptr<SimulatedCell> cell = SimulatedCell::Create(stop_and_go, false).value();
  UrRobotOptions stopping = Options();
  stopping.script.blend_radius = 0.0;
  StatusOr<std::optional<RobotMotion>> motion = Driver(stopping, 0.25)->Execute(Plan(2));
  ASSERT_TRUE(motion.ok()) << motion.status().ToString();
  const SimulatedRun truth =
      cell->Execute(cell->nominal_waypoints(), 2, RunRequest{.images = false}).value();
  ASSERT_EQ((*motion)->measured.times.size(), truth.waypoints.size());
  for (size_t i = 0; i < truth.waypoints.size(); ++i) {
    EXPECT_NEAR((*motion)->measured.times[i], truth.waypoints[i].time, kTimeTolerance) << i;
    EXPECT_LE(
        ((*motion)->measured.joints[i] - truth.waypoints[i].measured_joints).cwiseAbs().maxCoeff(),
        kJointTolerance)
        << i;
  }
  // Not the fly-by timing at the scenario's speed.
  const SimulatedRun fly_by =
      cell_->Execute(cell_->nominal_waypoints(), 2, RunRequest{.images = false}).value();
  EXPECT_GT(truth.waypoints.back().time, 1.5 * fly_by.waypoints.back().time);
}

TEST_F(UrDriverTest, PacedStandInRunsInScaledTime) {
  StatusOr<JointTrajectory> trajectory = cell_->Plan(cell_->nominal_waypoints());
  ASSERT_TRUE(trajectory.ok());
  const double scale = 0.4 / trajectory->duration();  // 0.4 s of wall time
  StartStandIn({}, {}, scale);
  std::unique_ptr<UrRobotDriver> driver = Driver(Options());
  const auto start = std::chrono::steady_clock::now();
  ExpectRunSucceeds(*driver, 3);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(wall, 0.4);
  EXPECT_LT(wall, 4.0);
}

// A program outside the subset does not run: the controller says why.
TEST_F(UrDriverTest, AProgramOutsideTheSubsetIsRefusedWithATextMessage) {
  StartStandIn();
  StatusOr<RtdeClient> client = RtdeClient::Connect("127.0.0.1", Options().port, 1.0);
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE(client->NegotiateProtocol().ok());
  ASSERT_TRUE(client->SetupOutputs(125.0, {"timestamp", "runtime_state"}).ok());
  ASSERT_TRUE(client->Start().ok());
  // Sent on a connection that stays open: the program runs at its `end` line.
  StatusOr<UrTcpSocket> script = UrTcpSocket::Connect("127.0.0.1", Options().script_port, 1.0);
  ASSERT_TRUE(script.ok());
  ASSERT_TRUE(
      script->WriteAll("def bad():\n  vilc_run = 1\n  movel([0, 0, 0, 0, 0, 0])\nend\n", 1.0).ok());
  std::vector<RtdeTextMessage> messages;
  for (int i = 0; i < 1000 && messages.empty(); ++i) {
    StatusOr<std::vector<RtdeValue>> values = client->Receive(1.0);
    ASSERT_TRUE(values.ok()) << values.status().ToString();
    EXPECT_EQ((*values)[1].unsigned_integer, kUrRuntimeStopped);
    messages = client->TakeMessages();
  }
  ASSERT_EQ(messages.size(), 1U);
  EXPECT_EQ(messages[0].message,
            "Compile error: line 3: unknown function 'movel' (not in the stand-in's URScript "
            "subset)");
  EXPECT_EQ(messages[0].level, 0);
  EXPECT_FALSE(standin_->last_program().has_value());
}

TEST_F(UrDriverTest, BlendedProgramAndOldControllerWithProtocolOne) {
  UrStandInConfig old;
  old.max_protocol = 1;
  old.version = {3, 15, 7, 0};
  StartStandIn({}, old);
  UrRobotOptions o = Options();
  o.script.blend_radius = 0.01;
  std::unique_ptr<UrRobotDriver> driver = Driver(o);
  ExpectRunSucceeds(*driver, 2);
  EXPECT_EQ(standin_->last_program()->moves[3].r, 0.01);
  // A CB3 streams RTDE at 125 Hz at most.
  o.frequency = 500.0;
  StatusOr<std::optional<RobotMotion>> refused = Driver(o)->Execute(Plan(2));
  EXPECT_EQ(refused.status().message(),
            Where() +
                ": frequency 500 Hz is above the 125 Hz of a CB3 controller (version "
                "3.15.7.0)");
}

TEST_F(UrDriverTest, UnknownRtdeVariableIsNotFound) {
  StartStandIn();
  StatusOr<RtdeClient> client = RtdeClient::Connect("127.0.0.1", Options().port, 1.0);
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE(client->NegotiateProtocol().ok());
  EXPECT_EQ(client->protocol(), 2);
  EXPECT_EQ(client->SetupOutputs(125.0, {"timestamp", "actual_joint_jerk"}).message(),
            "RTDE output setup: the controller has no variable 'actual_joint_jerk' (NOT_FOUND)");
}

TEST_F(UrDriverTest, DroppedConnectionIsReportedAndTheRunResumes) {
  StartStandIn({{StandInFaultKind::kDropConnection, -1, 5, 0.0}});
  std::unique_ptr<UrRobotDriver> driver = Driver(Options(kFaultTimeout));
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().message(),
            Where() +
                ": RTDE connection lost at waypoint 5 (5 of 23 waypoints reached): "
                "connection closed; the program was stopped over the dashboard");
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
  EXPECT_EQ(driver->State().reason, failed.status().message());
  ExpectRunSucceeds(*driver, 1);
}

TEST_F(UrDriverTest, ControllerErrorIsReportedWithItsMessageAndTheRunResumes) {
  StartStandIn({{StandInFaultKind::kControllerError, 1, 7, 0.0}});
  std::unique_ptr<UrRobotDriver> driver = Driver(Options(kFaultTimeout));
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().message(),
            Where() +
                ": program vilc_run_1 stopped at waypoint 7 (7 of 23 waypoints reached) "
                "without its end marker: controller message (Controller): vilc_run_1: "
                "runtime error at waypoint 7: controller fault simulated by the stand-in; "
                "the program was stopped over the dashboard");
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
  ExpectRunSucceeds(*driver, 1);
}

TEST_F(UrDriverTest, ProtectiveStopNeedsTheOperatorToUnlock) {
  StartStandIn({{StandInFaultKind::kProtectiveStop, -1, 3, 0.0}});
  std::unique_ptr<UrRobotDriver> driver = Driver(Options(kFaultTimeout));
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().message(),
            Where() +
                ": protective stop at waypoint 3 (3 of 23 waypoints reached): safety mode "
                "PROTECTIVE_STOP; inspect the cell, then unlock it on the teach pendant "
                "or with the dashboard's 'unlock protective stop' (vilc never unlocks "
                "it); the program was stopped over the dashboard");
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
  // The driver did not unlock it: the next run is refused until the operator does.
  StatusOr<std::optional<RobotMotion>> refused = driver->Execute(Plan(1));
  EXPECT_THAT(refused.status().message(),
              StartsWith(Where() + ": protective stop before the program started: safety mode "
                                   "PROTECTIVE_STOP; inspect the cell"));
  StatusOr<UrDashboardClient> dashboard =
      UrDashboardClient::Connect("127.0.0.1", Options().dashboard_port, 1.0);
  ASSERT_TRUE(dashboard.ok());
  EXPECT_EQ(*dashboard->SafetyStatus(), "PROTECTIVE_STOP");
  ASSERT_TRUE(dashboard->UnlockProtectiveStop().ok());
  EXPECT_EQ(*dashboard->SafetyStatus(), "NORMAL");
  EXPECT_EQ(*dashboard->RobotMode(), "RUNNING");
  ExpectRunSucceeds(*driver, 1);
}

TEST_F(UrDriverTest, SlowControllerTimesOutAndTheRunResumes) {
  StartStandIn({{StandInFaultKind::kSlow, -1, 4, 2.0 * kFaultTimeout}});
  std::unique_ptr<UrRobotDriver> driver = Driver(Options(kFaultTimeout));
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(
      failed.status().message(),
      Where() + fmt::format(": timeout at waypoint 4 (4 of 23 waypoints reached): no RTDE data "
                            "package for {} s; the program was stopped over the dashboard",
                            kFaultTimeout));
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
  ExpectRunSucceeds(*driver, 1);
}

// A run that goes on and on: a stand-in 20 times slower than real time
// (packages 0.16 s apart; waypoint 1 comes seconds after waypoint 0).
TEST_F(UrDriverTest, ARunThatDoesNotEndTimesOut) {
  StartStandIn({}, {}, 20.0);
  UrRobotOptions o = Options();
  o.run_timeout_s = 0.5;
  std::unique_ptr<UrRobotDriver> driver = Driver(o);
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  EXPECT_EQ(failed.status().message(),
            Where() +
                ": the run did not end within run_timeout_s = 0.5 s at waypoint 1 (1 of 23 "
                "waypoints reached); the program was stopped over the dashboard");
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
}

TEST_F(UrDriverTest, AFailingListenerStopsTheRun) {
  StartStandIn();
  std::unique_ptr<UrRobotDriver> driver = Driver(Options());
  driver->SetWaypointListener(
      [](int w, int64_t /*ns*/) { return w == 2 ? IoError("camera gone") : Status::Ok(); });
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  EXPECT_EQ(failed.status().message(),
            Where() +
                ": run 1: waypoint 2: camera gone; the program was stopped over the "
                "dashboard");
}

// The guard refuses before anything is sent: the stand-in sees no connection.
TEST_F(UrDriverTest, GuardRefusesBeforeConnecting) {
  StartStandIn();
  std::unique_ptr<UrRobotDriver> driver = Driver(Options());
  RunPlan plan = Plan(1);
  plan.commanded[4][1] = 10.0;
  EXPECT_THAT(driver->Execute(plan).status().message(),
              HasSubstr("waypoint 4, joint 2 (joint_2): 10.000000 rad is above the upper limit"));
  plan = Plan(1);
  plan.commanded[2][0] = std::nan("");
  EXPECT_THAT(driver->Execute(plan).status().message(),
              HasSubstr("waypoint 2, joint 1 (joint_1): nan is not a finite position"));
  plan = Plan(1);
  plan.commanded[6] = JointVector::Zero(5);
  EXPECT_EQ(driver->Execute(plan).status().message(),
            "waypoint 6: 5 joint values for a robot with 6 joints");
  StatusOr<std::optional<RobotMotion>> fast = Driver(Options(), 0.6)->Execute(Plan(1));
  EXPECT_EQ(fast.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(fast.status().message(), "speed override 0.6 is above the speed cap 0.5");
  EXPECT_EQ(standin_->connections(), 0);
  EXPECT_EQ(driver->State().health, DriverHealth::kDisconnected);
}

TEST_F(UrDriverTest, DryRunWritesTheProgramAndTheChecks) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / fmt::format("vilc_ur_dry_{}", ::getpid());
  UrRobotOptions o;
  o.host = "192.0.2.1";  // never contacted
  RunPlan plan = Plan(4);
  plan.run_dir = dir.string();
  ASSERT_TRUE(Driver(o)->DryRun(plan).ok());
  std::ifstream script(dir / "program.script");
  std::stringstream text;
  text << script.rdbuf();
  StatusOr<UrScriptProgram> program = InterpretUrScript(text.str());
  ASSERT_TRUE(program.ok());
  EXPECT_EQ(program->run, 4);
  const nlohmann::json checks = nlohmann::json::parse(std::ifstream(dir / "command_checks.json"));
  EXPECT_TRUE(checks["passed"].get<bool>());
  EXPECT_EQ(checks["checks"].size(), 3U + 23U);
  // A refused command: the checks say why, and no program is written.
  std::filesystem::remove_all(dir);
  plan.commanded[1][2] = -10.0;
  EXPECT_THAT(Driver(o)->DryRun(plan).message(), HasSubstr("waypoint 1, joint 3"));
  EXPECT_FALSE(std::filesystem::exists(dir / "program.script"));
  const nlohmann::json refused = nlohmann::json::parse(std::ifstream(dir / "command_checks.json"));
  EXPECT_FALSE(refused["passed"].get<bool>());
  EXPECT_EQ(refused["checks"].back()["check"], "waypoints");
  EXPECT_THAT(refused["checks"].back()["message"].get<std::string>(),
              HasSubstr("below the lower limit"));
  std::filesystem::remove_all(dir);
}

TEST(UrRobotOptions, SettingsAreParsedAndBadOnesNamed) {
  DriverConfig config{"ur",
                      {{"host", "10.0.0.2"},
                       {"pulse_ms", "5"},
                       {"frequency", "500"},
                       {"blend_radius", "0.01"},
                       {"port", "30014"}}};
  StatusOr<UrRobotOptions> o = UrRobotOptionsFromSettings(config);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->host, "10.0.0.2");
  EXPECT_EQ(o->script.pulse_s, 0.005);
  EXPECT_EQ(o->frequency, 500.0);
  EXPECT_EQ(o->port, 30014);
  EXPECT_EQ(o->script_port, 30002);
  EXPECT_EQ(o->dashboard_port, 29999);
  EXPECT_EQ(o->speed_cap, 0.5);
  config.settings["speed"] = "1";
  EXPECT_THAT(UrRobotOptionsFromSettings(config).status().message(),
              StartsWith("robot: the ur driver has no setting 'speed'"));
  config.settings.erase("speed");
  config.settings["timeout_s"] = "soon";
  EXPECT_EQ(UrRobotOptionsFromSettings(config).status().message(),
            "robot: timeout_s 'soon' is not a number");
  config.settings.erase("timeout_s");
  config.settings["frequency"] = "1000";
  EXPECT_EQ(UrRobotOptionsFromSettings(config).status().message(),
            "robot: frequency 1000 Hz is outside (0, 500]");
  EXPECT_EQ(UrRobotOptionsFromSettings({"ur", {}}).status().message(),
            "robot: the ur driver needs a 'host' (the controller's address)");
}

}  // namespace
}  // namespace vilc
