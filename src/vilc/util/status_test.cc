#include "vilc/util/status.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace vilc {
namespace {

using ::testing::HasSubstr;

TEST(Status, OkAndErrorText) {
  EXPECT_TRUE(Status::Ok().ok());
  EXPECT_EQ(Status::Ok().ToString(), "ok");
  const Status error = InvalidArgument("joint {} is {}", 3, "NaN");
  EXPECT_FALSE(error.ok());
  EXPECT_EQ(error.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(error.ToString(), "invalid argument: joint 3 is NaN");
}

TEST(StatusOr, HoldsValueOrStatus) {
  StatusOr<int> value = 7;
  ASSERT_TRUE(value.ok());
  EXPECT_EQ(*value, 7);
  StatusOr<int> missing = NotFound("no link '{}'", "tool0");
  EXPECT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().message(), "no link 'tool0'");
  EXPECT_THROW((void)missing.value(), std::logic_error);
}

TEST(StatusOr, RejectsOkStatusWithoutValue) {
  EXPECT_THROW(StatusOr<int>{Status::Ok()}, std::logic_error);
}

TEST(Check, ThrowsWithExpressionAndMessage) {
  try {
    VILC_CHECK(1 + 1 == 3, "arithmetic is {}", "broken");
    FAIL() << "VILC_CHECK did not throw";
  } catch (const ContractViolation& e) {
    EXPECT_THAT(e.what(), HasSubstr("1 + 1 == 3"));
    EXPECT_THAT(e.what(), HasSubstr("arithmetic is broken"));
  }
}

}  // namespace
}  // namespace vilc
