#include "vilc/util/json_check.h"

#include <gtest/gtest.h>

#include <limits>

#include <nlohmann/json.hpp>

namespace vilc {
namespace {

// nlohmann writes NaN and infinity as null; the check names where they are.
TEST(JsonCheck, NamesThePathOfTheFirstNonFiniteNumber) {
  nlohmann::ordered_json json = {{"run", 3},
                                 {"ate", {{"position_m", 1e-3}, {"rotation_rad", 2e-3}}},
                                 {"joints", {0.1, 0.2, 0.3}}};
  EXPECT_TRUE(CheckJsonFinite(json, "r.json").ok());
  json["joints"][2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(json.dump().find("null") != std::string::npos, true);
  const Status nan = CheckJsonFinite(json, "r.json");
  EXPECT_EQ(nan.code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(nan.message(), "r.json: joints[2] is not a finite number: the result is not usable");
  nlohmann::json plain = {{"a", {{"b", std::numeric_limits<double>::infinity()}}}};
  EXPECT_EQ(CheckJsonFinite(plain, "x").message(),
            "x: a.b is not a finite number: the result is not usable");
  EXPECT_EQ(
      CheckJsonFinite(nlohmann::json(-std::numeric_limits<double>::infinity()), "y").message(),
      "y: the value is not a finite number: the result is not usable");
}

// DumpFinite is dump(indent) of a finite result, the check's error otherwise.
TEST(JsonCheck, DumpFiniteDumpsOnlyFiniteResults) {
  nlohmann::ordered_json json = {{"pairs", 2}, {"ate", {{"position_m", 0.5}}}};
  StatusOr<std::string> line = DumpFinite(json, "the ATE");
  ASSERT_TRUE(line.ok()) << line.status().ToString();
  EXPECT_EQ(*line, R"({"pairs":2,"ate":{"position_m":0.5}})");
  StatusOr<std::string> indented = DumpFinite(json, "the ATE", 2);
  ASSERT_TRUE(indented.ok()) << indented.status().ToString();
  EXPECT_EQ(*indented, "{\n  \"pairs\": 2,\n  \"ate\": {\n    \"position_m\": 0.5\n  }\n}");
  json["ate"]["position_m"] = std::numeric_limits<double>::quiet_NaN();
  const StatusOr<std::string> nan = DumpFinite(json, "the ATE", 2);
  EXPECT_EQ(nan.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(nan.status().message(),
            "the ATE: ate.position_m is not a finite number: the result is not usable");
}

// What vilc forwards from a parsed file is finite already: nlohmann refuses a
// number beyond the double range instead of reading it as an infinity.
TEST(JsonCheck, ParsedJsonHoldsNoInfinity) {
  EXPECT_TRUE(nlohmann::json::parse(R"({"a": 1e999})", nullptr, false).is_discarded());
  EXPECT_TRUE(nlohmann::json::parse(R"({"a": -1e999})", nullptr, false).is_discarded());
  EXPECT_TRUE(nlohmann::json::parse(R"({"a": NaN})", nullptr, false).is_discarded());
}

}  // namespace
}  // namespace vilc
