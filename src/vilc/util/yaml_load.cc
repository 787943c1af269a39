#include "vilc/util/yaml_load.h"

#include <set>

#include "vilc/util/file_io.h"
#include "vilc/util/input_limits.h"

namespace vilc {
namespace {

Status CheckNode(const YAML::Node& node, const std::string& path, const std::string& source) {
  if (node.IsMap()) {
    std::set<std::string> keys;
    for (const auto& entry : node) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "(complex key)";
      std::string here = path;
      if (!here.empty()) {
        here += '.';
      }
      here += key;
      if (!keys.insert(key).second) {
        return ParseError("{}:{}: key '{}' is given twice", source, entry.first.Mark().line + 1,
                          here);
      }
      if (Status s = CheckNode(entry.second, here, source); !s.ok()) {
        return s;
      }
    }
  } else if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i) {
      std::string here = path;
      here += '[';
      here += std::to_string(i);
      here += ']';
      if (Status s = CheckNode(node[i], here, source); !s.ok()) {
        return s;
      }
    }
  }
  return Status::Ok();
}

}  // namespace

Status CheckNoDuplicateKeys(const YAML::Node& node, const std::string& source) {
  return CheckNode(node, "", source);
}

StatusOr<YAML::Node> LoadYaml(const std::string& text, const std::string& source) {
  // Size, nesting and NUL bytes before yaml-cpp sees the text (input_limits.h).
  if (Status s = CheckStructuredText(text, NestedSyntax::kYaml, source); !s.ok()) {
    return s;
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    // e.what() is "yaml-cpp: error at line L, column C: MSG"; the file goes first.
    return ParseError("{}:{}:{}: not valid YAML: {}", source, e.mark.line + 1, e.mark.column + 1,
                      e.msg);
  }
  if (Status s = CheckNoDuplicateKeys(root, source); !s.ok()) {
    return s;
  }
  return root;
}

StatusOr<YAML::Node> LoadYamlFile(const std::string& path) {
  StatusOr<std::string> text = ReadBoundedTextFile(path);
  if (!text.ok()) {
    return text.status();
  }
  return LoadYaml(*text, path);
}

StatusOr<std::string> ReadYamlString(const YAML::Node& root, const char* key,
                                     const std::string& source, std::string_view expected) {
  const YAML::Node node = root[key];
  if (!node || node.IsNull()) {
    return std::string();
  }
  if (!node.IsScalar()) {
    return ParseError("{}: '{}' must be {}", source, key, expected);
  }
  return node.Scalar();
}

}  // namespace vilc
