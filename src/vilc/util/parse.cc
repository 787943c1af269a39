#include "vilc/util/parse.h"

#include <charconv>
#include <cmath>

namespace vilc {

std::string_view Trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) {
    return {};
  }
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

StatusOr<double> ParseDouble(std::string_view text) {
  text = Trim(text);
  if (text.empty()) {
    return InvalidArgument("empty number");
  }
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (*begin == '+') {
    ++begin;
  }
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end) {
    return InvalidArgument("'{}' is not a number", text);
  }
  if (!std::isfinite(value)) {
    return InvalidArgument("'{}' is not a finite number", text);
  }
  return value;
}

StatusOr<std::vector<double>> ParseDoubleList(std::string_view text, int expected_count) {
  std::vector<double> values;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string_view item = text.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    StatusOr<double> value = ParseDouble(item);
    if (!value.ok()) {
      return InvalidArgument("item {} of '{}': {}", values.size() + 1, text,
                             value.status().message());
    }
    values.push_back(*value);
    if (comma == std::string_view::npos) {
      break;
    }
    start = comma + 1;
  }
  if (expected_count >= 0 && static_cast<int>(values.size()) != expected_count) {
    return InvalidArgument("'{}' has {} values, expected {}", text, values.size(), expected_count);
  }
  return values;
}

std::vector<std::string_view> SplitWhitespace(std::string_view text) {
  std::vector<std::string_view> tokens;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t first = text.find_first_not_of(" \t\r\n", pos);
    if (first == std::string_view::npos) {
      break;
    }
    const size_t last = text.find_first_of(" \t\r\n", first);
    tokens.push_back(text.substr(first, last == std::string_view::npos ? last : last - first));
    pos = last == std::string_view::npos ? text.size() : last;
  }
  return tokens;
}

}  // namespace vilc
