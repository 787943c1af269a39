// Sessions whose robot is a controller driver talking to the controller
// stand-in of `vilc sim serve` on loopback (the simulated cell behind the
// vendor protocol), with the simulated camera: they must give the session
// of the simulated robot driver, also when the controller drops the link in
// the middle of a run and the session is resumed.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "vilc/drivers/abb_standin.h"
#include "vilc/drivers/controller_standin.h"
#include "vilc/drivers/ur_standin.h"
#include "vilc/experiment/run_metrics.h"
#include "vilc/experiment/session_runner.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

constexpr int kRuns = 2;

struct Protocol {
  std::string name;
  std::function<StatusOr<std::unique_ptr<ControllerStandIn>>(const StandInOptions&)> start;
  // The `robot:` mapping for a stand-in with these ports.
  std::function<std::string(const std::map<std::string, int>&)> robot;
  // How far the recorded joints and the runs' ATE may be from the sim
  // driver's session: set by the precision the protocol carries the joints
  // with (the stand-ins run the same deterministic cell).
  double joint_tolerance = 0.0;  // rad
  double ate_tolerance = 0.0;    // m, rad
  // Waits until the stand-in serves again after a dropped link.
  std::function<void(ControllerStandIn*)> recover = [](ControllerStandIn*) {};
};

Protocol Abb() {
  return {"abb", [](const StandInOptions& o) { return StartAbbStandIn(o); },
          [](const std::map<std::string, int>& ports) {
            // Fly-by zones: the thesis scenario passes its waypoints on the fly.
            return fmt::format(
                "{{driver: abb, host: 127.0.0.1, port: {}, zone: z10, timeout_s: 2}}",
                ports.begin()->second);
          },
          // RAPID's num is a 32-bit float in degrees (1 ulp = 1.5e-5 deg =
          // 2.7e-7 rad at 170 deg); the learning carries the rounding into
          // the next runs' commands (2.8e-6 rad seen in run 2), and the ATE
          // moves by micrometres, 10x below the odometry noise (0.13 mm /
          // 0.17 mrad RMS per waypoint, docs/results.md).
          1e-5, 2e-5,
          // The RWS server comes back a moment after it dropped the link.
          [](ControllerStandIn* standin) {
            auto* abb = dynamic_cast<AbbStandIn*>(standin);
            ASSERT_NE(abb, nullptr);
            ASSERT_TRUE(abb->WaitServing(10.0));
          }};
}

Protocol Ur() {
  return {"ur", [](const StandInOptions& o) { return StartUrStandIn(o); },
          [](const std::map<std::string, int>& ports) {
            return fmt::format(
                "{{driver: ur, host: 127.0.0.1, port: {}, script_port: {}, dashboard_port: {}, "
                "blend_radius: 0.01, timeout_s: 2}}",
                ports.at("rtde"), ports.at("script"), ports.at("dashboard"));
          },
          // RTDE carries IEEE doubles: the same joints to rounding.
          1e-12, 1e-9};
}

std::string ConfigText(const std::string& robot) {
  const std::string camera =
      std::string(VILC_SOURCE_DIR) + "/configs/cameras/photonfocus_binned4.yaml";
  return fmt::format(R"(scenario: thesis
robot: {}
camera: {{driver: sim, file: {}}}
law: norm-optimal
safety: {{max_step: 0.5}}
stop: {{max_runs: {}, position_ate: 1.0e-9, rotation_ate: 1.0e-9}}
)",
                     robot, camera, kRuns);
}

ExperimentConfig Config(const std::string& robot, const testing::TempDir& tmp) {
  StatusOr<ExperimentConfig> config =
      ParseExperimentConfig(ConfigText(robot), "experiment.yaml", tmp.path().string());
  EXPECT_TRUE(config.ok()) << config.status().message();
  return *config;
}

// A new session of `config` in `dir` (nothing run yet).
void Create(const std::string& dir, const ExperimentConfig& config) {
  StatusOr<Session> session = CreateSession(dir, config);
  ASSERT_TRUE(session.ok()) << session.status().message();
}

Session Read(const std::string& dir) { return Session::Open(dir, SessionAccess::kRead).value(); }

// Runs a session to its end (or to its first failure).
Status RunToEnd(const std::string& dir) {
  StatusOr<Session> reopened = Session::Open(dir);
  if (!reopened.ok()) {
    return reopened.status();
  }
  StatusOr<OpenedExperiment> opened = OpenExperiment(std::move(reopened).value());
  if (!opened.ok()) {
    return opened.status();
  }
  return opened->experiment->RunToEnd().status();
}

void ExpectSameSession(const Session& expected, const Session& actual, int waypoints,
                       const Protocol& protocol) {
  for (int run = 0; run <= kRuns; ++run) {
    const RunRecord a = expected.ReadRecord(run, waypoints, 6).value();
    const RunRecord b = actual.ReadRecord(run, waypoints, 6).value();
    for (int w = 0; w < waypoints; ++w) {
      EXPECT_LT((a.joints.joints[w] - b.joints.joints[w]).cwiseAbs().maxCoeff(),
                protocol.joint_tolerance)
          << "run " << run << " waypoint " << w;
    }
    if (run == 0) {
      continue;
    }
    const auto ate = [run](const Session& s, const char* key) {
      const nlohmann::ordered_json result =
          ReadJson(fmt::format("{}/iter_{:04d}/result.json", s.dir(), run)).value();
      return std::pair{result[key]["position_m"].get<double>(),
                       result[key]["rotation_rad"].get<double>()};
    };
    for (const char* key : {"ate_estimated", "ate_true"}) {
      EXPECT_NEAR(ate(expected, key).first, ate(actual, key).first, protocol.ate_tolerance) << key;
      EXPECT_NEAR(ate(expected, key).second, ate(actual, key).second, protocol.ate_tolerance)
          << key;
    }
  }
}

// The session through `protocol`'s driver and stand-in, with the link
// dropped once, against the session through the sim driver.
void ExpectTheSimDriversSessionAfterADroppedLink(const Protocol& protocol) {
  testing::TempDir tmp;
  const ExperimentConfig sim_config = Config("{driver: sim}", tmp);
  Create(tmp / "sim", sim_config);
  ASSERT_TRUE(RunToEnd(tmp / "sim").ok());

  StandInOptions options;
  options.scenario = ScenarioOf(sim_config).value();
  options.faults.push_back(ParseStandInFault("drop@1:5").value());
  StatusOr<std::unique_ptr<ControllerStandIn>> standin = protocol.start(options);
  ASSERT_TRUE(standin.ok()) << standin.status().message();
  const std::string dir = tmp / protocol.name;
  Create(dir, Config(protocol.robot((*standin)->ports()), tmp));
  // The link drops at waypoint 5 of run 1: the run fails, says why and what
  // to do, and records nothing.
  const Status dropped = RunToEnd(dir);
  ASSERT_FALSE(dropped.ok());
  EXPECT_THAT(dropped.message(), HasSubstr("run 1 failed, nothing of it recorded"));
  EXPECT_THAT(dropped.message(), HasSubstr("vilc resume"));
  EXPECT_THAT(Read(dir).ReadStatus(1)->failure, ::testing::Not(::testing::IsEmpty()));
  EXPECT_FALSE(std::filesystem::exists(dir + "/iter_0001/joints.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/iter_0001/images"));
  // Resumed, run 1 is executed again and the session ends as the sim one.
  protocol.recover(standin->get());
  const Status resumed = RunToEnd(dir);
  ASSERT_TRUE(resumed.ok()) << resumed.message();
  EXPECT_EQ(Read(dir).ReadStatus(1)->failure, "");
  ExpectSameSession(Read(tmp / "sim"), Read(dir), 23, protocol);
  std::printf("%s: %s\n", protocol.name.c_str(), dropped.message().c_str());
}

TEST(ControllerSession, AbbGivesTheSimDriversSessionAlsoAfterADroppedLinkAndResume) {
  ExpectTheSimDriversSessionAfterADroppedLink(Abb());
}

TEST(ControllerSession, UrGivesTheSimDriversSessionAlsoAfterADroppedLinkAndResume) {
  ExpectTheSimDriversSessionAfterADroppedLink(Ur());
}

}  // namespace
}  // namespace vilc
