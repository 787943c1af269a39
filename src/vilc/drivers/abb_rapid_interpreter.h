#pragma once

// The RAPID the ABB stand-in understands (abb_standin.h): exactly the
// statements abb_rapid.h's generator writes, checked the way a controller
// checks a module on load (names declared, of the right type, arguments of
// the right form). Anything else is a load error naming the line, as
// RobotWare reports a syntax or semantic error; nothing is skipped.
//
// Interpreting the module gives its data (the waypoints as the controller
// holds them: floats of degrees, here in rad) and the steps of `main` with
// the calls and the interrupt routine resolved, which the stand-in then
// executes on the simulated cell.

#include <string>
#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

// One term of a log line (`Write`'s string expression): a literal, or
// NumToStr of the waypoint counter, the clock or one measured axis.
struct RapidLogTerm {
  enum class Kind { kLiteral, kCounter, kClock, kAxis };
  Kind kind = Kind::kLiteral;
  std::string literal;
  int axis = 0;      // 0-based, kAxis
  int decimals = 0;  // NumToStr's
};

// The line the log routine writes for one waypoint (its Writes, joined).
struct RapidLogFormat {
  std::vector<RapidLogTerm> terms;
  // `waypoint` is the counter after its increment (1-based), `time` the
  // clock (s), `joints` CJointT() (rad; written in degrees as floats).
  std::string Format(int waypoint, double time, const JointVector& joints) const;
};

struct RapidStep {
  enum class Kind {
    kWriteLine,   // `text` to the log (+ newline)
    kApproach,    // MoveAbsJ to `waypoint` (fine): untimed, before the clock
    kClockStart,  // ClkStart (after ClkReset)
    kPulse,       // PulseDO \High on the trigger output for `max_time` s
    kLogPoint,    // the log routine: a line of the counter, clock and CJointT()
    kTriggMove,   // TriggJ to `waypoint` with `zone`; triggers at its end
    kWaitLogged,  // WaitUntil every waypoint is logged, at most `max_time`
    kCloseLog,
  };
  Kind kind = Kind::kWriteLine;
  int line = 0;  // in the module (1-based)
  std::string text;
  int waypoint = 0;  // 0-based
  std::string zone;
  bool output_trigger = false;  // kTriggMove: TriggIO sets the output at the end
  bool log_trap = false;        // kTriggMove: TriggInt runs the log TRAP at the end
  double max_time = 0.0;        // kWaitLogged: \MaxTime; kPulse: \PLength
};

struct RapidProgram {
  std::string module;
  int run = 0;
  std::vector<JointVector> waypoints;  // rad, from the floats of degrees
  double speed_percent = 100.0;        // VelSet's override
  double max_tcp_speed = 0.0;          // VelSet's max (mm/s)
  std::string move_speed;              // the speeddata of the TriggJ moves
  std::string trigger_output;          // the signal TriggIO and PulseDO set
  double pulse_s = 0.0;                // PulseDO \PLength
  std::string log_file;                // in HOME:
  RapidLogFormat log_format;
  std::vector<RapidStep> steps;       // main, in order
  std::vector<RapidStep> trap_steps;  // the log TRAP's, run at each TriggJ's end
  int statements = 0;                 // statements checked (every line but comments)
};

// Loads `text` (the file `file`, for the messages): a syntax or semantic
// error is a ParseError "FILE line N: ...: 'statement'".
StatusOr<RapidProgram> InterpretRapidModule(const std::string& text, const std::string& file);

}  // namespace vilc
