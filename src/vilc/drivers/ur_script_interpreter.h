#pragma once

// The URScript subset of the UR stand-in (ur_standin.h): exactly what the
// generator writes (ur_script.h), and nothing else. A program is read as a
// controller reads it: `def NAME():` ... `end`, one statement a line,
// `#` comments; the statements
//
//   NAME = EXPR                  numbers, True/False, "strings", [lists],
//                                NAME, EXPR + EXPR, EXPR - EXPR
//   NAME = run THREAD()          starts a thread defined with
//   thread THREAD(): ... end     (at the top of the program)
//   join NAME
//   movej(LIST, a=NUM, v=NUM, r=NUM)
//   set_standard_digital_out(N, BOOL)
//   sleep(NUM)
//   write_output_integer_register(N, INT)
//   textmsg(EXPR, ...)
//
// Anything else is an error naming the line, as the controller reports a
// compile or runtime error: nothing is skipped. Running the program records
// its moves, the trigger pulses (rising edge, after which move, how long)
// and the register writes; the motion itself is the stand-in's business.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "vilc/robot/kinematic_model.h"
#include "vilc/util/status.h"

namespace vilc {

struct UrScriptMove {
  JointVector q;  // rad
  double a = 0.0;
  double v = 0.0;
  double r = 0.0;
  int line = 0;
};

// A pulse on a standard digital output: set True after move `after_move`
// (-1: before the first move) and False again `length_s` of sleep() later.
struct UrScriptPulse {
  int output = 0;
  int after_move = -1;
  double length_s = 0.0;
  bool in_thread = false;
  int line = 0;
};

struct UrScriptRegisterWrite {
  int reg = 0;
  int64_t value = 0;
  int after_move = -1;
};

struct UrScriptProgram {
  std::string name;
  bool has_run = false;
  int run = 0;  // the variable vilc_run
  std::vector<UrScriptMove> moves;
  std::vector<UrScriptPulse> pulses;
  std::vector<UrScriptRegisterWrite> register_writes;
  std::vector<std::string> messages;  // textmsg
  std::vector<std::string> threads;   // threads started, by name
};

// Runs `text` in the interpreter; an error is "line N: ..." with what the
// controller would report.
StatusOr<UrScriptProgram> InterpretUrScript(const std::string& text);

}  // namespace vilc
