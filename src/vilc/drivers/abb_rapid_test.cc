// The RAPID generator against the stand-in's interpreter (the contract that
// the stand-in executes exactly what vilc sends), the joint log, and digest
// authentication against RFC 2617's own example.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "vilc/drivers/abb_digest.h"
#include "vilc/drivers/abb_rapid.h"
#include "vilc/drivers/abb_rapid_interpreter.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
// A jointtarget holds floats of degrees: within half a float ulp of the
// double, 2^-24 relative (the largest test value is below 180 degrees:
// half an ulp there is 2^-17 degrees).
constexpr double kFloatHalfUlpAt180Deg = 0x1p-17;
// The joint log's NumToStr(x, 4) of a float: half of the 4th decimal plus
// the float's half ulp (below 180 degrees, resp. below 32 s).
constexpr double kLogJointToleranceDeg = 0.5e-4 + kFloatHalfUlpAt180Deg;
constexpr double kLogTimeToleranceS = 0.5e-4 + 0x1p-20;

RapidProgramSpec TestSpec() {
  RapidProgramSpec spec;
  spec.run = 7;
  for (int i = 0; i < 5; ++i) {
    JointVector q(6);
    q << 0.1 * i - 0.2, -0.7 + 0.01 * i, 0.3333333333, 1.23456789 * (i % 2 == 0 ? 1 : -1),
        -2.9 + 0.5 * i, 3.0 - 0.123456789 * i;
    spec.commanded.push_back(q);
  }
  spec.speed_override = 0.37;
  spec.zone = "z10";
  spec.trigger_output = "DO_Cam2";
  spec.pulse_s = 0.015;
  return spec;
}

RapidProgram Interpret(const std::string& text) {
  StatusOr<RapidProgram> program = InterpretRapidModule(text, "$HOME/test.mod");
  EXPECT_TRUE(program.ok()) << program.status().ToString();
  return program.ok() ? *program : RapidProgram{};
}

// The lines of `text` that are statements (not blank, not comments), with
// their 1-based numbers.
std::vector<std::pair<int, std::string>> StatementLines(const std::string& text) {
  std::vector<std::pair<int, std::string>> lines;
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t first = line.find_first_not_of(' ');
    if (first != std::string::npos && line[first] != '!') {
      lines.emplace_back(number, line);
    }
  }
  return lines;
}

TEST(AbbRapid, TheInterpreterReadsBackWhatTheGeneratorWrote) {
  const RapidProgramSpec spec = TestSpec();
  StatusOr<std::string> text = GenerateRapidModule(spec);
  ASSERT_TRUE(text.ok()) << text.status().ToString();
  const RapidProgram program = Interpret(*text);
  EXPECT_EQ(program.module, kRapidModuleName);
  EXPECT_EQ(program.run, 7);
  ASSERT_EQ(program.waypoints.size(), spec.commanded.size());
  for (size_t i = 0; i < spec.commanded.size(); ++i) {
    for (int k = 0; k < 6; ++k) {
      const double deg = spec.commanded[i][k] / kRadPerDeg;
      // Exactly the float of the degrees, as the controller holds them.
      EXPECT_EQ(program.waypoints[i][k], RapidNum(deg) * kRadPerDeg) << i << "," << k;
      EXPECT_NEAR(program.waypoints[i][k] / kRadPerDeg, deg, kFloatHalfUlpAt180Deg);
    }
  }
  EXPECT_EQ(program.speed_percent, RapidNum(37.0));
  EXPECT_EQ(program.max_tcp_speed, kRapidMaxTcpSpeed);
  EXPECT_EQ(program.move_speed, "vmax");
  EXPECT_EQ(program.trigger_output, "DO_Cam2");
  EXPECT_EQ(program.pulse_s, RapidNum(0.015));
  EXPECT_EQ(program.log_file, RapidLogFile(7));
  // Every statement of the module was checked.
  EXPECT_EQ(program.statements, static_cast<int>(StatementLines(*text).size()));
}

TEST(AbbRapid, MainRunsTheWaypointsWithTheirTriggersInOrder) {
  StatusOr<std::string> text = GenerateRapidModule(TestSpec());
  ASSERT_TRUE(text.ok());
  const RapidProgram program = Interpret(*text);
  using Kind = RapidStep::Kind;
  std::vector<Kind> kinds;
  std::vector<std::string> zones;
  for (const RapidStep& step : program.steps) {
    kinds.push_back(step.kind);
    if (step.kind == Kind::kTriggMove) {
      EXPECT_EQ(step.waypoint, static_cast<int>(zones.size()) + 1);
      EXPECT_TRUE(step.output_trigger && step.log_trap);
      zones.push_back(step.zone);
    }
  }
  EXPECT_EQ(kinds, (std::vector<Kind>{Kind::kWriteLine, Kind::kApproach, Kind::kClockStart,
                                      Kind::kPulse, Kind::kLogPoint, Kind::kTriggMove,
                                      Kind::kTriggMove, Kind::kTriggMove, Kind::kTriggMove,
                                      Kind::kWaitLogged, Kind::kWriteLine, Kind::kCloseLog}));
  EXPECT_EQ(zones, (std::vector<std::string>{"z10", "z10", "z10", "fine"}));
  EXPECT_EQ(program.steps.front().text, "vilc_run 7");
  EXPECT_EQ(program.steps[10].text, "end");
  ASSERT_EQ(program.trap_steps.size(), 2U);
  EXPECT_EQ(program.trap_steps[0].kind, Kind::kPulse);
  EXPECT_EQ(program.trap_steps[0].max_time, RapidNum(0.015));
  EXPECT_EQ(program.trap_steps[1].kind, Kind::kLogPoint);
}

// The interpreter skips nothing: a change to any statement the generator
// writes is a load error naming that line.
TEST(AbbRapid, AnyChangedStatementIsALoadErrorNamingItsLine) {
  StatusOr<std::string> text = GenerateRapidModule(TestSpec());
  ASSERT_TRUE(text.ok());
  std::vector<std::string> module;
  std::istringstream in(*text);
  for (std::string line; std::getline(in, line);) {
    module.push_back(line);
  }
  const auto lines = StatementLines(*text);
  std::vector<std::string> not_named;
  for (const auto& [number, line] : lines) {
    std::string changed = line;
    const size_t semicolon = changed.rfind(';');
    changed.insert(semicolon == std::string::npos ? changed.size() : semicolon, " X");
    std::string mutated;
    for (size_t i = 0; i < module.size(); ++i) {
      mutated += (static_cast<int>(i) + 1 == number ? changed : module[i]) + "\n";
    }
    StatusOr<RapidProgram> program = InterpretRapidModule(mutated, "$HOME/test.mod");
    ASSERT_FALSE(program.ok()) << "line " << number << " '" << changed << "' was accepted";
    EXPECT_EQ(program.status().code(), StatusCode::kParseError);
    if (program.status().message().find(fmt::format("line {}:", number)) == std::string::npos) {
      not_named.push_back(changed);
    }
  }
  // A changed end of a routine leaves the routine open: the error is where
  // the interpreter then finds it unended.
  EXPECT_EQ(not_named, (std::vector<std::string>{"  ENDPROC X", "  ENDPROC X", "  ENDTRAP X"}));
}

TEST(AbbRapid, UnknownStatementsAndNamesAreLoadErrors) {
  StatusOr<std::string> text = GenerateRapidModule(TestSpec());
  ASSERT_TRUE(text.ok());
  std::string module = *text;
  const size_t at = module.find("    ClkReset");
  module.insert(at, "    MoveL p10, v100, z10, tool0;\n");
  const auto line = 1 + std::count(module.begin(), module.begin() + static_cast<long>(at), '\n');
  StatusOr<RapidProgram> program = InterpretRapidModule(module, "$HOME/x.mod");
  EXPECT_EQ(
      program.status().message(),
      fmt::format("$HOME/x.mod line {}: unknown statement: 'MoveL p10, v100, z10, tool0;'", line));
  std::string renamed = *text;
  renamed.replace(renamed.find("MoveAbsJ vilc_wp1"), 17, "MoveAbsJ vilc_wp9");
  EXPECT_THAT(InterpretRapidModule(renamed, "m").status().message(),
              HasSubstr("'vilc_wp9' is not a jointtarget"));
  EXPECT_THAT(InterpretRapidModule("MODULE A\n", "m").status().message(),
              HasSubstr("the module has no ENDMODULE"));
}

TEST(AbbRapid, GeneratorRefusesWhatRapidCannotHold) {
  RapidProgramSpec spec = TestSpec();
  spec.zone = "z7";
  EXPECT_THAT(GenerateRapidModule(spec).status().message(),
              HasSubstr("zone 'z7' is not a predefined RAPID zone"));
  spec = TestSpec();
  spec.commanded[2].resize(5);
  EXPECT_EQ(GenerateRapidModule(spec).status().message(),
            "waypoint 2: 5 joint values, a RAPID jointtarget has 6 robot axes");
  spec = TestSpec();
  spec.trigger_output = "DO Cam";
  EXPECT_THAT(GenerateRapidModule(spec).status().message(),
              HasSubstr("'DO Cam' is not a RAPID signal name"));
}

TEST(AbbRapid, TheLogTheProgramWritesParsesBack) {
  const RapidProgramSpec spec = TestSpec();
  const RapidProgram program = Interpret(*GenerateRapidModule(spec));
  std::string log = "vilc_run 7\n";
  std::vector<double> times;
  for (size_t i = 0; i < spec.commanded.size(); ++i) {
    times.push_back(0.002 + 1.23456789 * static_cast<double>(i));
    log += program.log_format.Format(static_cast<int>(i) + 1, times.back(), spec.commanded[i]);
  }
  EXPECT_EQ(program.log_format.Format(3, 1.23456, spec.commanded[0]),
            "3 1.2346 -11.4592 -40.1070 19.0986 70.7355 -166.1578 171.8873\n");
  StatusOr<RapidJointLog> partial = ParseRapidJointLog(log, 7, 5);
  ASSERT_TRUE(partial.ok()) << partial.status().ToString();
  EXPECT_FALSE(partial->complete);
  StatusOr<RapidJointLog> parsed = ParseRapidJointLog(log + "end\n", 7, 5);
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_TRUE(parsed->complete);
  ASSERT_EQ(parsed->table.joints.size(), 5U);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(parsed->table.times[i], times[i], kLogTimeToleranceS);
    for (int k = 0; k < 6; ++k) {
      EXPECT_NEAR(parsed->table.joints[i][k], spec.commanded[i][k],
                  kLogJointToleranceDeg * kRadPerDeg);
    }
  }
  EXPECT_EQ(ParseRapidJointLog(log, 8, 5).status().message(),
            "joint log line 1: 'vilc_run 7', expected 'vilc_run 8' (a log of another run?)");
  EXPECT_EQ(ParseRapidJointLog(log + "end\n", 7, 6).status().message(),
            "the joint log has 5 waypoints, the program 6");
  EXPECT_EQ(ParseRapidJointLog("vilc_run 7\n2 0.1 1 2 3 4 5 6\n", 7, 5).status().message(),
            "joint log line 2: waypoint '2', expected 1");
}

// RFC 2617, 3.5: user Mufasa, password "Circle Of Life".
TEST(AbbDigest, Rfc2617Example) {
  EXPECT_EQ(Md5Hex(""), "d41d8cd98f00b204e9800998ecf8427e");
  DigestChallengeAnswer answer;
  answer.user = "Mufasa";
  answer.realm = "testrealm@host.com";
  answer.password = "Circle Of Life";
  answer.method = "GET";
  answer.uri = "/dir/index.html";
  answer.nonce = "dcd98b7102dd2f0e8b11d0f600bfb0c093";
  answer.nc = "00000001";
  answer.cnonce = "0a4f113b";
  EXPECT_EQ(DigestResponse(answer), "6629fae49393a05397450978507c4ef1");
  const auto fields = ParseDigestAuthorization(
      "Digest username=\"Mufasa\", realm=\"testrealm@host.com\", "
      "nonce=\"dcd98b7102dd2f0e8b11d0f600bfb0c093\", uri=\"/dir/index.html\", qop=auth, "
      "nc=00000001, cnonce=\"0a4f113b\", response=\"6629fae49393a05397450978507c4ef1\", "
      "opaque=\"5ccc069c403ebaf9f0171e9517f40e41\"");
  EXPECT_EQ(fields.at("username"), "Mufasa");
  EXPECT_EQ(fields.at("qop"), "auth");
  EXPECT_EQ(fields.at("nc"), "00000001");
  EXPECT_EQ(fields.at("response"), "6629fae49393a05397450978507c4ef1");
  EXPECT_EQ(fields.at("opaque"), "5ccc069c403ebaf9f0171e9517f40e41");
  EXPECT_TRUE(ParseDigestAuthorization("Basic QWxhZGRpbjpvcGVuIHNlc2FtZQ==").empty());
}

}  // namespace
}  // namespace vilc
