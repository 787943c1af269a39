#pragma once

// YAML as vilc reads it: yaml-cpp keeps every entry of a mapping but looks
// a key up by its first occurrence, so `law: thesis` followed by
// `law: norm-optimal` would silently keep the thesis law. Every YAML file
// vilc reads goes through these, which refuse a repeated key anywhere in
// the document, naming the file, the line and the key's path.

#include <string>
#include <string_view>

#include <yaml-cpp/yaml.h>

#include "vilc/util/status.h"

namespace vilc {

// Parses `text`; `source` names it in errors (a parse error or a repeated
// key). A text over 16 MiB, nested deeper than 64 levels or with a NUL byte
// is refused before yaml-cpp parses it (util/input_limits.h).
StatusOr<YAML::Node> LoadYaml(const std::string& text, const std::string& source);
// Reads and parses the file at `path`; a file over 16 MiB is not read.
StatusOr<YAML::Node> LoadYamlFile(const std::string& path);

// Ok when no mapping in `node` repeats a key; otherwise a ParseError naming
// `source`, the line and the key (as a path from the root: "a.b").
Status CheckNoDuplicateKeys(const YAML::Node& node, const std::string& source);

// The scalar at `root[key]` as text, empty when the key is absent or null; a
// mapping or a list there is a ParseError "SOURCE: 'KEY' must be EXPECTED".
StatusOr<std::string> ReadYamlString(const YAML::Node& root, const char* key,
                                     const std::string& source,
                                     std::string_view expected = "a string");

}  // namespace vilc
