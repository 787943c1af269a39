// The ABB driver against the ABB stand-in on loopback: a run of the thesis
// scenario end to end (the joints equal the simulated cell's), each fault
// and the run again, the refusals before anything is sent, the dry run.

#include "vilc/drivers/abb_driver.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <unistd.h>

#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "vilc/drivers/abb_rapid.h"
#include "vilc/drivers/abb_rws_client.h"
#include "vilc/drivers/abb_standin.h"
#include "vilc/sim/simulated_cell.h"
#include "vilc/util/file_io.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kRadPerDegree = 3.14159265358979323846 / 180.0;
// What the protocol carries: the controller holds the commanded waypoints
// as floats of degrees (half an ulp below 256 degrees: 2^-17 degrees) and
// the log has NumToStr(float, 4) of the measured joints (half of 1e-4
// degrees plus the float's half ulp); the measured joints follow the
// rounded command about one to one.
constexpr double kHalfUlpDegrees = 0x1p-17;
constexpr double kJointToleranceRad = (0.5e-4 + 2.0 * kHalfUlpDegrees) * kRadPerDegree;
// The times: half of the 4th decimal, the float's half ulp below 32 s, and
// the timing's change with the rounded command (a few microseconds).
constexpr double kTimeToleranceS = 0.5e-4 + 0x1p-20 + 5e-6;
// Call timeouts in the slow-controller test: long enough for a loaded or
// sanitized build to answer every normal call, and the slow fault delays
// answers by more than this.
constexpr double kFaultTimeoutS = 1.0;
constexpr double kSlowDelayS = 2.0;

class AbbDriverTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    StatusOr<Scenario> scenario = LoadScenarioByName("thesis");
    VILC_CHECK(scenario.ok(), "{}", scenario.status().ToString());
    scenario_ = new Scenario(*scenario);
    StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(*scenario_, false);
    VILC_CHECK(cell.ok(), "{}", cell.status().ToString());
    cell_ = std::move(cell).value().release();
  }
  static void TearDownTestSuite() {
    delete cell_;
    delete scenario_;
  }
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           fmt::format("vilc_abb_{}_{}", ::getpid(),
                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    Start({});
  }
  void TearDown() override {
    stand_in_.reset();
    std::filesystem::remove_all(dir_);
  }

  void Start(std::vector<StandInFault> faults, const std::string& password = "robotics",
             double time_scale = 0.0, int robotware = 6) {
    stand_in_.reset();
    StandInOptions options;
    options.scenario = *scenario_;
    options.password = password;
    options.time_scale = time_scale;
    options.faults = std::move(faults);
    StatusOr<std::unique_ptr<AbbStandIn>> stand_in = StartAbbStandInWithPanel(options, robotware);
    ASSERT_TRUE(stand_in.ok()) << stand_in.status().ToString();
    stand_in_ = std::move(stand_in).value();
  }
  int port() const { return stand_in_->ports().at("rws"); }

  std::unique_ptr<AbbRobotDriver> Driver(const std::map<std::string, std::string>& settings = {},
                                         double speed = -1.0) const {
    DriverConfig config;
    config.driver = "abb";
    config.settings = {{"host", "127.0.0.1"}, {"port", std::to_string(port())}, {"zone", "z5"}};
    for (const auto& [key, value] : settings) {
      config.settings[key] = value;
    }
    StatusOr<AbbOptions> options = AbbOptionsFromSettings(config);
    VILC_CHECK(options.ok(), "{}", options.status().ToString());
    const CellModel model{cell_->rig(), cell_->camera(), cell_->nominal_waypoints(), 0.0};
    StatusOr<std::unique_ptr<AbbRobotDriver>> driver = AbbRobotDriver::Create(
        *options, model, speed > 0.0 ? speed : scenario_->timing.speed_override);
    VILC_CHECK(driver.ok(), "{}", driver.status().ToString());
    return std::move(driver).value();
  }
  RunPlan Plan(int run) const { return {run, cell_->nominal_waypoints(), dir_.string()}; }
  std::string Prefix() const { return fmt::format("ABB controller 127.0.0.1:{}: ", port()); }

  // The run and the same plan again, which then succeeds.
  void ExpectFaultThenRecovery(AbbRobotDriver& driver, const std::string& message) {
    StatusOr<std::optional<RobotMotion>> failed = driver.Execute(Plan(1));
    ASSERT_FALSE(failed.ok());
    EXPECT_EQ(failed.status().message(), Prefix() + message);
    EXPECT_EQ(driver.State().health, DriverHealth::kFault);
    EXPECT_EQ(driver.State().reason, failed.status().message());
    ASSERT_TRUE(stand_in_->WaitServing(5.0));
    StatusOr<std::optional<RobotMotion>> again = driver.Execute(Plan(1));
    ASSERT_TRUE(again.ok()) << again.status().ToString();
    EXPECT_EQ((*again)->measured.joints.size(), 23U);
    EXPECT_TRUE(driver.State().ready());
  }

  static Scenario* scenario_;
  static SimulatedCell* cell_;
  std::filesystem::path dir_;
  std::unique_ptr<AbbStandIn> stand_in_;
};
Scenario* AbbDriverTest::scenario_ = nullptr;
SimulatedCell* AbbDriverTest::cell_ = nullptr;

void ExpectSameMotion(const RobotMotion& motion, const SimulatedRun& direct) {
  ASSERT_EQ(motion.measured.joints.size(), direct.waypoints.size());
  ASSERT_EQ(motion.measured.times.size(), direct.waypoints.size());
  EXPECT_TRUE(motion.true_camera_poses.empty());
  double worst_joint = 0.0;
  double worst_time = 0.0;
  for (size_t i = 0; i < direct.waypoints.size(); ++i) {
    const JointVector error = motion.measured.joints[i] - direct.waypoints[i].measured_joints;
    worst_joint = std::max(worst_joint, error.cwiseAbs().maxCoeff());
    worst_time =
        std::max(worst_time, std::abs(motion.measured.times[i] - direct.waypoints[i].time));
  }
  EXPECT_LE(worst_joint, kJointToleranceRad);
  EXPECT_LE(worst_time, kTimeToleranceS);
  // The figures for the report.
  std::printf("worst joint error %.3g rad (tolerance %.3g), worst time error %.3g s (%.3g)\n",
              worst_joint, kJointToleranceRad, worst_time, kTimeToleranceS);
}

// A fly-by zone runs the scenario's fly-by profile at its speed: the motion
// the driver reports is what SimulatedCell::Execute gives for the same run.
TEST_F(AbbDriverTest, AFlyByRunEqualsTheSimulatedCell) {
  std::unique_ptr<AbbRobotDriver> driver = Driver();
  EXPECT_EQ(driver->State().health, DriverHealth::kDisconnected);
  EXPECT_FALSE(driver->ReportsWaypoints());
  StatusOr<std::optional<RobotMotion>> motion = driver->Execute(Plan(3));
  ASSERT_TRUE(motion.ok()) << motion.status().ToString();
  ASSERT_TRUE(motion->has_value());
  EXPECT_TRUE(driver->State().ready());
  StatusOr<SimulatedRun> direct =
      cell_->Execute(cell_->nominal_waypoints(), 3, RunRequest{.images = false});
  ASSERT_TRUE(direct.ok());
  ExpectSameMotion(**motion, *direct);
  // The program ran its 23 triggers at the waypoints' trigger times.
  const auto edges = stand_in_->trigger_edges();
  ASSERT_EQ(edges.size(), 23U);
  for (int i = 0; i < 23; ++i) {
    EXPECT_EQ(edges[static_cast<size_t>(i)].first, i);
  }
  ASSERT_TRUE(stand_in_->last_program().has_value());
  EXPECT_EQ(stand_in_->last_program()->run, 3);
  EXPECT_EQ(stand_in_->last_program()->speed_percent, 40.0F);
}

// `fine` stops at every waypoint: the scenario's stop-and-go profile.
TEST_F(AbbDriverTest, AFineRunEqualsTheStopAndGoCell) {
  Scenario stop_and_go = *scenario_;
  stop_and_go.timing.profile = TimingProfile::kQuinticStopAndGo;
  StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(stop_and_go, false);
  ASSERT_TRUE(cell.ok());
  StatusOr<std::optional<RobotMotion>> motion = Driver({{"zone", "fine"}})->Execute(Plan(0));
  ASSERT_TRUE(motion.ok()) << motion.status().ToString();
  StatusOr<SimulatedRun> direct =
      (*cell)->Execute(cell_->nominal_waypoints(), 0, RunRequest{.images = false});
  ASSERT_TRUE(direct.ok());
  ExpectSameMotion(**motion, *direct);
}

TEST_F(AbbDriverTest, ADroppedLinkFailsTheRunAndTheNextOneWorks) {
  Start({{StandInFaultKind::kDropConnection, -1, 5, 0.0}});
  std::unique_ptr<AbbRobotDriver> driver = Driver({{"timeout_s", "1"}});
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  ASSERT_FALSE(failed.ok());
  EXPECT_THAT(failed.status().message(),
              StartsWith(Prefix() + "connection lost during GET /rw/rapid/execution?json=1: "));
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
  ASSERT_TRUE(stand_in_->WaitServing(5.0));
  StatusOr<std::optional<RobotMotion>> again = driver->Execute(Plan(1));
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_TRUE(driver->State().ready());
}

TEST_F(AbbDriverTest, AControllerErrorNamesTheWaypointAndTheEventLog) {
  Start({{StandInFaultKind::kControllerError, -1, 5, 0.0}});
  std::unique_ptr<AbbRobotDriver> driver = Driver();
  ExpectFaultThenRecovery(*driver,
                          "the program stopped at waypoint 5 of 23: elog 40223 Execution error: "
                          "Task T_ROB1, run 1, waypoint 5 (stand-in fault)");
}

// The program's vilc_run picks the run a fault is planned for.
TEST_F(AbbDriverTest, AFaultOfAGivenRunFiresInThatRunOnly) {
  Start({{StandInFaultKind::kControllerError, 2, 3, 0.0}});
  std::unique_ptr<AbbRobotDriver> driver = Driver();
  EXPECT_TRUE(driver->Execute(Plan(1)).ok());
  EXPECT_EQ(driver->Execute(Plan(2)).status().message(),
            Prefix() +
                "the program stopped at waypoint 3 of 23: elog 40223 Execution error: Task T_ROB1, "
                "run 2, waypoint 3 (stand-in fault)");
  EXPECT_EQ(stand_in_->trigger_edges().size(), 3U);
  EXPECT_TRUE(driver->Execute(Plan(2)).ok());
}

TEST_F(AbbDriverTest, AProtectiveStopSaysMotorsOff) {
  Start({{StandInFaultKind::kProtectiveStop, -1, 7, 0.0}});
  std::unique_ptr<AbbRobotDriver> driver = Driver();
  ExpectFaultThenRecovery(*driver,
                          "protective stop at waypoint 7 of 23 (motors off, guardstop): elog "
                          "20205 Auto stop open: Task T_ROB1, run 1, waypoint 7 (stand-in fault): "
                          "a protective stop input opened; the motors are off");
}

TEST_F(AbbDriverTest, ASlowControllerTimesOut) {
  Start({{StandInFaultKind::kSlow, -1, 2, kSlowDelayS}});
  std::unique_ptr<AbbRobotDriver> driver = Driver({{"timeout_s", std::to_string(kFaultTimeoutS)}});
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.status().message(),
            Prefix() + fmt::format("no answer within {} s to GET /rw/rapid/execution?json=1 "
                                   "(timeout_s)",
                                   kFaultTimeoutS));
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
  // The answers the driver gave up on drain before the next run.
  std::this_thread::sleep_for(std::chrono::duration<double>(kSlowDelayS + 0.1));
  StatusOr<std::optional<RobotMotion>> again = driver->Execute(Plan(1));
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_TRUE(driver->State().ready());
}

// RobotWare 7: HTTPS with basic authentication and RWS 2's paths. The
// stand-in's certificate is self-signed: refused unless verify_tls is off.
TEST_F(AbbDriverTest, RobotWare7RunsOverHttps) {
  Start({}, "robotics", 0.0, /*robotware=*/7);
  StatusOr<std::optional<RobotMotion>> motion =
      Driver({{"robotware", "7"}, {"verify_tls", "false"}})->Execute(Plan(3));
  ASSERT_TRUE(motion.ok()) << motion.status().ToString();
  StatusOr<SimulatedRun> direct =
      cell_->Execute(cell_->nominal_waypoints(), 3, RunRequest{.images = false});
  ASSERT_TRUE(direct.ok());
  ExpectSameMotion(**motion, *direct);
  EXPECT_THAT(Driver({{"robotware", "7"}})->Execute(Plan(3)).status().message(),
              StartsWith(Prefix() + "the controller's certificate is not trusted (verify_tls) on "
                                    "GET /rw/panel/ctrl-state: "));
  EXPECT_EQ(Driver({{"robotware", "7"}, {"verify_tls", "false"}, {"password", "x"}})
                ->Execute(Plan(3))
                .status()
                .message(),
            Prefix() +
                "wrong user or password (HTTP 401 for user 'Default User' on GET "
                "/rw/panel/ctrl-state)");
}

// A run paced in real time outlasts run_timeout_s: the driver stops the
// program, and the next run (instant again) completes.
TEST_F(AbbDriverTest, ARunThatDoesNotEndInTimeIsStopped) {
  Start({}, "robotics", /*time_scale=*/1.0);
  std::unique_ptr<AbbRobotDriver> driver = Driver({{"run_timeout_s", "0.2"}});
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  EXPECT_EQ(failed.status().message(),
            Prefix() + "the program did not stop within 0.2 s (run_timeout_s)");
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
  ASSERT_TRUE(stand_in_->WaitServing(1.0));  // stopped by the driver
  EXPECT_LT(stand_in_->trigger_edges().size(), 23U);
}

TEST_F(AbbDriverTest, WrongCredentialsAreNamed) {
  Start({}, "secret");
  std::unique_ptr<AbbRobotDriver> driver = Driver();
  StatusOr<std::optional<RobotMotion>> failed = driver->Execute(Plan(1));
  EXPECT_EQ(failed.status().message(),
            Prefix() +
                "wrong user or password (HTTP 401 for user 'Default User' on GET "
                "/rw/panel/ctrlstate?json=1)");
  EXPECT_EQ(driver->State().health, DriverHealth::kFault);
  StatusOr<std::optional<RobotMotion>> right = Driver({{"password", "secret"}})->Execute(Plan(1));
  EXPECT_TRUE(right.ok()) << right.status().ToString();
}

TEST_F(AbbDriverTest, ManualModeAndMotorsOffAreRefusedBeforeMastership) {
  std::unique_ptr<AbbRobotDriver> driver = Driver();
  stand_in_->SetOperatingMode("MANR");
  EXPECT_EQ(driver->Execute(Plan(1)).status().message(),
            Prefix() +
                "the controller is in manual mode (MANR): switch it to automatic to run a program");
  stand_in_->SetOperatingMode("AUTO");
  stand_in_->SetControllerState("motoroff");
  EXPECT_EQ(driver->Execute(Plan(1)).status().message(),
            Prefix() + "the motors are off (controller state motoroff): switch them on");
  EXPECT_FALSE(stand_in_->last_program().has_value());
  stand_in_->SetControllerState("motoron");
  EXPECT_TRUE(driver->Execute(Plan(1)).ok());
}

TEST_F(AbbDriverTest, TheGuardRefusesBeforeAnyRequest) {
  std::unique_ptr<AbbRobotDriver> driver = Driver();
  StatusOr<CommandGuard> guard = CommandGuard::Create(cell_->rig().robot, 0.5);
  ASSERT_TRUE(guard.ok());
  std::vector<std::vector<JointVector>> bad(4, cell_->nominal_waypoints());
  bad[0][3][1] = cell_->rig().robot.upper_limits()[1] + 0.01;  // outside the limits
  bad[1][4][2] = std::nan("");
  bad[2][5].resize(5);
  for (const std::vector<JointVector>& command : std::vector(bad.begin(), bad.begin() + 3)) {
    StatusOr<std::optional<RobotMotion>> refused = driver->Execute({1, command, dir_.string()});
    EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(refused.status().message(), guard->CheckCommand(command, 0.4).message());
  }
  // Faster than the speed cap.
  StatusOr<std::optional<RobotMotion>> fast = Driver({}, 0.6)->Execute(Plan(1));
  EXPECT_EQ(fast.status().message(), "speed override 0.6 is above the speed cap 0.5");
  EXPECT_EQ(stand_in_->requests(), 0);
  EXPECT_EQ(driver->State().health, DriverHealth::kDisconnected);
}

TEST_F(AbbDriverTest, DryRunWritesTheProgramAndTheChecks) {
  std::unique_ptr<AbbRobotDriver> driver = Driver();
  ASSERT_TRUE(driver->DryRun(Plan(2)).ok());
  RapidProgramSpec spec;
  spec.run = 2;
  spec.commanded = cell_->nominal_waypoints();
  spec.speed_override = 0.4;
  spec.zone = "z5";
  EXPECT_EQ(*ReadTextFile((dir_ / "program.mod").string()), *GenerateRapidModule(spec));
  const auto checks = nlohmann::json::parse(*ReadTextFile((dir_ / "command_checks.json").string()));
  ASSERT_EQ(checks.size(), 3U);
  EXPECT_EQ(checks[0]["check"], "command");
  EXPECT_EQ(checks[2]["check"], "program");
  for (const auto& check : checks) {
    EXPECT_TRUE(check["pass"].get<bool>());
  }
  std::filesystem::remove(dir_ / "program.mod");
  RunPlan bad = Plan(2);
  bad.commanded[0][0] = 100.0;
  EXPECT_THAT(driver->DryRun(bad).message(), HasSubstr("waypoint 0, joint 1"));
  const auto failed = nlohmann::json::parse(*ReadTextFile((dir_ / "command_checks.json").string()));
  EXPECT_FALSE(failed[0]["pass"].get<bool>());
  EXPECT_THAT(failed[0]["message"].get<std::string>(), HasSubstr("is above the upper limit"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "program.mod"));
  EXPECT_EQ(stand_in_->requests(), 0);
}

// The RWS client on its own: a module the stand-in does not understand is
// a load error naming its line (in the answer and the event log), and the
// task refuses a client without mastership.
TEST_F(AbbDriverTest, TheClientReportsLoadErrorsWithTheLine) {
  RwsClientOptions options;
  options.port = port();
  options.timeout_s = 2.0;
  StatusOr<std::unique_ptr<RwsClient>> client = RwsClient::Create(options);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  RwsClient& rws = **client;
  ASSERT_TRUE(
      rws.UploadFile("bad.mod", "MODULE VilcRun\n  ! fine\n  MoveL p10;\nENDMODULE\n").ok());
  EXPECT_EQ(rws.LoadModule("T_ROB1", "bad.mod").message(),
            "POST /rw/rapid/tasks/T_ROB1?action=loadmod: HTTP 403: Operation rejected: the client "
            "does not hold mastership");
  ASSERT_TRUE(rws.RequestMastership().ok());
  EXPECT_EQ(rws.LoadModule("T_ROB1", "bad.mod").message(),
            "POST /rw/rapid/tasks/T_ROB1?action=loadmod: HTTP 400: Load error: $HOME/bad.mod "
            "line 3: unknown declaration: 'MoveL p10;'");
  StatusOr<std::vector<RwsElogEntry>> elog = rws.ReadElog();
  ASSERT_TRUE(elog.ok() && !elog->empty()) << elog.status().ToString();
  EXPECT_EQ(elog->front().code, 40192);
  EXPECT_EQ(elog->front().type, 3);
  EXPECT_EQ(elog->front().description, "$HOME/bad.mod line 3: unknown declaration: 'MoveL p10;'");
  EXPECT_EQ(*rws.ReadFile("bad.mod"), "MODULE VilcRun\n  ! fine\n  MoveL p10;\nENDMODULE\n");
  EXPECT_TRUE(rws.DeleteFile("bad.mod").ok());
  EXPECT_EQ(rws.ReadFile("bad.mod").status().code(), StatusCode::kNotFound);
  EXPECT_TRUE(rws.ReleaseMastership().ok());
}

TEST(AbbOptions, SettingsAreCheckedByName) {
  DriverConfig config;
  config.settings = {{"host", "10.0.0.2"}, {"robotware", "7"}};
  StatusOr<AbbOptions> options = AbbOptionsFromSettings(config);
  ASSERT_TRUE(options.ok());
  EXPECT_EQ(options->EffectivePort(), 443);
  EXPECT_EQ(options->user, "Default User");
  EXPECT_EQ(options->password, "robotics");
  EXPECT_EQ(options->speed_cap, 0.5);
  EXPECT_TRUE(options->verify_tls);
  config.settings = {{"host", "10.0.0.2"}};
  EXPECT_EQ(AbbOptionsFromSettings(config)->EffectivePort(), 80);
  config.settings["speed"] = "1";
  EXPECT_THAT(AbbOptionsFromSettings(config).status().message(),
              StartsWith("robot.speed: unknown setting of the abb driver (host, "));
  config.settings = {{"host", "h"}, {"robotware", "5"}};
  EXPECT_EQ(AbbOptionsFromSettings(config).status().message(),
            "robot.robotware: '5' is not a number in [6, 7]");
  config.settings = {{"host", "h"}, {"zone", "z7"}};
  EXPECT_THAT(AbbOptionsFromSettings(config).status().message(), StartsWith("robot.zone: 'z7'"));
  config.settings = {{"host", "h"}, {"verify_tls", "yes"}};
  EXPECT_EQ(AbbOptionsFromSettings(config).status().message(),
            "robot.verify_tls: 'yes' is not true or false");
  config.settings = {};
  EXPECT_EQ(AbbOptionsFromSettings(config).status().message(),
            "robot.host: the abb driver needs the controller's address");
}

}  // namespace
}  // namespace vilc
