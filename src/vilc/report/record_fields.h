#pragma once

// Reading the records' JSON (trial_record.h, demo_summary.h) field by field:
// each accessor checks presence, type and (for numbers) finiteness and
// throws a FieldError naming the field by its path
// ("trials[0].runs[3].ate_true.position_m: missing"); ParseRecord turns it
// into a Status that also names the file. Internal to vilc_report.

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "vilc/report/run_result.h"
#include "vilc/report/summary.h"
#include "vilc/util/status.h"

namespace vilc::report::fields {

using Json = nlohmann::ordered_json;

class FieldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "path.key", or "key" at the top level.
std::string Join(const std::string& path, const std::string& key);
// "path[index]".
std::string At(const std::string& path, size_t index);

// `object` must be a JSON object (`path` names it).
const Json& Object(const Json& value, const std::string& path);
const Json& Field(const Json& object, const std::string& path, const std::string& key);
// Present and not null.
bool Has(const Json& object, const std::string& key);
const Json& Array(const Json& object, const std::string& path, const std::string& key);
double Number(const Json& object, const std::string& path, const std::string& key);
// A number, or null (nullopt).
std::optional<double> NullableNumber(const Json& object, const std::string& path,
                                     const std::string& key);
int Integer(const Json& object, const std::string& path, const std::string& key);
std::optional<int> NullableInteger(const Json& object, const std::string& path,
                                   const std::string& key);
bool Bool(const Json& object, const std::string& path, const std::string& key);
std::string String(const Json& object, const std::string& path, const std::string& key);
// The schema field must be `schema`.
void Schema(const Json& object, const std::string& schema);

AtePair ReadAtePair(const Json& object, const std::string& path, const std::string& key);
MeanStd ReadMeanStd(const Json& object, const std::string& path, const std::string& key);
// position_m, rotation_rad, position_std_m, rotation_std_rad of `value`.
AteStats ReadAteStatsAt(const Json& value, const std::string& path);
ConvergedRun ReadConvergedRun(const Json& object, const std::string& path, const std::string& key);

Json AtePairToJson(const AtePair& ate);
Json MeanStdToJson(const MeanStd& value);
// The order of the final ATE: position_m, rotation_rad, position_std_m, rotation_std_rad.
Json FinalAteToJson(const AteStats& ate);
// The order of the static baseline and the dynamic ATE: position_m,
// position_std_m, rotation_rad, rotation_std_rad.
Json SpreadAteToJson(const AteStats& ate);
Json ConvergedRunToJson(const ConvergedRun& converged);
Json OptionalToJson(const std::optional<double>& value);

// `read` run inside a boundary that turns a FieldError or a JSON exception
// into a ParseError "SOURCE: PATH: what is wrong".
template <typename Read>
auto ParseRecord(const std::string& source, Read read) -> StatusOr<decltype(read())> {
  try {
    return read();
  } catch (const FieldError& e) {
    return ParseError("{}: {}", source, e.what());
  } catch (const nlohmann::json::exception& e) {
    return ParseError("{}: {}", source, e.what());
  }
}

}  // namespace vilc::report::fields
