// The run result reader (report/run_result.h): result.json parsed as
// ReadJson does (experiment/run_metrics.h: nlohmann's ordered_json, its
// exceptions an error), then RunResultFromJson. A result that reads must
// write and read back equal.

#include <nlohmann/json.hpp>

#include "fuzz/fuzz_input.h"
#include "vilc/report/run_result.h"
#include "vilc/util/file_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = vilc::fuzz::WriteInput("result.json", data, size);
  vilc::StatusOr<std::string> text = vilc::ReadTextFile(path);
  if (!text.ok()) {
    return 0;
  }
  nlohmann::ordered_json json;
  try {
    json = nlohmann::ordered_json::parse(*text);
  } catch (const nlohmann::json::exception& e) {
    vilc::fuzz::Note(vilc::ParseError("{}: {}", path, e.what()));
    return 0;
  }
  vilc::StatusOr<vilc::report::RunResult> result = vilc::report::RunResultFromJson(json, path);
  vilc::fuzz::Note(result.status());
  if (!result.ok()) {
    return 0;
  }
  vilc::StatusOr<vilc::report::RunResult> back =
      vilc::report::RunResultFromJson(result->ToJson(), "written");
  if (!back.ok()) {
    vilc::fuzz::Fail("a result that read does not read back", back.status().message());
  }
  if (!(*back == *result)) {
    vilc::fuzz::Fail("a result read back differs", result->ToJson().dump());
  }
  return 0;
}
