#include "vilc/drivers/abb_rapid.h"

#include <cmath>
#include <cstdlib>
#include <string_view>

#include <fmt/format.h>

#include "vilc/util/parse.h"

namespace vilc {
namespace {

constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
constexpr int kRapidAxes = 6;
// RAPID's longest identifier (RobotWare: 32 characters).
constexpr size_t kRapidMaxIdentifier = 32;
// How long the program waits for the last trigger's interrupt routine after
// the robot has stopped at the last waypoint (s); a lost trigger stops the
// program with ERR_WAIT_MAXTIME.
constexpr double kLastTrapWaitS = 2.0;

constexpr const char* kRapidZones[] = {"fine", "z0",  "z1",  "z5",  "z10",  "z15",  "z20", "z30",
                                       "z40",  "z50", "z60", "z80", "z100", "z150", "z200"};

bool IsRapidIdentifier(const std::string& name) {
  if (name.empty() || name.size() > kRapidMaxIdentifier ||
      !std::isalpha(static_cast<unsigned char>(name[0]))) {
    return false;
  }
  for (char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') {
      return false;
    }
  }
  return true;
}

Status CheckSpec(const RapidProgramSpec& spec) {
  if (spec.commanded.size() < 2) {
    return InvalidArgument("a RAPID run needs at least 2 waypoints, the command has {}",
                           spec.commanded.size());
  }
  for (size_t i = 0; i < spec.commanded.size(); ++i) {
    if (spec.commanded[i].size() != kRapidAxes) {
      return InvalidArgument("waypoint {}: {} joint values, a RAPID jointtarget has {} robot axes",
                             i, spec.commanded[i].size(), kRapidAxes);
    }
    if (!spec.commanded[i].allFinite()) {
      return InvalidArgument("waypoint {}: a joint value is not finite", i);
    }
  }
  if (!std::isfinite(spec.speed_override) || spec.speed_override <= 0.0 ||
      spec.speed_override > 1.0) {
    return InvalidArgument("speed override {} is outside (0, 1]", spec.speed_override);
  }
  if (!IsRapidZone(spec.zone)) {
    return InvalidArgument("zone '{}' is not a predefined RAPID zone (fine, z0, z1, z5, ... z200)",
                           spec.zone);
  }
  if (!IsRapidIdentifier(spec.trigger_output)) {
    return InvalidArgument("trigger output '{}' is not a RAPID signal name", spec.trigger_output);
  }
  if (!std::isfinite(spec.pulse_s) || spec.pulse_s <= 0.0 || spec.pulse_s > 2000.0) {
    return InvalidArgument("pulse length {} s is outside (0, 2000]", spec.pulse_s);
  }
  if (spec.run < 0) {
    return InvalidArgument("run {} is negative", spec.run);
  }
  return Status::Ok();
}

// A jointtarget literal of the floats the controller holds (9 significant
// digits give a float back exactly), external axes unused (9E+09).
std::string JointTargetLiteral(const JointVector& q) {
  std::string axes;
  for (Eigen::Index k = 0; k < kRapidAxes; ++k) {
    axes += fmt::format("{}{:.9g}", k == 0 ? "" : ",", static_cast<float>(q[k] / kRadPerDeg));
  }
  return "[[" + axes + "],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]";
}

std::string ModuleHeader(const RapidProgramSpec& spec) {
  return fmt::format(
      "MODULE {}\n"
      "  ! vilc run {}: {} commanded waypoints (jointtarget, degrees) at {:.6g} % speed,\n"
      "  ! zone {}. Loaded, started and unloaded by vilc over Robot Web Services.\n"
      "  ! At each waypoint TriggIO sets {} (the camera's hardware trigger) where\n"
      "  ! the motion system passes the waypoint, and TriggInt runs vilc_log_trap at\n"
      "  ! the same point: a TRAP is where RAPID can act at the trigger instant\n"
      "  ! while the robot flies on (a Write after each move would run when the\n"
      "  ! program pointer gets there, ahead of the robot). The TRAP ends the pulse\n"
      "  ! (PulseDO \\High resets the output after \\PLength) and logs CJointT()\n"
      "  ! and the clock to HOME:, which vilc fetches over the file service.\n"
      "  ! TriggJ takes a robtarget: CalcRobT gives each jointtarget's pose with its\n"
      "  ! configuration, which ConfJ \\On keeps, so the robot reaches those joints.\n",
      kRapidModuleName, spec.run, spec.commanded.size(), spec.speed_override * 100.0, spec.zone,
      spec.trigger_output);
}

std::string ModuleData(const RapidProgramSpec& spec) {
  std::string text = fmt::format(
      "  CONST num vilc_run := {};\n"
      "  CONST num vilc_waypoint_count := {};\n"
      "  CONST num vilc_speed_percent := {:.6g};\n"
      "  CONST num vilc_pulse_s := {:.6g};\n"
      "  CONST string vilc_log_file := \"{}\";\n",
      spec.run, spec.commanded.size(), spec.speed_override * 100.0, spec.pulse_s,
      RapidLogFile(spec.run));
  for (size_t i = 0; i < spec.commanded.size(); ++i) {
    text += fmt::format("  CONST jointtarget vilc_wp{} := {};\n", i + 1,
                        JointTargetLiteral(spec.commanded[i]));
  }
  return text +
         "  VAR triggdata vilc_trigg_output;\n"
         "  VAR triggdata vilc_trigg_log;\n"
         "  VAR intnum vilc_log_int;\n"
         "  VAR iodev vilc_log;\n"
         "  VAR clock vilc_clock;\n"
         "  VAR num vilc_k := 0;\n";
}

std::string MainRoutine(const RapidProgramSpec& spec) {
  const std::string& out = spec.trigger_output;
  std::string text = fmt::format(
      "  PROC main()\n"
      "    ConfJ \\On;\n"
      "    VelSet vilc_speed_percent, {};\n"
      "    vilc_k := 0;\n"
      "    Open \"HOME:\" \\File:=vilc_log_file, vilc_log \\Write;\n"
      "    Write vilc_log, \"vilc_run \" \\Num:=vilc_run;\n"
      "    IDelete vilc_log_int;\n"
      "    CONNECT vilc_log_int WITH vilc_log_trap;\n"
      "    TriggIO vilc_trigg_output, 0 \\DOp:={}, 1;\n"
      "    TriggInt vilc_trigg_log, 0, vilc_log_int;\n"
      "    ! The first waypoint, at rest: the run's clock starts here.\n"
      "    MoveAbsJ vilc_wp1, {}, fine, tool0;\n"
      "    ClkReset vilc_clock;\n"
      "    ClkStart vilc_clock;\n"
      "    PulseDO \\High \\PLength:=vilc_pulse_s, {};\n"
      "    vilc_log_point;\n",
      kRapidMaxTcpSpeed, out, kRapidApproachSpeed, out);
  for (size_t i = 1; i < spec.commanded.size(); ++i) {
    const bool last = i + 1 == spec.commanded.size();
    text += fmt::format(
        "    TriggJ CalcRobT(vilc_wp{}, tool0), vmax, vilc_trigg_output \\T2:=vilc_trigg_log, {}, "
        "tool0;\n",
        i + 1, last ? "fine" : spec.zone);
  }
  return text + fmt::format(
                    "    ! The last TRAP has run when every waypoint is logged.\n"
                    "    WaitUntil vilc_k = vilc_waypoint_count \\MaxTime:={:.6g};\n"
                    "    Write vilc_log, \"end\";\n"
                    "    Close vilc_log;\n"
                    "    IDelete vilc_log_int;\n"
                    "    ClkStop vilc_clock;\n"
                    "  ENDPROC\n",
                    kLastTrapWaitS);
}

std::string LogRoutines(const RapidProgramSpec& spec) {
  // RAPID strings hold at most 80 characters: one line in three Writes.
  std::string axes[2];
  for (int k = 0; k < kRapidAxes; ++k) {
    axes[k / 3] += fmt::format("{}\" \" + NumToStr(joints.robax.rax_{}, {})",
                               k % 3 == 0 ? "" : " + ", k + 1, kRapidLogDecimals);
  }
  return fmt::format(
      "  PROC vilc_log_point()\n"
      "    VAR jointtarget joints;\n"
      "    joints := CJointT();\n"
      "    vilc_k := vilc_k + 1;\n"
      "    Write vilc_log, NumToStr(vilc_k, 0) + \" \" + NumToStr(ClkRead(vilc_clock \\HighRes), "
      "{}) "
      "\\NoNewLine;\n"
      "    Write vilc_log, {} \\NoNewLine;\n"
      "    Write vilc_log, {};\n"
      "  ENDPROC\n"
      "  TRAP vilc_log_trap\n"
      "    PulseDO \\High \\PLength:=vilc_pulse_s, {};\n"
      "    vilc_log_point;\n"
      "  ENDTRAP\n",
      kRapidLogDecimals, axes[0], axes[1], spec.trigger_output);
}

// One number of a log line, naming the line on failure.
StatusOr<double> LogNumber(std::string_view token, int line) {
  StatusOr<double> value = ParseDouble(token);
  if (!value.ok()) {
    return ParseError("joint log line {}: '{}' is not a number", line, token);
  }
  return value;
}

Status ParseLogRow(const std::vector<std::string_view>& tokens, int line, int row,
                   RapidJointLog* log) {
  if (tokens.size() != 2 + kRapidAxes) {
    return ParseError("joint log line {}: {} fields, expected {} (waypoint, time, 6 joints)", line,
                      tokens.size(), 2 + kRapidAxes);
  }
  if (tokens[0] != std::to_string(row + 1)) {
    return ParseError("joint log line {}: waypoint '{}', expected {}", line, tokens[0], row + 1);
  }
  StatusOr<double> time = LogNumber(tokens[1], line);
  if (!time.ok()) {
    return time.status();
  }
  JointVector q(kRapidAxes);
  for (int k = 0; k < kRapidAxes; ++k) {
    StatusOr<double> deg = LogNumber(tokens[static_cast<size_t>(k) + 2], line);
    if (!deg.ok()) {
      return deg.status();
    }
    q[k] = *deg * kRadPerDeg;
  }
  log->table.joints.push_back(q);
  log->table.times.push_back(*time);
  return Status::Ok();
}

}  // namespace

bool IsRapidZone(const std::string& zone) {
  for (const char* known : kRapidZones) {
    if (zone == known) {
      return true;
    }
  }
  return false;
}

std::string RapidProgramFile(int run) { return fmt::format("vilc_run_{:04d}.mod", run); }
std::string RapidLogFile(int run) { return fmt::format("vilc_run_{:04d}.log", run); }

StatusOr<std::string> GenerateRapidModule(const RapidProgramSpec& spec) {
  if (Status s = CheckSpec(spec); !s.ok()) {
    return s;
  }
  return ModuleHeader(spec) + ModuleData(spec) + "\n" + MainRoutine(spec) + "\n" +
         LogRoutines(spec) + "ENDMODULE\n";
}

StatusOr<RapidJointLog> ParseRapidJointLog(const std::string& text, int run, int waypoints) {
  RapidJointLog log;
  int line = 0;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    end = end == std::string::npos ? text.size() : end;
    const std::string_view row = Trim(std::string_view(text).substr(begin, end - begin));
    begin = end + 1;
    ++line;
    if (log.complete) {
      return ParseError("joint log line {}: '{}' after the end", line, row);
    }
    const std::vector<std::string_view> tokens = SplitWhitespace(row);
    if (line == 1) {
      if (tokens.size() != 2 || tokens[0] != "vilc_run" || tokens[1] != std::to_string(run)) {
        return ParseError("joint log line 1: '{}', expected 'vilc_run {}' (a log of another run?)",
                          row, run);
      }
    } else if (tokens.size() == 1 && tokens[0] == "end") {
      log.complete = true;
    } else if (Status s =
                   ParseLogRow(tokens, line, static_cast<int>(log.table.joints.size()), &log);
               !s.ok()) {
      return s;
    }
  }
  if (line == 0) {
    return ParseError("the joint log is empty");
  }
  const int rows = static_cast<int>(log.table.joints.size());
  if (rows > waypoints || (log.complete && rows != waypoints)) {
    return ParseError("the joint log has {} waypoints, the program {}", rows, waypoints);
  }
  return log;
}

}  // namespace vilc
