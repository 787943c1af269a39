#include "vilc/drivers/command_guard.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "vilc/drivers/abb_driver.h"
#include "vilc/drivers/abb_rapid_interpreter.h"
#include "vilc/drivers/controller_standin.h"
#include "vilc/drivers/ur_driver.h"
#include "vilc/drivers/ur_script_interpreter.h"
#include "vilc/robot/irb120.h"
#include "vilc/robot/rig.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;

constexpr double kCap = 0.5;
constexpr double kMargin = 0.01;

CommandGuard Irb120Guard() {
  StatusOr<CommandGuard> guard = CommandGuard::Create(Irb120Model(), kCap, kMargin);
  EXPECT_TRUE(guard.ok()) << guard.status().message();
  return *guard;
}

std::vector<JointVector> Home(int waypoints) {
  return std::vector<JointVector>(static_cast<size_t>(waypoints), JointVector::Zero(6));
}

TEST(CommandGuard, AcceptsACommandInsideTheLimitsAndTheCap) {
  const CommandGuard guard = Irb120Guard();
  EXPECT_TRUE(guard.CheckCommand(Home(3), kCap).ok());
  JointVector speeds = guard.limits().max_velocity * kCap;
  EXPECT_TRUE(guard.CheckJointSpeeds(speeds).ok());
}

TEST(CommandGuard, NamesTheWaypointJointAndLimitOfARefusal) {
  const CommandGuard guard = Irb120Guard();
  const KinematicModel robot = Irb120Model();
  std::vector<JointVector> command = Home(4);
  // Joint 3 of the IRB 120: [-110, 70] deg; 1e-3 rad inside the limit is
  // inside the 0.01 rad margin.
  command[2][2] = robot.upper_limits()[2] - 1e-3;
  const Status s = guard.CheckCommand(command, 0.3);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(),
            fmt::format("waypoint 2, joint 3 ({}): {:.6f} rad is above the upper limit {:.6f} rad "
                        "(margin 0.01 rad)",
                        robot.joints()[2].name, command[2][2], robot.upper_limits()[2]));
}

TEST(CommandGuard, RefusesASpeedAboveTheCapAndAJointSpeedAboveTheScaledLimit) {
  const CommandGuard guard = Irb120Guard();
  EXPECT_EQ(guard.CheckSpeed(0.6).message(), "speed override 0.6 is above the speed cap 0.5");
  EXPECT_THAT(guard.CheckSpeed(std::nan("")).message(), HasSubstr("not a positive speed"));
  JointVector speeds = guard.limits().max_velocity * kCap;
  speeds[4] *= 1.001;
  EXPECT_THAT(guard.CheckJointSpeeds(speeds).message(),
              HasSubstr(fmt::format("joint 5 ({}): speed", guard.limits().joint_names[4])));
}

TEST(CommandGuard, RejectsLimitsThatCannotHoldACommand) {
  EXPECT_THAT(CommandGuard::Create(Irb120Model(), 1.5).status().message(),
              HasSubstr("speed_cap 1.5 is outside (0, 1]"));
  EXPECT_THAT(CommandGuard::Create(Irb120Model(), 0.5, 5.0).status().message(),
              HasSubstr("with margin 5"));
}

// One random command of the property test: mostly inside, often within a
// few margins of a limit, sometimes broken (NaN, Inf, wrong joint count,
// no waypoints), with a random speed override and joint speeds that are
// sometimes above the scaled limit.
struct RandomCommand {
  std::vector<JointVector> waypoints;
  double speed = 0.0;
  JointVector joint_speeds;
};

RandomCommand Draw(const CommandLimits& limits, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> count(0, 8);
  RandomCommand c;
  const int waypoints = count(rng);
  for (int i = 0; i < waypoints; ++i) {
    const int joints = unit(rng) < 0.03 ? 5 + 2 * static_cast<int>(unit(rng) < 0.5) : 6;
    JointVector q(joints);
    for (int k = 0; k < joints; ++k) {
      const int kk = std::min(k, 5);
      const double lo = limits.lower[kk];
      const double hi = limits.upper[kk];
      const double r = unit(rng);
      if (r < 0.05) {  // within +-3 margins of a limit
        const double edge = unit(rng) < 0.5 ? lo : hi;
        q[k] = edge + (unit(rng) - 0.5) * 6.0 * limits.limit_margin;
      } else if (r < 0.055) {
        q[k] = unit(rng) < 0.5 ? std::nan("") : std::numeric_limits<double>::infinity();
      } else {
        q[k] = lo + (hi - lo) * (unit(rng) * 1.04 - 0.02);
      }
    }
    c.waypoints.push_back(q);
  }
  c.speed = unit(rng) < 0.02 ? std::nan("") : unit(rng) * 0.7;
  c.joint_speeds = limits.max_velocity * (unit(rng) * 0.6);
  return c;
}

// What a command that passes must satisfy, checked independently.
bool InsideEverything(const CommandLimits& limits, const RandomCommand& c) {
  if (c.waypoints.empty() || !(c.speed > 0.0 && c.speed <= limits.speed_cap)) {
    return false;
  }
  for (const JointVector& q : c.waypoints) {
    if (q.size() != 6 || !q.allFinite()) {
      return false;
    }
    for (int k = 0; k < 6; ++k) {
      if (q[k] < limits.lower[k] + limits.limit_margin ||
          q[k] > limits.upper[k] - limits.limit_margin) {
        return false;
      }
    }
  }
  for (int k = 0; k < 6; ++k) {
    if (c.joint_speeds[k] > limits.speed_cap * limits.max_velocity[k]) {
      return false;
    }
  }
  return true;
}

// A refusal names what it refuses: a joint and its limit, the speed cap, the
// joint count or the empty command.
void ExpectNamesTheLimit(const CommandLimits& limits, const std::string& message) {
  const bool joint = message.find("joint ") != std::string::npos &&
                     (message.find("limit") != std::string::npos ||
                      message.find("not a finite position") != std::string::npos);
  const bool other = message.find("speed cap") != std::string::npos ||
                     message.find("not a positive speed") != std::string::npos ||
                     message.find("joint values for a robot with 6 joints") != std::string::npos ||
                     message == "the command has no waypoints";
  EXPECT_TRUE(joint || other) << message;
  for (size_t k = 0; k < limits.joint_names.size(); ++k) {
    const std::string label = fmt::format("joint {} (", k + 1);
    if (message.find(label) != std::string::npos) {
      EXPECT_THAT(message, HasSubstr(label + limits.joint_names[k] + ")"));
    }
  }
}

// The kind of a refusal, for the counts the property test prints.
std::string RefusalKind(const std::string& message) {
  for (const char* kind :
       {"below the lower limit", "above the upper limit", "not a finite", "velocity limit",
        "speed cap", "not a positive speed", "joint values for", "no waypoints"}) {
    if (message.find(kind) != std::string::npos) {
      return kind;
    }
  }
  return "other";
}

TEST(CommandGuardProperty, TenThousandRandomCommandsNeverPassOutsideTheLimits) {
  const CommandGuard guard = Irb120Guard();
  const CommandLimits& limits = guard.limits();
  std::mt19937_64 rng(20261221);
  int passed = 0;
  std::map<std::string, int> refusals;
  for (int trial = 0; trial < 10000; ++trial) {
    const RandomCommand c = Draw(limits, rng);
    Status s = guard.CheckCommand(c.waypoints, c.speed);
    if (s.ok()) {
      s = guard.CheckJointSpeeds(c.joint_speeds);
    }
    ASSERT_EQ(s.ok(), InsideEverything(limits, c)) << "trial " << trial << ": " << s.message();
    if (s.ok()) {
      ++passed;
    } else {
      ExpectNamesTheLimit(limits, s.message());
      ++refusals[RefusalKind(s.message())];
    }
  }
  std::string counts;
  for (const auto& [kind, n] : refusals) {
    counts += fmt::format(", {} {}", n, kind);
  }
  std::printf("10000 commands: %d passed%s\n", passed, counts.c_str());
  // Both outcomes are well represented (the draw is not degenerate).
  EXPECT_GT(passed, 500);
  EXPECT_LT(passed, 9500);
}

// What a controller would run, checked independently: every waypoint
// inside the limits with the margin (after the program's own rounding: RAPID
// holds 32-bit floats of degrees) and the speed at most the cap.
bool ProgramInside(const CommandLimits& limits, const std::vector<JointVector>& waypoints,
                   double speed) {
  // RAPID's 32-bit floats of degrees: a value at the margin's edge may round
  // past it by half an ulp (about 1e-7 rad); never past the limit itself.
  constexpr double kFloatRounding = 2e-7;  // rad
  if (!(speed > 0.0 && speed <= limits.speed_cap + 1e-12)) {
    return false;
  }
  for (const JointVector& q : waypoints) {
    for (int k = 0; k < 6; ++k) {
      if (q[k] < limits.lower[k] + limits.limit_margin - kFloatRounding ||
          q[k] > limits.upper[k] - limits.limit_margin + kFloatRounding) {
        return false;
      }
    }
  }
  return true;
}

// The drivers: 10^4 random commands at random speed overrides through each
// controller driver's program generation. Every program that comes out is
// read back by its stand-in's interpreter (what the controller would run)
// and holds only waypoints inside the limits at a speed within the cap;
// a command outside them never gives a program.
TEST(CommandGuardProperty, NoControllerProgramLeavesTheLimits) {
  const Rig rig =
      LoadRig(std::string(VILC_SOURCE_DIR) + "/configs/rigs/irb120_photonfocus.yaml").value();
  const CellModel model{rig, CameraModel::Pinhole(320, 240, 280.0, 280.0), {}, 0.0};
  const CommandLimits limits = Irb120Guard().limits();
  AbbOptions abb_options;
  abb_options.host = "127.0.0.1";
  abb_options.speed_cap = kCap;
  abb_options.limit_margin = kMargin;
  UrRobotOptions ur_options;
  ur_options.host = "127.0.0.1";
  ur_options.speed_cap = kCap;
  ur_options.limit_margin = kMargin;
  std::mt19937_64 rng(42);
  std::map<std::string, int> programs;
  for (int trial = 0; trial < 10000; ++trial) {
    const RandomCommand c = Draw(limits, rng);
    const RunPlan plan{trial % 7, c.waypoints, ""};
    const bool inside = InsideEverything(limits, {c.waypoints, c.speed, JointVector::Zero(6)});
    StatusOr<std::unique_ptr<AbbRobotDriver>> abb =
        AbbRobotDriver::Create(abb_options, model, c.speed);
    ASSERT_TRUE(abb.ok()) << abb.status().message();
    StatusOr<std::string> rapid = (*abb)->Program(plan);
    if (rapid.ok()) {
      StatusOr<RapidProgram> read = InterpretRapidModule(*rapid, "vilc_run.mod");
      ASSERT_TRUE(read.ok()) << read.status().message();
      EXPECT_TRUE(ProgramInside(limits, read->waypoints, read->speed_percent / 100.0)) << trial;
      ++programs["abb"];
    } else if (!inside) {
      ExpectNamesTheLimit(limits, rapid.status().message());
    }
    UrRobotDriver ur(ur_options, rig.robot, c.speed);
    std::vector<UrCommandCheck> checks;
    StatusOr<std::string> script = ur.Program(plan, &checks);
    if (script.ok()) {
      StatusOr<UrScriptProgram> read = InterpretUrScript(*script);
      ASSERT_TRUE(read.ok()) << read.status().message();
      std::vector<JointVector> moved;
      for (const UrScriptMove& move : read->moves) {
        moved.push_back(move.q);
      }
      EXPECT_TRUE(ProgramInside(limits, moved, c.speed)) << trial;
      ++programs["ur"];
    }
    // Outside the limits there is no program; inside, only the programs'
    // own limits (RAPID needs 2 waypoints) refuse one.
    if (!inside) {
      EXPECT_FALSE(rapid.ok()) << trial;
      EXPECT_FALSE(script.ok()) << trial;
    }
  }
  std::printf("10000 commands: %d RAPID and %d URScript programs, every one inside\n",
              programs["abb"], programs["ur"]);
  EXPECT_GT(programs["abb"], 500);
  EXPECT_GT(programs["ur"], 500);
}

TEST(StandInFault, ParsesKindRunWaypointAndDelay) {
  StatusOr<StandInFault> fault = ParseStandInFault("drop@2:5");
  ASSERT_TRUE(fault.ok()) << fault.status().message();
  EXPECT_EQ(fault->kind, StandInFaultKind::kDropConnection);
  EXPECT_EQ(fault->run, 2);
  EXPECT_EQ(fault->waypoint, 5);
  fault = ParseStandInFault("slow:3+0.25");
  ASSERT_TRUE(fault.ok()) << fault.status().message();
  EXPECT_EQ(fault->kind, StandInFaultKind::kSlow);
  EXPECT_EQ(fault->run, -1);
  EXPECT_EQ(fault->waypoint, 3);
  EXPECT_DOUBLE_EQ(fault->delay_s, 0.25);
  EXPECT_EQ(ParseStandInFault("stop").value().kind, StandInFaultKind::kProtectiveStop);
}

TEST(StandInFault, NamesTheBadPart) {
  EXPECT_EQ(ParseStandInFault("crash:2").status().message(),
            "fault 'crash:2': unknown kind 'crash' (drop, error, stop, slow)");
  EXPECT_EQ(ParseStandInFault("error@x").status().message(),
            "fault 'error@x': run 'x' is not a count >= 0");
  EXPECT_EQ(ParseStandInFault("slow+-1").status().message(),
            "fault 'slow+-1': delay '-1' is not a positive number of seconds");
}

}  // namespace
}  // namespace vilc
