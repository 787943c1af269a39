#pragma once

// Test helper: the deeply nested texts that overflowed the stack of TinyXML
// and OpenCV's FileStorage before util/input_limits.h refused them.

#include <string>

namespace vilc::testing {

// `text` repeated `times` times.
inline std::string Repeat(const std::string& text, int times) {
  std::string out;
  out.reserve(text.size() * static_cast<size_t>(times));
  for (int i = 0; i < times; ++i) {
    out += text;
  }
  return out;
}

// `depth` nested XML elements <a>...</a>.
inline std::string NestedXmlElements(int depth) {
  return Repeat("<a>", depth) + Repeat("</a>", depth);
}

// `depth` nested YAML flow sequences [[...]].
inline std::string NestedYamlLists(int depth) { return Repeat("[", depth) + Repeat("]", depth); }

}  // namespace vilc::testing
