#include "vilc/drivers/ur_script_interpreter.h"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include <fmt/format.h>

namespace vilc {
// Named so that a unity build's other sources cannot clash with it.
namespace urscript_internal {

constexpr int kJoints = 6;
constexpr int kStandardOutputs = 8;
constexpr int kOutputRegisters = 48;

struct SourceLine {
  int number = 0;
  std::string text;  // without comment, trimmed
};

// ---------------------------------------------------------------- lexer

enum class TokenKind { kName, kNumber, kString, kPunct, kEnd };

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string text;
  double number = 0.0;
  bool integer = false;
};

Status LineError(int line, const std::string& message) {
  return InvalidArgument("line {}: {}", line, message);
}

StatusOr<std::vector<Token>> Lex(const SourceLine& line) {
  std::vector<Token> tokens;
  const std::string& s = line.text;
  size_t i = 0;
  while (i < s.size()) {
    const char c = s[i];
    if (c == ' ' || c == '\t') {
      ++i;
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      size_t j = i;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) {
        ++j;
      }
      tokens.push_back({TokenKind::kName, s.substr(i, j - i)});
      i = j;
    } else if (std::isdigit(static_cast<unsigned char>(c))) {
      size_t j = i;
      while (j < s.size() && (std::isdigit(static_cast<unsigned char>(s[j])) || s[j] == '.')) {
        ++j;
      }
      Token t{TokenKind::kNumber, s.substr(i, j - i)};
      const auto [end, error] = std::from_chars(s.data() + i, s.data() + j, t.number);
      if (error != std::errc() || end != s.data() + j ||
          (j < s.size() && std::isalpha(static_cast<unsigned char>(s[j])))) {
        return LineError(line.number, fmt::format("syntax error: bad number '{}'", s.substr(i)));
      }
      t.integer = t.text.find('.') == std::string::npos;
      tokens.push_back(t);
      i = j;
    } else if (c == '"') {
      const size_t j = s.find('"', i + 1);
      if (j == std::string::npos) {
        return LineError(line.number, "syntax error: unterminated string");
      }
      tokens.push_back({TokenKind::kString, s.substr(i + 1, j - i - 1)});
      i = j + 1;
    } else if (std::string_view("()[],=+-:").find(c) != std::string_view::npos) {
      tokens.push_back({TokenKind::kPunct, std::string(1, c)});
      ++i;
    } else {
      return LineError(line.number, fmt::format("syntax error: unexpected '{}'", c));
    }
  }
  tokens.push_back({TokenKind::kEnd, ""});
  return tokens;
}

// ---------------------------------------------------------------- values

enum class ValueKind { kNumber, kBool, kString, kList, kThread };

struct Value {
  ValueKind kind = ValueKind::kNumber;
  double number = 0.0;
  bool integer = false;
  bool boolean = false;
  std::string text;
  std::vector<double> list;
};

const char* KindName(ValueKind kind) {
  switch (kind) {
    case ValueKind::kNumber:
      return "number";
    case ValueKind::kBool:
      return "bool";
    case ValueKind::kString:
      return "string";
    case ValueKind::kList:
      return "list";
    case ValueKind::kThread:
      return "thread";
  }
  return "value";
}

std::string ToText(const Value& v) {
  switch (v.kind) {
    case ValueKind::kNumber:
      return v.integer ? fmt::format("{}", static_cast<int64_t>(v.number))
                       : fmt::format("{}", v.number);
    case ValueKind::kBool:
      return v.boolean ? "True" : "False";
    case ValueKind::kString:
      return v.text;
    case ValueKind::kList:
      return fmt::format("[{}]", fmt::join(v.list, ", "));
    case ValueKind::kThread:
      return "thread " + v.text;
  }
  return "";
}

// ---------------------------------------------------------------- interpreter

struct Argument {
  std::string keyword;  // empty for a positional one
  Value value;
};

// One thread of execution and its open pulses: a pulse lasts the sleeps
// of the thread that switched it on, until it switches it off.
struct Context {
  bool in_thread = false;
  std::map<int, size_t> open;  // output -> pulse index
};

class Interpreter {
 public:
  StatusOr<UrScriptProgram> Run(const std::vector<SourceLine>& lines);

 private:
  Status Structure(const std::vector<SourceLine>& lines, std::vector<SourceLine>* body);
  Status Block(const std::vector<SourceLine>& body, Context* context);
  Status Statement(const SourceLine& line, Context* context);
  Status Assign(const std::string& name, Context* context);
  Status Call(const std::string& function, Context* context);
  StatusOr<std::vector<Argument>> Arguments();
  StatusOr<Value> Expression();
  StatusOr<Value> Term();
  StatusOr<Value> List();
  Status Expect(const std::string& punct);
  Status Error(const std::string& message) const { return LineError(line_, message); }

  Status MoveJ(const std::vector<Argument>& args);
  Status SetOutput(const std::vector<Argument>& args, Context* context);
  Status Sleep(const std::vector<Argument>& args, Context* context);
  Status WriteRegister(const std::vector<Argument>& args);
  Status TextMsg(const std::vector<Argument>& args);
  Status CloseContext(const Context& context, const std::string& where);

  const Token& Peek() const { return tokens_[pos_]; }
  const Token& Next() { return tokens_[pos_ < tokens_.size() - 1 ? pos_++ : pos_]; }
  bool IsPunct(const std::string& p) const {
    return Peek().kind == TokenKind::kPunct && Peek().text == p;
  }

  UrScriptProgram program_;
  std::map<std::string, Value> variables_;
  std::map<std::string, std::vector<SourceLine>> threads_;
  std::array<bool, kStandardOutputs> outputs_{};
  std::vector<Token> tokens_;
  size_t pos_ = 0;
  int line_ = 0;
};

Status Interpreter::Expect(const std::string& punct) {
  if (!IsPunct(punct)) {
    return Error(fmt::format("syntax error: expected '{}' before '{}'", punct, Peek().text));
  }
  Next();
  return Status::Ok();
}

StatusOr<Value> Interpreter::List() {
  Value list;
  list.kind = ValueKind::kList;
  Next();  // '['
  while (!IsPunct("]")) {
    StatusOr<Value> item = Expression();
    if (!item.ok()) {
      return item;
    }
    if (item->kind != ValueKind::kNumber) {
      return Error(fmt::format("type error: a list of numbers holds a {}", KindName(item->kind)));
    }
    list.list.push_back(item->number);
    if (!IsPunct("]")) {
      if (Status s = Expect(","); !s.ok()) {
        return s;
      }
    }
  }
  Next();  // ']'
  return list;
}

StatusOr<Value> Interpreter::Term() {
  const Token t = Next();
  Value v;
  if (t.kind == TokenKind::kNumber) {
    v.number = t.number;
    v.integer = t.integer;
    return v;
  }
  if (t.kind == TokenKind::kPunct && t.text == "-") {
    StatusOr<Value> inner = Term();
    if (inner.ok() && inner->kind != ValueKind::kNumber) {
      return Error("type error: '-' before a non-number");
    }
    if (inner.ok()) {
      inner->number = -inner->number;
    }
    return inner;
  }
  if (t.kind == TokenKind::kPunct && t.text == "[") {
    --pos_;
    return List();
  }
  if (t.kind == TokenKind::kString) {
    v.kind = ValueKind::kString;
    v.text = t.text;
    return v;
  }
  if (t.kind == TokenKind::kName && (t.text == "True" || t.text == "False")) {
    v.kind = ValueKind::kBool;
    v.boolean = t.text == "True";
    return v;
  }
  if (t.kind == TokenKind::kName) {
    const auto found = variables_.find(t.text);
    if (found == variables_.end()) {
      return Error(fmt::format("name '{}' is not defined", t.text));
    }
    return found->second;
  }
  return Error(fmt::format("syntax error: unexpected '{}'", t.text));
}

StatusOr<Value> Interpreter::Expression() {
  StatusOr<Value> left = Term();
  while (left.ok() && (IsPunct("+") || IsPunct("-"))) {
    const bool plus = Next().text == "+";
    StatusOr<Value> right = Term();
    if (!right.ok()) {
      return right;
    }
    if (left->kind != ValueKind::kNumber || right->kind != ValueKind::kNumber) {
      return Error(fmt::format("type error: {} {} {}", KindName(left->kind), plus ? "+" : "-",
                               KindName(right->kind)));
    }
    left->number = plus ? left->number + right->number : left->number - right->number;
    left->integer = left->integer && right->integer;
  }
  return left;
}

StatusOr<std::vector<Argument>> Interpreter::Arguments() {
  std::vector<Argument> args;
  if (Status s = Expect("("); !s.ok()) {
    return s;
  }
  while (!IsPunct(")")) {
    Argument arg;
    if (Peek().kind == TokenKind::kName && tokens_[pos_ + 1].kind == TokenKind::kPunct &&
        tokens_[pos_ + 1].text == "=") {
      arg.keyword = Next().text;
      Next();
    }
    StatusOr<Value> value = Expression();
    if (!value.ok()) {
      return value.status();
    }
    arg.value = std::move(value).value();
    args.push_back(std::move(arg));
    if (!IsPunct(")")) {
      if (Status s = Expect(","); !s.ok()) {
        return s;
      }
    }
  }
  Next();  // ')'
  if (Peek().kind != TokenKind::kEnd) {
    return Error(fmt::format("syntax error: '{}' after the call", Peek().text));
  }
  return args;
}

Status Interpreter::MoveJ(const std::vector<Argument>& args) {
  if (args.empty() || !args[0].keyword.empty() || args[0].value.kind != ValueKind::kList ||
      args[0].value.list.size() != kJoints) {
    return Error("movej: the first argument must be a list of 6 joint positions (rad)");
  }
  UrScriptMove move;
  move.line = line_;
  move.q = Eigen::Map<const Eigen::VectorXd>(args[0].value.list.data(), kJoints);
  std::map<std::string, double> named;
  for (size_t i = 1; i < args.size(); ++i) {
    const std::string& k = args[i].keyword;
    if ((k != "a" && k != "v" && k != "r") || named.count(k) != 0 ||
        args[i].value.kind != ValueKind::kNumber) {
      return Error(fmt::format("movej: unsupported argument '{}' (the stand-in reads a=, v=, r=)",
                               k.empty() ? ToText(args[i].value) : k));
    }
    named[k] = args[i].value.number;
  }
  if (named.size() != 3) {
    return Error("movej: a=, v= and r= must all be given");
  }
  move.a = named["a"];
  move.v = named["v"];
  move.r = named["r"];
  if (!move.q.allFinite() || !(move.a > 0.0) || !(move.v > 0.0) || !(move.r >= 0.0)) {
    return Error(fmt::format("movej: invalid target or a={}, v={}, r={}", move.a, move.v, move.r));
  }
  program_.moves.push_back(move);
  return Status::Ok();
}

Status Interpreter::SetOutput(const std::vector<Argument>& args, Context* context) {
  if (args.size() != 2 || args[0].value.kind != ValueKind::kNumber || !args[0].value.integer ||
      args[1].value.kind != ValueKind::kBool || !args[0].keyword.empty() ||
      !args[1].keyword.empty()) {
    return Error("set_standard_digital_out(n, True|False) takes an output number and a bool");
  }
  const int n = static_cast<int>(args[0].value.number);
  if (n < 0 || n >= kStandardOutputs) {
    return Error(fmt::format("set_standard_digital_out: no standard digital output {}", n));
  }
  const bool on = args[1].value.boolean;
  if (on && !outputs_[static_cast<size_t>(n)]) {
    program_.pulses.push_back(
        {n, static_cast<int>(program_.moves.size()) - 1, 0.0, context->in_thread, line_});
    context->open[n] = program_.pulses.size() - 1;
  } else if (!on && outputs_[static_cast<size_t>(n)]) {
    const auto open = context->open.find(n);
    if (open == context->open.end()) {
      return Error(
          fmt::format("output {} is switched off by another thread than switched it on", n));
    }
    context->open.erase(open);
  }
  outputs_[static_cast<size_t>(n)] = on;
  return Status::Ok();
}

Status Interpreter::Sleep(const std::vector<Argument>& args, Context* context) {
  if (args.size() != 1 || args[0].value.kind != ValueKind::kNumber ||
      !(args[0].value.number > 0.0)) {
    return Error("sleep(t) takes a time > 0 (s)");
  }
  for (const auto& [output, pulse] : context->open) {
    program_.pulses[pulse].length_s += args[0].value.number;
  }
  return Status::Ok();
}

Status Interpreter::WriteRegister(const std::vector<Argument>& args) {
  if (args.size() != 2 || args[0].value.kind != ValueKind::kNumber || !args[0].value.integer ||
      args[1].value.kind != ValueKind::kNumber || !args[1].value.integer) {
    return Error("write_output_integer_register(n, value) takes two integers");
  }
  const double reg = args[0].value.number;
  const double value = args[1].value.number;
  if (reg < 0 || reg >= kOutputRegisters || std::abs(value) > std::numeric_limits<int32_t>::max()) {
    return Error(fmt::format("write_output_integer_register: register {} or value {} out of range",
                             reg, value));
  }
  program_.register_writes.push_back({static_cast<int>(reg), static_cast<int64_t>(value),
                                      static_cast<int>(program_.moves.size()) - 1});
  return Status::Ok();
}

Status Interpreter::TextMsg(const std::vector<Argument>& args) {
  if (args.empty()) {
    return Error("textmsg takes at least one argument");
  }
  std::string text;
  for (const Argument& arg : args) {
    text += ToText(arg.value);
  }
  program_.messages.push_back(text);
  return Status::Ok();
}

Status Interpreter::Call(const std::string& function, Context* context) {
  StatusOr<std::vector<Argument>> args = Arguments();
  if (!args.ok()) {
    return args.status();
  }
  if (function == "movej") {
    return MoveJ(*args);
  }
  if (function == "set_standard_digital_out") {
    return SetOutput(*args, context);
  }
  if (function == "sleep") {
    return Sleep(*args, context);
  }
  if (function == "write_output_integer_register") {
    return WriteRegister(*args);
  }
  if (function == "textmsg") {
    return TextMsg(*args);
  }
  return Error(
      fmt::format("unknown function '{}' (not in the stand-in's URScript subset)", function));
}

Status Interpreter::CloseContext(const Context& context, const std::string& where) {
  if (!context.open.empty()) {
    return Error(fmt::format("{} ends with output {} on", where, context.open.begin()->first));
  }
  return Status::Ok();
}

Status Interpreter::Assign(const std::string& name, Context* context) {
  if (Peek().kind == TokenKind::kName && Peek().text == "run") {
    Next();
    const std::string thread = Next().text;
    const auto body = threads_.find(thread);
    if (body == threads_.end()) {
      return Error(fmt::format("run: no thread '{}'", thread));
    }
    StatusOr<std::vector<Argument>> args = Arguments();
    if (!args.ok()) {
      return args.status();
    }
    // The thread runs at once in its own context: its sleeps time its own
    // pulses, not the main program's.
    const int caller_line = line_;
    Context own;
    own.in_thread = true;
    if (Status s = Block(body->second, &own); !s.ok()) {
      return s;
    }
    line_ = caller_line;
    if (Status s = CloseContext(own, "thread " + thread); !s.ok()) {
      return s;
    }
    program_.threads.push_back(thread);
    Value handle;
    handle.kind = ValueKind::kThread;
    handle.text = thread;
    variables_[name] = handle;
    return Status::Ok();
  }
  StatusOr<Value> value = Expression();
  if (!value.ok()) {
    return value.status();
  }
  if (Peek().kind != TokenKind::kEnd) {
    return Error(fmt::format("syntax error: '{}' after the expression", Peek().text));
  }
  if (name == "vilc_run") {
    if (value->kind != ValueKind::kNumber || !value->integer || value->number < 0) {
      return Error("vilc_run must be an integer >= 0");
    }
    program_.has_run = true;
    program_.run = static_cast<int>(value->number);
  }
  (void)context;
  variables_[name] = std::move(value).value();
  return Status::Ok();
}

Status Interpreter::Statement(const SourceLine& line, Context* context) {
  line_ = line.number;
  StatusOr<std::vector<Token>> tokens = Lex(line);
  if (!tokens.ok()) {
    return tokens.status();
  }
  tokens_ = std::move(tokens).value();
  pos_ = 0;
  const Token first = Next();
  if (first.kind != TokenKind::kName) {
    return Error(fmt::format("syntax error: unexpected '{}'", first.text));
  }
  if (first.text == "join") {
    const Token handle = Next();
    const auto found = variables_.find(handle.text);
    if (found == variables_.end() || found->second.kind != ValueKind::kThread ||
        Peek().kind != TokenKind::kEnd) {
      return Error(fmt::format("join: '{}' is not a thread", handle.text));
    }
    return Status::Ok();
  }
  if (IsPunct("=")) {
    Next();
    return Assign(first.text, context);
  }
  if (IsPunct("(")) {
    return Call(first.text, context);
  }
  return Error(
      fmt::format("unknown statement '{}' (not in the stand-in's URScript subset)", line.text));
}

Status Interpreter::Block(const std::vector<SourceLine>& body, Context* context) {
  for (const SourceLine& line : body) {
    if (Status s = Statement(line, context); !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

// Splits the program into its thread definitions and the main body.
Status Interpreter::Structure(const std::vector<SourceLine>& lines, std::vector<SourceLine>* body) {
  if (lines.empty()) {
    return LineError(1, "syntax error: empty program");
  }
  const std::string& head = lines[0].text;
  if (head.rfind("def ", 0) != 0 || head.size() < 8 || head.substr(head.size() - 3) != "():") {
    return LineError(lines[0].number, "syntax error: a program starts with 'def NAME():'");
  }
  program_.name = head.substr(4, head.size() - 7);
  for (size_t i = 1; i < lines.size(); ++i) {
    const SourceLine& line = lines[i];
    if (line.text == "end") {
      if (i + 1 != lines.size()) {
        return LineError(lines[i + 1].number, "syntax error: text after the program's 'end'");
      }
      return Status::Ok();
    }
    if (line.text.rfind("thread ", 0) == 0 && line.text.size() > 10 &&
        line.text.substr(line.text.size() - 3) == "():") {
      const std::string name = line.text.substr(7, line.text.size() - 10);
      std::vector<SourceLine>& thread = threads_[name];
      for (++i; i < lines.size() && lines[i].text != "end"; ++i) {
        thread.push_back(lines[i]);
      }
      continue;
    }
    body->push_back(line);
  }
  return LineError(lines.back().number, "syntax error: 'def' without 'end'");
}

StatusOr<UrScriptProgram> Interpreter::Run(const std::vector<SourceLine>& lines) {
  std::vector<SourceLine> body;
  if (Status s = Structure(lines, &body); !s.ok()) {
    return s;
  }
  Context main;
  if (Status s = Block(body, &main); !s.ok()) {
    return s;
  }
  if (Status s = CloseContext(main, "the program"); !s.ok()) {
    return s;
  }
  return program_;
}

std::vector<SourceLine> SourceLines(const std::string& text) {
  std::vector<SourceLine> lines;
  int number = 0;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      end = text.size();
    }
    std::string line = text.substr(start, end - start);
    ++number;
    // A '#' outside a string starts a comment.
    bool quoted = false;
    for (size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '"') {
        quoted = !quoted;
      } else if (line[i] == '#' && !quoted) {
        line.resize(i);
        break;
      }
    }
    const size_t first = line.find_first_not_of(" \t\r");
    if (first != std::string::npos) {
      const size_t last = line.find_last_not_of(" \t\r");
      lines.push_back({number, line.substr(first, last - first + 1)});
    }
    start = end + 1;
  }
  return lines;
}

}  // namespace urscript_internal

StatusOr<UrScriptProgram> InterpretUrScript(const std::string& text) {
  urscript_internal::Interpreter interpreter;
  return interpreter.Run(urscript_internal::SourceLines(text));
}

}  // namespace vilc
