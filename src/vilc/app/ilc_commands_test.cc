#include "vilc/app/ilc_commands.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "vilc/app/cli_testing.h"

namespace vilc {
namespace {

TEST(IlcStudy, CommandPrintsJson) {
  const auto run = testing::Vilc({"bench", "ilc", "--runs", "3", "--laws", "thesis,adaptive"});
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  ASSERT_EQ(j["laws"].size(), 2u);
  EXPECT_EQ(j["laws"][0]["law"], "thesis");
  EXPECT_EQ(j["laws"][1]["ate_position_m"].size(), 3u);
  const auto bad = testing::Vilc({"bench", "ilc", "--laws", "p-type"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown learning law 'p-type'"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace vilc
