#include "vilc/drivers/abb_rapid_interpreter.h"

#include <cstdlib>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <string_view>

#include <fmt/format.h>

#include "vilc/util/parse.h"

namespace vilc {
namespace {

constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
constexpr int kAxes = 6;

// A RAPID num literal, and an argument: a literal or a CONST num's name.
#define VILC_NUM R"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
#define VILC_ARG "(" VILC_NUM R"(|[A-Za-z]\w*))"
#define VILC_AXES6 \
  "(" VILC_NUM "),(" VILC_NUM "),(" VILC_NUM "),(" VILC_NUM "),(" VILC_NUM "),(" VILC_NUM ")"

struct Line {
  int number = 0;
  std::string text;
};

struct Routine {
  bool trap = false;
  Line head;
  std::vector<Line> body;
};

// The patterns are literals: each is compiled once.
const std::regex& Pattern(const char* pattern) {
  thread_local std::map<const char*, std::regex> compiled;
  auto it = compiled.find(pattern);
  if (it == compiled.end()) {
    it = compiled.emplace(pattern, std::regex(pattern)).first;
  }
  return it->second;
}

bool Match(const std::string& text, const char* pattern, std::smatch* m) {
  return std::regex_match(text, *m, Pattern(pattern));
}

// A num as the controller holds it (a 32-bit float).
float ParseNum(const std::string& text) { return std::strtof(text.c_str(), nullptr); }

// The terms of `a + "b" + c`, split outside string literals.
std::vector<std::string> SplitTerms(const std::string& expression) {
  std::vector<std::string> terms;
  std::string term;
  bool quoted = false;
  for (size_t i = 0; i < expression.size(); ++i) {
    const char c = expression[i];
    if (c == '"') {
      quoted = !quoted;
    }
    if (!quoted && expression.compare(i, 3, " + ") == 0) {
      terms.push_back(term);
      term.clear();
      i += 2;
      continue;
    }
    term += c;
  }
  terms.push_back(term);
  return terms;
}

class Loader {
 public:
  explicit Loader(std::string file) : file_(std::move(file)) {}
  StatusOr<RapidProgram> Load(const std::string& text);

 private:
  Status Error(const Line& line, std::string_view what) const {
    return ParseError("{} line {}: {}: '{}'", file_, line.number, what, line.text);
  }
  Status Declaration(const Line& line);
  Status RoutineLine(const Line& line);
  Status Statement(const Line& line, bool trap);
  // nullopt: not a statement of theirs.
  std::optional<Status> SetupStatement(const Line& line);
  std::optional<Status> TriggerStatement(const Line& line);
  std::optional<Status> MotionStatement(const Line& line);
  Status MoveStatement(const Line& line, const std::smatch& m, bool approach);
  Status LogRoutine(const Routine& routine);
  Status LogWrite(const Line& line, const std::string& expression, const std::string& jointtarget,
                  const std::string& counter, bool new_line);
  StatusOr<float> Arg(const Line& line, const std::string& text) const;
  Status Expect(const Line& line, const std::string& name, const std::string& type) const;
  // The one digital output the program sets (TriggIO) and pulses (PulseDO).
  Status TriggerOutput(const Line& line, const std::string& signal) {
    if (program_.trigger_output.empty()) {
      program_.trigger_output = signal;
    } else if (signal != program_.trigger_output) {
      return Error(line, fmt::format("signal '{}' is not the trigger output {}", signal,
                                     program_.trigger_output));
    }
    return Status::Ok();
  }
  Status Call(const Line& line, const std::string& name, bool trap, std::vector<RapidStep>* steps);
  RapidStep Step(RapidStep::Kind kind, const Line& line) const {
    RapidStep step;
    step.kind = kind;
    step.line = line.number;
    return step;
  }

  std::string file_;
  RapidProgram program_;
  std::map<std::string, float> nums_;
  std::map<std::string, std::string> strings_;
  std::map<std::string, int> targets_;       // jointtarget -> waypoint index
  std::map<std::string, std::string> vars_;  // name -> type
  std::map<std::string, Routine> routines_;
  Routine* open_routine_ = nullptr;
  bool module_ended_ = false;
  // What main has set up when a statement runs.
  std::map<std::string, std::string> connected_;  // intnum -> TRAP
  std::map<std::string, std::string> triggs_;     // triggdata -> "output" or an intnum
  bool speed_set_ = false;
  bool log_open_ = false;
  bool clock_running_ = false;
  bool logged_routine_ = false;
  std::set<std::string> checked_;  // the routines interpreted
};

StatusOr<float> Loader::Arg(const Line& line, const std::string& text) const {
  if (std::regex_match(text, Pattern(VILC_NUM))) {
    return ParseNum(text);
  }
  const auto it = nums_.find(text);
  if (it == nums_.end()) {
    return Error(line, fmt::format("'{}' is not a num constant", text));
  }
  return it->second;
}

Status Loader::Expect(const Line& line, const std::string& name, const std::string& type) const {
  const auto it = vars_.find(name);
  if (it == vars_.end()) {
    return Error(line, fmt::format("unknown name '{}'", name));
  }
  if (it->second != type) {
    return Error(line, fmt::format("'{}' is a {}, expected a {}", name, it->second, type));
  }
  return Status::Ok();
}

Status Loader::Declaration(const Line& line) {
  std::smatch m;
  const std::string& t = line.text;
  if (Match(t, "CONST num (\\w+) := (" VILC_NUM ");", &m)) {
    nums_[m[1]] = ParseNum(m[2]);
  } else if (Match(t, "CONST string (\\w+) := \"([^\"]*)\";", &m)) {
    strings_[m[1]] = m[2];
  } else if (Match(t,
                   "CONST jointtarget (\\w+) := \\[\\[" VILC_AXES6 "\\],\\[" VILC_AXES6 "\\]\\];",
                   &m)) {
    JointVector q(kAxes);
    for (int k = 0; k < kAxes; ++k) {
      q[k] = static_cast<double>(ParseNum(m[static_cast<size_t>(k) + 2])) * kRadPerDeg;
      if (ParseNum(m[static_cast<size_t>(k) + 8]) != 9e9F) {
        return Error(line, "external axes are not supported (9E+09 only)");
      }
    }
    targets_[m[1]] = static_cast<int>(program_.waypoints.size());
    program_.waypoints.push_back(q);
  } else if (Match(t, "VAR (triggdata|intnum|iodev|clock) (\\w+);", &m)) {
    vars_[m[2]] = m[1];
  } else if (Match(t, "VAR num (\\w+) := (" VILC_NUM ");", &m)) {
    vars_[m[1]] = "num";
  } else if (Match(t, "(PROC|TRAP) (\\w+)(\\(\\))?", &m) && (m[1] == "PROC") == m[3].matched) {
    Routine& routine = routines_[m[2]];
    routine.trap = m[1] == "TRAP";
    routine.head = line;
    open_routine_ = &routine;
  } else if (t == "ENDMODULE") {
    module_ended_ = true;
  } else {
    return Error(line, "unknown declaration");
  }
  return Status::Ok();
}

Status Loader::RoutineLine(const Line& line) {
  if ((line.text == "ENDPROC" && !open_routine_->trap) ||
      (line.text == "ENDTRAP" && open_routine_->trap)) {
    open_routine_ = nullptr;
    return Status::Ok();
  }
  if (line.text == "ENDPROC" || line.text == "ENDTRAP" || line.text == "ENDMODULE") {
    return Error(line, "the routine is not ended");
  }
  open_routine_->body.push_back(line);
  return Status::Ok();
}

// The log routine: a local jointtarget, CJointT(), the counter's increment
// and the Writes of one line.
Status Loader::LogRoutine(const Routine& routine) {
  const std::vector<Line>& body = routine.body;
  std::smatch m;
  if (body.size() < 4) {
    return Error(routine.head, "the stand-in's log routine reads, counts and writes the joints");
  }
  if (!Match(body[0].text, "VAR jointtarget (\\w+);", &m)) {
    return Error(body[0], "the stand-in's log routine starts with a local jointtarget");
  }
  const std::string jointtarget = m[1];
  if (!Match(body[1].text, "(\\w+) := CJointT\\(\\);", &m) || m[1] != jointtarget) {
    return Error(body[1], "expected the CJointT() of the routine's jointtarget");
  }
  if (!Match(body[2].text, "(\\w+) := (\\w+) \\+ 1;", &m) || m[1] != m[2]) {
    return Error(body[2], "expected the waypoint counter's increment");
  }
  const std::string counter = m[1];
  if (Status s = Expect(body[2], counter, "num"); !s.ok()) {
    return s;
  }
  program_.log_format.terms.clear();
  for (size_t i = 3; i < body.size(); ++i) {
    if (!Match(body[i].text, "Write (\\w+), (.+?)( \\\\NoNewLine)?;", &m)) {
      return Error(body[i], "expected a Write of the log line");
    }
    if (Status s = Expect(body[i], m[1], "iodev"); !s.ok()) {
      return s;
    }
    if (Status s = LogWrite(body[i], m[2], jointtarget, counter, !m[3].matched); !s.ok()) {
      return s;
    }
  }
  logged_routine_ = true;
  return Status::Ok();
}

Status Loader::LogWrite(const Line& line, const std::string& expression,
                        const std::string& jointtarget, const std::string& counter, bool new_line) {
  for (const std::string& text : SplitTerms(expression)) {
    std::smatch m;
    RapidLogTerm term;
    if (Match(text, "\"([^\"]*)\"", &m)) {
      term.literal = m[1];
    } else if (Match(text, "NumToStr\\((.+), (\\d)\\)", &m)) {
      term.decimals = std::atoi(m[2].str().c_str());
      const std::string value = m[1];
      std::smatch v;
      if (value == counter) {
        term.kind = RapidLogTerm::Kind::kCounter;
      } else if (Match(value, "ClkRead\\((\\w+) \\\\HighRes\\)", &v)) {
        if (Status s = Expect(line, v[1], "clock"); !s.ok()) {
          return s;
        }
        term.kind = RapidLogTerm::Kind::kClock;
      } else if (Match(value, "(\\w+)\\.robax\\.rax_([1-6])", &v) && v[1] == jointtarget) {
        term.kind = RapidLogTerm::Kind::kAxis;
        term.axis = std::atoi(v[2].str().c_str()) - 1;
      } else {
        return Error(line, fmt::format("the stand-in does not log '{}'", value));
      }
    } else {
      return Error(line, fmt::format("unknown string term '{}'", text));
    }
    program_.log_format.terms.push_back(term);
  }
  if (new_line) {
    program_.log_format.terms.push_back({RapidLogTerm::Kind::kLiteral, "\n", 0, 0});
  }
  return Status::Ok();
}

Status Loader::Call(const Line& line, const std::string& name, bool trap,
                    std::vector<RapidStep>* steps) {
  const auto it = routines_.find(name);
  if (it == routines_.end() || it->second.trap) {
    return Error(line, fmt::format("'{}' is not a procedure", name));
  }
  if (!logged_routine_) {
    if (Status s = LogRoutine(it->second); !s.ok()) {
      return s;
    }
    checked_.insert(name);
  }
  if (!trap && (!log_open_ || !clock_running_)) {
    return Error(line, "the log routine runs with the log open and the clock running");
  }
  steps->push_back(Step(RapidStep::Kind::kLogPoint, line));
  return Status::Ok();
}

Status Loader::MoveStatement(const Line& line, const std::smatch& m, bool approach) {
  const auto target = targets_.find(m[1]);
  if (target == targets_.end()) {
    return Error(line, fmt::format("'{}' is not a jointtarget", m[1].str()));
  }
  if (!speed_set_) {
    return Error(line, "the stand-in moves after VelSet");
  }
  RapidStep step = Step(approach ? RapidStep::Kind::kApproach : RapidStep::Kind::kTriggMove, line);
  step.waypoint = target->second;
  step.zone = approach ? m[3].str() : m[5].str();
  if (step.zone != "fine" &&
      !std::regex_match(step.zone, Pattern("z(0|1|5|10|15|20|30|40|50|60|80|100|150|200)"))) {
    return Error(line, fmt::format("unknown zone '{}'", step.zone));
  }
  if (approach) {
    if (step.zone != "fine") {
      return Error(line, "the approach ends at rest (fine)");
    }
  } else {
    program_.move_speed = m[2];
    if (!log_open_ || !clock_running_) {
      return Error(line, "the log TRAP runs with the log open and the clock running");
    }
    for (const std::string& trigg : {m[3].str(), m[4].str()}) {
      if (Status s = Expect(line, trigg, "triggdata"); !s.ok()) {
        return s;
      }
      const auto defined = triggs_.find(trigg);
      if (defined == triggs_.end()) {
        return Error(line, fmt::format("triggdata '{}' is not defined (TriggIO, TriggInt)", trigg));
      }
      (defined->second == "output" ? step.output_trigger : step.log_trap) = true;
    }
    if (!step.output_trigger || !step.log_trap) {
      return Error(line, "the stand-in's TriggJ sets the output and runs the log TRAP");
    }
  }
  program_.steps.push_back(step);
  return Status::Ok();
}

Status Loader::Statement(const Line& line, bool trap) {
  std::smatch m;
  const std::string& t = line.text;
  std::vector<RapidStep>& steps = trap ? program_.trap_steps : program_.steps;
  if (Match(t, "PulseDO \\\\High \\\\PLength:=" VILC_ARG ", (\\w+);", &m)) {
    StatusOr<float> length = Arg(line, m[1]);
    if (!length.ok()) {
      return length.status();
    }
    if (Status s = TriggerOutput(line, m[2]); !s.ok()) {
      return s;
    }
    program_.pulse_s = *length;
    RapidStep step = Step(RapidStep::Kind::kPulse, line);
    step.max_time = *length;
    steps.push_back(step);
  } else if (Match(t, "(\\w+);", &m) && m[1] != "ENDPROC") {
    return Call(line, m[1], trap, &steps);
  } else if (trap) {
    return Error(line, "the stand-in's TRAP pulses the output and calls the log routine");
  } else {
    std::optional<Status> s = SetupStatement(line);
    if (!s) {
      s = TriggerStatement(line);
    }
    if (!s) {
      s = MotionStatement(line);
    }
    return s ? *s : Error(line, "unknown statement");
  }
  return Status::Ok();
}

// The statements of main that set the program up (speed, log, triggers).
std::optional<Status> Loader::SetupStatement(const Line& line) {
  std::smatch m;
  const std::string& t = line.text;
  std::vector<RapidStep>& steps = program_.steps;
  if (t == "ConfJ \\On;") {
    // Configuration control on: the stand-in's joint moves keep it anyway.
  } else if (Match(t, "(\\w+) := (" VILC_NUM ");", &m)) {
    if (Status s = Expect(line, m[1], "num"); !s.ok()) {
      return s;
    }
  } else if (Match(t, "VelSet " VILC_ARG ", " VILC_ARG ";", &m)) {
    StatusOr<float> percent = Arg(line, m[1]);
    StatusOr<float> max = Arg(line, m[2]);
    if (!percent.ok() || !max.ok()) {
      return percent.ok() ? max.status() : percent.status();
    }
    if (!(*percent > 0.0F && *percent <= 100.0F)) {
      return Error(line, "the override is outside (0, 100]");
    }
    program_.speed_percent = *percent;
    program_.max_tcp_speed = *max;
    speed_set_ = true;
  } else if (Match(t, "Open \"HOME:\" \\\\File:=(\\w+), (\\w+) \\\\Write;", &m)) {
    const auto name = strings_.find(m[1]);
    if (name == strings_.end()) {
      return Error(line, fmt::format("'{}' is not a string constant", m[1].str()));
    }
    if (Status s = Expect(line, m[2], "iodev"); !s.ok()) {
      return s;
    }
    program_.log_file = name->second;
    log_open_ = true;
  } else if (Match(t, "Write (\\w+), \"([^\"]*)\"( \\\\Num:=(\\w+))?;", &m)) {
    if (!log_open_) {
      return Error(line, "the file is not open");
    }
    RapidStep step = Step(RapidStep::Kind::kWriteLine, line);
    step.text = m[2];
    if (m[3].matched) {
      StatusOr<float> value = Arg(line, m[4]);
      if (!value.ok()) {
        return value.status();
      }
      step.text += fmt::format("{:.6g}", *value);
    }
    steps.push_back(step);
  } else if (Match(t, "IDelete (\\w+);", &m)) {
    if (Status s = Expect(line, m[1], "intnum"); !s.ok()) {
      return s;
    }
  } else {
    return std::nullopt;
  }
  return Status::Ok();
}

// CONNECT and the trigger definitions.
std::optional<Status> Loader::TriggerStatement(const Line& line) {
  std::smatch m;
  const std::string& t = line.text;
  if (Match(t, "CONNECT (\\w+) WITH (\\w+);", &m)) {
    const auto routine = routines_.find(m[2]);
    if (routine == routines_.end() || !routine->second.trap) {
      return Error(line, fmt::format("'{}' is not a TRAP", m[2].str()));
    }
    if (Status s = Expect(line, m[1], "intnum"); !s.ok()) {
      return s;
    }
    connected_[m[1]] = m[2];
    checked_.insert(m[2]);
    for (const Line& body : routine->second.body) {
      if (Status s = Statement(body, /*trap=*/true); !s.ok()) {
        return s;
      }
    }
  } else if (Match(t, "TriggIO (\\w+), (" VILC_NUM ") \\\\DOp:=(\\w+), 1;", &m)) {
    if (Status s = Expect(line, m[1], "triggdata"); !s.ok()) {
      return s;
    }
    if (ParseNum(m[2]) != 0.0F) {
      return Error(line, "the stand-in triggers at the waypoint (distance 0)");
    }
    if (Status s = TriggerOutput(line, m[3]); !s.ok()) {
      return s;
    }
    triggs_[m[1]] = "output";
  } else if (Match(t, "TriggInt (\\w+), (" VILC_NUM "), (\\w+);", &m)) {
    if (Status s = Expect(line, m[1], "triggdata"); !s.ok()) {
      return s;
    }
    if (ParseNum(m[2]) != 0.0F || connected_.count(m[3]) == 0) {
      return Error(line, "expected an interrupt CONNECTed to a TRAP, at distance 0");
    }
    triggs_[m[1]] = m[3];
  } else {
    return std::nullopt;
  }
  return Status::Ok();
}

// The statements of main that move, time and end the run.
std::optional<Status> Loader::MotionStatement(const Line& line) {
  std::smatch m;
  const std::string& t = line.text;
  std::vector<RapidStep>& steps = program_.steps;
  if (Match(t, "MoveAbsJ (\\w+), (v\\d+|vmax), (\\w+), tool0;", &m)) {
    return MoveStatement(line, m, /*approach=*/true);
  } else if (Match(t,
                   "TriggJ CalcRobT\\((\\w+), tool0\\), (v\\d+|vmax), (\\w+) \\\\T2:=(\\w+), "
                   "(\\w+), tool0;",
                   &m)) {
    return MoveStatement(line, m, /*approach=*/false);
  } else if (Match(t, "Clk(Reset|Start|Stop) (\\w+);", &m)) {
    if (Status s = Expect(line, m[2], "clock"); !s.ok()) {
      return s;
    }
    clock_running_ = m[1] == "Start";
    if (m[1] == "Start") {
      steps.push_back(Step(RapidStep::Kind::kClockStart, line));
    }
  } else if (Match(t, "WaitUntil (\\w+) = (\\w+) \\\\MaxTime:=" VILC_ARG ";", &m)) {
    StatusOr<float> max_time = Arg(line, m[3]);
    if (!max_time.ok()) {
      return max_time.status();
    }
    if (nums_.count(m[2]) == 0 || nums_[m[2]] != static_cast<float>(program_.waypoints.size())) {
      return Error(line, "the stand-in waits for every waypoint's log line");
    }
    RapidStep step = Step(RapidStep::Kind::kWaitLogged, line);
    step.max_time = *max_time;
    steps.push_back(step);
  } else if (Match(t, "Close (\\w+);", &m)) {
    if (Status s = Expect(line, m[1], "iodev"); !s.ok()) {
      return s;
    }
    log_open_ = false;
    steps.push_back(Step(RapidStep::Kind::kCloseLog, line));
  } else {
    return std::nullopt;
  }
  return Status::Ok();
}

StatusOr<RapidProgram> Loader::Load(const std::string& text) {
  std::vector<Line> lines;
  int number = 0;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    end = end == std::string::npos ? text.size() : end;
    ++number;
    const std::string line(Trim(std::string_view(text).substr(begin, end - begin)));
    begin = end + 1;
    if (!line.empty() && line[0] != '!') {
      lines.push_back({number, line});
    }
  }
  std::smatch m;
  if (lines.empty() || !Match(lines[0].text, "MODULE (\\w+)", &m)) {
    return ParseError("{} line {}: expected MODULE NAME", file_,
                      lines.empty() ? 1 : lines[0].number);
  }
  program_.module = m[1];
  for (size_t i = 1; i < lines.size(); ++i) {
    if (module_ended_) {
      return Error(lines[i], "text after ENDMODULE");
    }
    Status s = open_routine_ ? RoutineLine(lines[i]) : Declaration(lines[i]);
    if (!s.ok()) {
      return s;
    }
  }
  program_.statements = static_cast<int>(lines.size());
  if (!module_ended_) {
    return ParseError("{} line {}: the module has no ENDMODULE", file_, number);
  }
  const auto main = routines_.find("main");
  if (main == routines_.end() || main->second.trap) {
    return ParseError("{}: no PROC main()", file_);
  }
  checked_.insert("main");
  for (const Line& line : main->second.body) {
    if (Status s = Statement(line, /*trap=*/false); !s.ok()) {
      return s;
    }
  }
  for (const auto& [name, routine] : routines_) {
    if (checked_.count(name) == 0) {
      return Error(routine.head, "the stand-in runs main, the log routine and its TRAP only");
    }
  }
  const auto run = nums_.find("vilc_run");
  if (run == nums_.end()) {
    return ParseError("{}: no CONST num vilc_run (the stand-in runs that run's truth)", file_);
  }
  program_.run = static_cast<int>(run->second);
  return program_;
}

}  // namespace

std::string RapidLogFormat::Format(int waypoint, double time, const JointVector& joints) const {
  std::string line;
  for (const RapidLogTerm& term : terms) {
    switch (term.kind) {
      case RapidLogTerm::Kind::kLiteral:
        line += term.literal;
        break;
      case RapidLogTerm::Kind::kCounter:
        line += fmt::format("{:.{}f}", static_cast<double>(waypoint), term.decimals);
        break;
      case RapidLogTerm::Kind::kClock:
        line += fmt::format("{:.{}f}", static_cast<float>(time), term.decimals);
        break;
      case RapidLogTerm::Kind::kAxis:
        line += fmt::format("{:.{}f}", static_cast<float>(joints[term.axis] / kRadPerDeg),
                            term.decimals);
        break;
    }
  }
  return line;
}

StatusOr<RapidProgram> InterpretRapidModule(const std::string& text, const std::string& file) {
  return Loader(file).Load(text);
}

}  // namespace vilc
