#include "vilc/robot/joint_table.h"

#include <cmath>

#include <fmt/format.h>

#include <sstream>

#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"
#include "vilc/util/parse.h"

namespace vilc {
namespace {

std::vector<std::string_view> SplitCommas(std::string_view line) {
  std::vector<std::string_view> items;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    items.push_back(Trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) {
      return items;
    }
    start = comma + 1;
  }
}

// "waypoint[,time],q1,...,qn": returns n, or an error; sets *has_time.
StatusOr<int> ParseHeader(std::string_view line, bool* has_time) {
  const std::vector<std::string_view> names = SplitCommas(line);
  if (names.empty() || names[0] != "waypoint") {
    return ParseError("header must start with 'waypoint', got '{}'", line);
  }
  *has_time = names.size() > 1 && names[1] == "time";
  const size_t first = *has_time ? 2 : 1;
  if (names.size() <= first) {
    return ParseError("header names no joint column (q1, q2, ...)");
  }
  for (size_t k = first; k < names.size(); ++k) {
    const std::string expected = fmt::format("q{}", k - first + 1);
    if (names[k] != expected) {
      return ParseError("header column {} is '{}', expected '{}'", k + 1, names[k], expected);
    }
  }
  return static_cast<int>(names.size() - first);
}

}  // namespace

StatusOr<JointTable> ParseJointTable(const std::string& text, int expected_joints) {
  std::istringstream stream(text);
  std::string raw;
  int line_number = 0;
  int joints = -1;
  bool has_time = false;
  JointTable table;
  while (std::getline(stream, raw)) {
    ++line_number;
    const std::string_view line = Trim(raw);
    if (line.empty() || line.front() == '#') {
      continue;
    }
    if (joints < 0) {
      StatusOr<int> n = ParseHeader(line, &has_time);
      if (!n.ok()) {
        return ParseError("line {}: {}", line_number, n.status().message());
      }
      joints = *n;
      if (joints > kMaxJoints || (expected_joints > 0 && joints != expected_joints)) {
        return ParseError("line {}: {} joint columns, expected {}", line_number, joints,
                          expected_joints > 0 ? expected_joints : kMaxJoints);
      }
      continue;
    }
    const std::vector<std::string_view> items = SplitCommas(line);
    const size_t width = static_cast<size_t>(joints) + (has_time ? 2 : 1);
    if (items.size() != width) {
      return ParseError("line {}: {} values, expected {}", line_number, items.size(), width);
    }
    std::vector<double> values;
    for (size_t k = 0; k < items.size(); ++k) {
      StatusOr<double> value = ParseDouble(items[k]);
      if (!value.ok()) {
        return ParseError("line {}: column {}: {}", line_number, k + 1, value.status().message());
      }
      values.push_back(*value);
    }
    if (values[0] != static_cast<double>(table.joints.size())) {
      return ParseError("line {}: waypoint {} out of sequence, expected {}", line_number, values[0],
                        table.joints.size());
    }
    const size_t first = has_time ? 2 : 1;
    if (has_time) {
      // Times from the start of the run: >= 0 and strictly increasing.
      if (values[1] < 0.0 || (!table.times.empty() && values[1] <= table.times.back())) {
        return ParseError("line {}: time {} s is not after the previous waypoint's ({} s)",
                          line_number, values[1], table.times.empty() ? 0.0 : table.times.back());
      }
      table.times.push_back(values[1]);
    }
    for (size_t k = first; k < values.size(); ++k) {
      if (std::abs(values[k]) > kMaxJointMagnitude) {
        return ParseError("line {}: q{} = {} is not a joint position (|q| <= {} rad or m)",
                          line_number, k - first + 1, values[k], kMaxJointMagnitude);
      }
    }
    const JointVector q = Eigen::Map<const Eigen::VectorXd>(values.data() + first, joints);
    table.joints.push_back(q);
  }
  if (joints < 0) {
    return ParseError("no header line 'waypoint,[time,]q1,...'");
  }
  if (table.joints.empty()) {
    return ParseError("no waypoint rows");
  }
  return table;
}

StatusOr<JointTable> ReadJointTable(const std::string& path, int expected_joints) {
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  StatusOr<JointTable> table = ParseJointTable(*text, expected_joints);
  if (!table.ok()) {
    return Status(table.status().code(), fmt::format("{}: {}", path, table.status().message()));
  }
  return table;
}

std::string FormatJointTable(const JointTable& table) {
  const int n = table.joint_count();
  VILC_CHECK(table.times.empty() || table.times.size() == table.joints.size(),
             "{} times for {} rows", table.times.size(), table.joints.size());
  std::string text = table.has_times() ? "waypoint,time" : "waypoint";
  for (int k = 1; k <= n; ++k) {
    text += fmt::format(",q{}", k);
  }
  text += "\n";
  for (size_t i = 0; i < table.joints.size(); ++i) {
    VILC_CHECK(table.joints[i].size() == n, "row {} has {} joints, expected {}", i,
               table.joints[i].size(), n);
    text += fmt::format("{}", i);
    if (table.has_times()) {
      text += fmt::format(",{:.17g}", table.times[i]);
    }
    for (int k = 0; k < n; ++k) {
      text += fmt::format(",{:.17g}", table.joints[i][k]);
    }
    text += "\n";
  }
  return text;
}

Status WriteJointTable(const std::string& path, const JointTable& table) {
  return WriteFileAtomic(path, FormatJointTable(table));
}

}  // namespace vilc
