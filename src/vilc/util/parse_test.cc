#include "vilc/util/parse.h"

#include <gtest/gtest.h>

namespace vilc {
namespace {

TEST(ParseDouble, AcceptsFiniteNumbers) {
  EXPECT_DOUBLE_EQ(*ParseDouble("1.5"), 1.5);
  EXPECT_DOUBLE_EQ(*ParseDouble(" -2e-3 "), -2e-3);
  EXPECT_DOUBLE_EQ(*ParseDouble("+4"), 4.0);
}

TEST(ParseDouble, RejectsGarbageNanAndInf) {
  EXPECT_FALSE(ParseDouble("").ok());
  EXPECT_FALSE(ParseDouble("1.5x").ok());
  EXPECT_FALSE(ParseDouble("nan").ok());
  EXPECT_FALSE(ParseDouble("inf").ok());
  EXPECT_FALSE(ParseDouble("1e999").ok());
}

TEST(ParseDoubleList, ParsesAndChecksCount) {
  StatusOr<std::vector<double>> values = ParseDoubleList("0.1, 0.2,0.3");
  ASSERT_TRUE(values.ok());
  EXPECT_EQ(values->size(), 3u);
  EXPECT_DOUBLE_EQ((*values)[2], 0.3);
  const auto wrong = ParseDoubleList("1,2", 6);
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.status().message(), "'1,2' has 2 values, expected 6");
  const auto bad = ParseDoubleList("1,,2");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("item 2"), std::string::npos);
}

TEST(SplitWhitespace, SplitsRuns) {
  const auto tokens = SplitWhitespace("  a \t bb\nccc ");
  ASSERT_EQ(tokens.size(), 3u);
  EXPECT_EQ(tokens[1], "bb");
}

}  // namespace
}  // namespace vilc
