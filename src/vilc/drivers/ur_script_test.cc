#include "vilc/drivers/ur_script.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "vilc/drivers/ur_script_interpreter.h"
#include "vilc/sim/simulated_cell.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

class UrScriptTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    StatusOr<Scenario> scenario = LoadScenarioByName("thesis");
    VILC_CHECK(scenario.ok(), "{}", scenario.status().ToString());
    StatusOr<std::unique_ptr<SimulatedCell>> cell = SimulatedCell::Create(*scenario, false);
    VILC_CHECK(cell.ok(), "{}", cell.status().ToString());
    cell_ = std::move(cell).value().release();
  }
  static void TearDownTestSuite() { delete cell_; }

  const std::vector<JointVector>& q() const { return cell_->nominal_waypoints(); }
  const JointVector& vmax() const { return cell_->rig().robot.max_velocities(); }

  // Generates run `run` with `options`, interprets it and checks that every
  // value read back equals what was generated.
  void CheckRoundTrip(const UrScriptOptions& options, int run) const {
    const std::vector<UrMoveSpeed> speeds = UrMoveSpeeds(q(), 0.4, vmax());
    const std::string text = WriteUrScript(q(), run, speeds, options);
    StatusOr<UrScriptProgram> p = InterpretUrScript(text);
    ASSERT_TRUE(p.ok()) << p.status().ToString() << "\n" << text;
    EXPECT_EQ(p->name, UrProgramName(run));
    EXPECT_TRUE(p->has_run);
    EXPECT_EQ(p->run, run);
    ASSERT_EQ(p->moves.size(), q().size());
    ASSERT_EQ(p->pulses.size(), q().size());
    const bool blend = options.blend_radius > 0.0;
    for (size_t i = 0; i < q().size(); ++i) {
      EXPECT_EQ(p->moves[i].q, q()[i]) << i;  // bit-exact: shortest round-trip digits
      EXPECT_EQ(p->moves[i].v, speeds[i].v) << i;
      EXPECT_EQ(p->moves[i].a, options.acceleration) << i;
      EXPECT_EQ(p->moves[i].r, blend && i + 1 < q().size() ? options.blend_radius : 0.0) << i;
      EXPECT_EQ(p->pulses[i].after_move, static_cast<int>(i));
      EXPECT_EQ(p->pulses[i].output, options.trigger_output);
      EXPECT_EQ(p->pulses[i].length_s, options.pulse_s);
      EXPECT_EQ(p->pulses[i].in_thread, blend);
    }
    EXPECT_EQ(p->threads.size(), blend ? q().size() : 0U);
    ASSERT_EQ(p->register_writes.size(), 2U);
    EXPECT_EQ(p->register_writes[0].reg, options.done_register);
    EXPECT_EQ(p->register_writes[0].value, 0);
    EXPECT_EQ(p->register_writes[0].after_move, -1);
    EXPECT_EQ(p->register_writes[1].value, UrDoneMarker(run));
    EXPECT_EQ(p->register_writes[1].after_move, static_cast<int>(q().size()) - 1);
    EXPECT_EQ(p->messages, std::vector<std::string>{UrProgramName(run) + " done"});
  }

  static SimulatedCell* cell_;
};
SimulatedCell* UrScriptTest::cell_ = nullptr;

TEST_F(UrScriptTest, TheInterpreterReadsBackWhatTheGeneratorWrites) {
  CheckRoundTrip(UrScriptOptions{}, 3);
  UrScriptOptions blended;
  blended.blend_radius = 0.02;
  blended.acceleration = 0.8;
  blended.trigger_output = 5;
  blended.pulse_s = 0.004;
  blended.done_register = 12;
  CheckRoundTrip(blended, 0);
}

// Every statement outside the subset fails, naming the line; nothing is skipped.
TEST_F(UrScriptTest, AnythingOutsideTheSubsetIsAnError) {
  const std::vector<UrMoveSpeed> speeds = UrMoveSpeeds(q(), 0.4, vmax());
  const std::string text = WriteUrScript(q(), 1, speeds, UrScriptOptions{});
  const size_t move = text.find("  movej(");
  const auto with = [&](const std::string& line) {
    std::string t = text;
    t.insert(move, "  " + line + "\n");
    return InterpretUrScript(t).status().message();
  };
  const int line = static_cast<int>(std::count(text.begin(), text.begin() + move, '\n')) + 1;
  EXPECT_EQ(with("movel(p[0, 0, 0, 0, 0, 0])"),
            fmt::format("line {}: name 'p' is not defined", line));
  EXPECT_EQ(with("movel([0, 0, 0, 0, 0, 0])"),
            fmt::format("line {}: unknown function 'movel' (not in the stand-in's URScript subset)",
                        line));
  EXPECT_THAT(with("if True:"), HasSubstr("unknown statement 'if True:'"));
  EXPECT_THAT(with("x = y"), HasSubstr("name 'y' is not defined"));
  EXPECT_THAT(with("movej([0, 0, 0, 0, 0, 0], a=1, v=1, r=0, t=2)"),
              HasSubstr("movej: unsupported argument 't'"));
  EXPECT_THAT(with("movej([0, 0, 0, 0, 0], a=1, v=1, r=0)"),
              HasSubstr("a list of 6 joint positions"));
  EXPECT_THAT(with("set_standard_digital_out(9, True)"), HasSubstr("no standard digital output 9"));
  EXPECT_THAT(with("set_standard_digital_out(1, True)"),
              HasSubstr("the program ends with output 1 on"));
  EXPECT_THAT(InterpretUrScript(text + "vilc_run_1()\n").status().message(),
              HasSubstr("text after the program's 'end'"));
  EXPECT_THAT(InterpretUrScript("movej([0,0,0,0,0,0])\n").status().message(),
              HasSubstr("a program starts with 'def NAME():'"));
}

// movej's v: the leading axis' speed that keeps every joint within
// speed x vmax (worked by hand).
TEST(UrMoveSpeeds, LeadingAxisSpeedKeepsEveryJointInItsLimit) {
  JointVector vmax(6);
  vmax << 2.0, 2.0, 2.0, 1.0, 1.0, 4.0;
  JointVector a = JointVector::Zero(6);
  JointVector b = a;
  b << 1.0, 0.0, 0.0, 0.8, 0.0, 0.0;  // joint 1 leads; joint 4 is the slow one
  const std::vector<UrMoveSpeed> s = UrMoveSpeeds({a, b}, 0.5, vmax);
  ASSERT_EQ(s.size(), 2U);
  // First move: unknown start, 0.5 x min vmax = 0.5 for every joint.
  EXPECT_EQ(s[0].leading_joint, -1);
  EXPECT_DOUBLE_EQ(s[0].v, 0.5);
  // Joint 4 moves 0.8 / 1.0 of the leader: v <= 1.0 / 0.8 = 1.25 (joint 1's own 2.0 is
  // looser), times 0.5 = 0.625; joint 4 then moves at 0.5 = 0.5 x its limit.
  EXPECT_EQ(s[1].leading_joint, 0);
  EXPECT_DOUBLE_EQ(s[1].v, 0.625);
  EXPECT_DOUBLE_EQ(s[1].joint_speed[3], 0.5);
  EXPECT_DOUBLE_EQ(s[1].joint_speed[1], 0.0);
}

TEST(UrNumber, LiteralsReadBackExactly) {
  for (double x : {0.0, 1.0, -0.0, 0.1, 1e-5, -3.0e-7, 2.718281828459045, 1234.5}) {
    const std::string text = UrNumber(x);
    EXPECT_EQ(text.find('e'), std::string::npos) << text;
    EXPECT_NE(text.find('.'), std::string::npos) << text;
    EXPECT_EQ(std::stod(text), x) << text;
  }
  EXPECT_EQ(UrNumber(1.0), "1.0");
  EXPECT_EQ(UrNumber(0.25), "0.25");
}

TEST(UrScriptOptions, BadValuesAreNamed) {
  UrScriptOptions o;
  o.trigger_output = 8;
  EXPECT_EQ(o.Validate().message(), "trigger_output 8 is not a standard digital output (0..7)");
  o = {};
  o.pulse_s = 0.0;
  EXPECT_EQ(o.Validate().message(), "pulse length 0 s must be > 0");
  o = {};
  o.done_register = 24;
  EXPECT_EQ(o.Validate().message(), "done_register 24 is not an output integer register (0..23)");
}

}  // namespace
}  // namespace vilc
