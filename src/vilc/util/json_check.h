#pragma once

// nlohmann's JSON writes a NaN or an infinity as `null`: a result that is
// not a number would leave a command as `null` with exit code 0. Every JSON
// result vilc prints or writes is checked with this first. Header-only, for
// nlohmann::json and nlohmann::ordered_json alike.

#include <cmath>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "vilc/util/status.h"

namespace vilc {

namespace json_check_detail {

// The path ("a.b[2]") of the first non-finite number in `json`, if any.
template <typename BasicJson>
std::optional<std::string> FirstNonFinite(const BasicJson& json, const std::string& path) {
  if (json.is_number_float()) {
    return std::isfinite(json.template get<double>()) ? std::nullopt
                                                      : std::optional<std::string>(path);
  }
  if (json.is_object()) {
    for (auto it = json.begin(); it != json.end(); ++it) {
      const std::string at = path.empty() ? it.key() : path + "." + it.key();
      if (std::optional<std::string> found = FirstNonFinite(it.value(), at)) {
        return found;
      }
    }
  } else if (json.is_array()) {
    for (size_t i = 0; i < json.size(); ++i) {
      if (std::optional<std::string> found =
              FirstNonFinite(json[i], fmt::format("{}[{}]", path, i))) {
        return found;
      }
    }
  }
  return std::nullopt;
}

}  // namespace json_check_detail

// Ok when every number in `json` is finite; otherwise kFailedPrecondition
// "WHAT: PATH is not a finite number: the result is not usable".
template <typename BasicJson>
Status CheckJsonFinite(const BasicJson& json, const std::string& what) {
  const std::optional<std::string> path = json_check_detail::FirstNonFinite(json, std::string());
  if (!path) {
    return Status::Ok();
  }
  return FailedPrecondition("{}: {} is not a finite number: the result is not usable", what,
                            path->empty() ? "the value" : *path);
}

// json.dump(indent) when every number in `json` is finite; otherwise the
// error of CheckJsonFinite(json, what).
template <typename BasicJson>
StatusOr<std::string> DumpFinite(const BasicJson& json, const std::string& what, int indent = -1) {
  if (Status s = CheckJsonFinite(json, what); !s.ok()) {
    return s;
  }
  return json.dump(indent);
}

}  // namespace vilc
