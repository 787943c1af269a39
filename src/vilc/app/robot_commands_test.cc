#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "vilc/app/cli.h"
#include "vilc/app/cli_testing.h"
#include "vilc/util/deep_text_testing.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

using testing::CommandRun;
using testing::Vilc;

const std::string kUrdf = std::string(VILC_SOURCE_DIR) + "/configs/robots/irb120.urdf";

TEST(RobotCommands, FkPrintsPoseJsonForBuiltInAndUrdf) {
  for (const std::string& robot : {std::string("irb120"), kUrdf}) {
    const CommandRun run = Vilc({"robot", "fk", "--robot", robot, "--q", "0,0,0,0,0,0", "--json"});
    ASSERT_EQ(run.code, 0) << run.err;
    const nlohmann::json json = nlohmann::json::parse(run.out);
    const std::vector<double> p = json["position"];
    EXPECT_NEAR(p[0], 0.374, 1e-12);
    EXPECT_NEAR(p[1], 0.0, 1e-12);
    EXPECT_NEAR(p[2], 0.630, 1e-12);
    ASSERT_EQ(json["matrix"].size(), 4u);
    EXPECT_NEAR(json["matrix"][2][0].get<double>(), -1.0, 1e-12);  // flange x points down
    EXPECT_EQ(json["rotation_vector"].size(), 3u);
  }
}

TEST(RobotCommands, IkInvertsFk) {
  const CommandRun fk = Vilc({"robot", "fk", "--q", "0.3,-0.2,0.4,0.5,-0.6,0.7", "--json"});
  ASSERT_EQ(fk.code, 0);
  const nlohmann::json pose = nlohmann::json::parse(fk.out);
  const std::vector<double> p = pose["position"];
  const std::vector<double> r = pose["rotation_vector"];
  const std::string pose_arg = fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}", p[0],
                                           p[1], p[2], r[0], r[1], r[2]);
  const CommandRun ik = Vilc(
      {"robot", "ik", "--pose", pose_arg, "--seed", "0.25,-0.15,0.35,0.45,-0.65,0.75", "--json"});
  ASSERT_EQ(ik.code, 0) << ik.err << ik.out;
  const nlohmann::json json = nlohmann::json::parse(ik.out);
  EXPECT_EQ(json["status"], "ok");
  const std::vector<double> q = json["q"];
  const std::vector<double> expected = {0.3, -0.2, 0.4, 0.5, -0.6, 0.7};
  for (size_t i = 0; i < q.size(); ++i) {
    EXPECT_NEAR(q[i], expected[i], 1e-9);
  }
  EXPECT_LE(json["position_error"].get<double>(), 1e-9);
  EXPECT_GE(json["iterations"].get<int>(), 1);
}

TEST(RobotCommands, IkReportsUnreachableWithExitCode3) {
  const CommandRun run =
      Vilc({"robot", "ik", "--pose", "2,0,0,0,0,0", "--seed", "0,0,0,0,0,0", "--json"});
  EXPECT_EQ(run.code, kExitNotSolved);
  EXPECT_EQ(nlohmann::json::parse(run.out)["status"], "unreachable");
}

TEST(RobotCommands, BadInputGivesClearErrors) {
  CommandRun run = Vilc({"robot", "fk", "--q", "0,0,0"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("--q: '0,0,0' has 3 values, expected 6"));
  run = Vilc({"robot", "fk", "--q", "0,0,nan,0,0,0"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("not a finite number"));
  run = Vilc({"robot", "fk", "--robot", "/nonexistent.urdf", "--q", "0"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("does not exist"));
  run = Vilc({"robot", "ik", "--pose", "0.3,0,0.5,0,0,0", "--seed", "0,0,1.5,0,0,0", "--json"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_EQ(nlohmann::json::parse(run.out)["status"], "seed_outside_limits");
  run =
      Vilc({"robot", "ik", "--pose", "0.3,0,0.5,0,0,0", "--seed", "0,0,0,0,0,0", "--branch", "x"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("--branch must be"));
  run = Vilc({"robot", "frobnicate"});
  EXPECT_EQ(run.code, kExitInvalidInput);
}

TEST(RobotCommands, ValuesNoRobotTakesAreErrorsNotNull) {
  // 1e308 rad printed null positions with exit 0.
  CommandRun run = Vilc({"robot", "fk", "--q", "0,0,1e308,0,0,0", "--json"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_EQ(run.out, "");
  EXPECT_EQ(run.err, "error: --q: q3 = 1e+308 is outside [-100, 100] (rad or m)\n");
  run = Vilc({"robot", "ik", "--pose", "0.3,0,0.5,0,0,0", "--seed", "1e308,0,0,0,0,0", "--json"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_EQ(run.out, "");
  EXPECT_THAT(run.err, HasSubstr("--seed: q1 = 1e+308 is outside [-100, 100]"));
  run = Vilc({"robot", "ik", "--pose", "0.3,0,0.5,1e308,0,0", "--seed", "0,0,0,0,0,0", "--json"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_EQ(run.out, "");
  EXPECT_THAT(run.err, HasSubstr("--pose: the rotation vector (1e+308, 0, 0) has norm 1e+308"));
  run = Vilc({"robot", "ik", "--pose", "0.3,0,0.5,0,0,0", "--seed", "0,0,0,0,0,0", "--max-restarts",
              "2147483647"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr("max_restarts must be at most 100000"));
}

TEST(RobotCommands, ImplausibleUrdfsAreErrors) {
  const testing::TempDir dir;
  // Nested 60,000 deep, TinyXML overflowed the stack (SIGSEGV).
  const std::string deep =
      dir.Write("deep.urdf", "<robot name=\"r\">" + testing::NestedXmlElements(60000) + "</robot>");
  CommandRun run = Vilc({"robot", "fk", "--robot", deep, "--q", "0"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_THAT(run.err, HasSubstr(deep + ": nesting depth 60001 exceeds the limit of 64"));
  // A limit of 2^31 rad was accepted.
  std::ifstream in(kUrdf);
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string limit = "lower=\"-2.8797932657906435\"";
  urdf.replace(urdf.find(limit), limit.size(), "lower=\"-2147483648\"");
  const std::string wide = dir.Write("wide.urdf", urdf);
  run = Vilc({"robot", "fk", "--robot", wide, "--q", "0,0,0,0,0,0"});
  EXPECT_EQ(run.code, kExitInvalidInput);
  EXPECT_EQ(run.err, "error: " + wide +
                         ": joint 'joint_1': <limit lower> = -2147483648 is outside [-100, 100] "
                         "(rad, about 16 turns)\n");
}

TEST(RobotCommands, IkReportGivesRatesAndTiming) {
  const CommandRun run = Vilc({"robot", "ik-report", "--samples", "200", "--seed", "3", "--json"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json json = nlohmann::json::parse(run.out);
  EXPECT_DOUBLE_EQ(json["near_seed"]["success_rate"].get<double>(), 1.0);
  EXPECT_GE(json["random_seed"]["success_rate"].get<double>(), 0.99);
  EXPECT_GT(json["near_seed"]["median_us"].get<double>(), 0.0);
  EXPECT_EQ(json["near_seed"]["samples"], 200);
}

}  // namespace
}  // namespace vilc
