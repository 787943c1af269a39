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

}  // namespace
}  // namespace vilc
