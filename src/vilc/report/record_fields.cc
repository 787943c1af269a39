#include "vilc/report/record_fields.h"

#include <cmath>
#include <limits>

namespace vilc::report::fields {

std::string Join(const std::string& path, const std::string& key) {
  return path.empty() ? key : fmt::format("{}.{}", path, key);
}

std::string At(const std::string& path, size_t index) { return fmt::format("{}[{}]", path, index); }

const Json& Object(const Json& value, const std::string& path) {
  if (!value.is_object()) {
    throw FieldError(fmt::format("{}: expected an object, got {}", path.empty() ? "record" : path,
                                 value.type_name()));
  }
  return value;
}

const Json& Field(const Json& object, const std::string& path, const std::string& key) {
  Object(object, path);
  const auto it = object.find(key);
  if (it == object.end()) {
    throw FieldError(fmt::format("{}: missing", Join(path, key)));
  }
  return *it;
}

bool Has(const Json& object, const std::string& key) {
  return object.contains(key) && !object.at(key).is_null();
}

const Json& Array(const Json& object, const std::string& path, const std::string& key) {
  const Json& value = Field(object, path, key);
  if (!value.is_array()) {
    throw FieldError(
        fmt::format("{}: expected an array, got {}", Join(path, key), value.type_name()));
  }
  return value;
}

double Number(const Json& object, const std::string& path, const std::string& key) {
  const Json& value = Field(object, path, key);
  if (!value.is_number()) {
    throw FieldError(
        fmt::format("{}: expected a number, got {}", Join(path, key), value.type_name()));
  }
  const double number = value.get<double>();
  if (!std::isfinite(number)) {
    throw FieldError(fmt::format("{}: not a finite number", Join(path, key)));
  }
  return number;
}

std::optional<double> NullableNumber(const Json& object, const std::string& path,
                                     const std::string& key) {
  if (Field(object, path, key).is_null()) {
    return std::nullopt;
  }
  return Number(object, path, key);
}

int Integer(const Json& object, const std::string& path, const std::string& key) {
  const Json& value = Field(object, path, key);
  // An integer beyond int would be cut to another value by get<int>().
  if (!value.is_number_integer() || !(value.get<double>() >= std::numeric_limits<int>::min() &&
                                      value.get<double>() <= std::numeric_limits<int>::max())) {
    throw FieldError(fmt::format("{}: expected an integer, got {}", Join(path, key), value.dump()));
  }
  return value.get<int>();
}

std::optional<int> NullableInteger(const Json& object, const std::string& path,
                                   const std::string& key) {
  if (Field(object, path, key).is_null()) {
    return std::nullopt;
  }
  return Integer(object, path, key);
}

bool Bool(const Json& object, const std::string& path, const std::string& key) {
  const Json& value = Field(object, path, key);
  if (!value.is_boolean()) {
    throw FieldError(
        fmt::format("{}: expected a boolean, got {}", Join(path, key), value.type_name()));
  }
  return value.get<bool>();
}

std::string String(const Json& object, const std::string& path, const std::string& key) {
  const Json& value = Field(object, path, key);
  if (!value.is_string()) {
    throw FieldError(
        fmt::format("{}: expected a string, got {}", Join(path, key), value.type_name()));
  }
  return value.get<std::string>();
}

void Schema(const Json& object, const std::string& schema) {
  const std::string found = String(object, "", "schema");
  if (found != schema) {
    throw FieldError(fmt::format("schema: expected \"{}\", got \"{}\"", schema, found));
  }
}

AtePair ReadAtePair(const Json& object, const std::string& path, const std::string& key) {
  const std::string at = Join(path, key);
  const Json& value = Object(Field(object, path, key), at);
  return {Number(value, at, "position_m"), Number(value, at, "rotation_rad")};
}

MeanStd ReadMeanStd(const Json& object, const std::string& path, const std::string& key) {
  const std::string at = Join(path, key);
  const Json& value = Object(Field(object, path, key), at);
  return {Number(value, at, "mean"), Number(value, at, "std")};
}

AteStats ReadAteStatsAt(const Json& value, const std::string& path) {
  return {Number(value, path, "position_m"), Number(value, path, "rotation_rad"),
          Number(value, path, "position_std_m"), Number(value, path, "rotation_std_rad")};
}

ConvergedRun ReadConvergedRun(const Json& object, const std::string& path, const std::string& key) {
  const std::string at = Join(path, key);
  const Json& value = Object(Field(object, path, key), at);
  return {NullableInteger(value, at, "position"), NullableInteger(value, at, "rotation")};
}

Json AtePairToJson(const AtePair& ate) {
  return {{"position_m", ate.position_m}, {"rotation_rad", ate.rotation_rad}};
}

Json MeanStdToJson(const MeanStd& value) { return {{"mean", value.mean}, {"std", value.std}}; }

Json FinalAteToJson(const AteStats& ate) {
  return {{"position_m", ate.position_m},
          {"rotation_rad", ate.rotation_rad},
          {"position_std_m", ate.position_std_m},
          {"rotation_std_rad", ate.rotation_std_rad}};
}

Json SpreadAteToJson(const AteStats& ate) {
  return {{"position_m", ate.position_m},
          {"position_std_m", ate.position_std_m},
          {"rotation_rad", ate.rotation_rad},
          {"rotation_std_rad", ate.rotation_std_rad}};
}

Json ConvergedRunToJson(const ConvergedRun& converged) {
  const auto run = [](const std::optional<int>& r) { return r ? Json(*r) : Json(nullptr); };
  return {{"position", run(converged.position)}, {"rotation", run(converged.rotation)}};
}

Json OptionalToJson(const std::optional<double>& value) {
  return value ? Json(*value) : Json(nullptr);
}

}  // namespace vilc::report::fields
