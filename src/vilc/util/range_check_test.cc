#include "vilc/util/range_check.h"

#include <gtest/gtest.h>

#include <limits>

namespace vilc {
namespace {

TEST(RangeCheck, BoundsOpenOrClosedAndNoNaN) {
  const ValueRange step = PositiveRange(1.0, "rad per run");
  EXPECT_EQ(step.ToString(), "(0, 1] rad per run");
  EXPECT_TRUE(step.Contains(1.0));
  EXPECT_TRUE(step.Contains(1e-300));
  EXPECT_FALSE(step.Contains(0.0));
  EXPECT_FALSE(step.Contains(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(step.Contains(std::numeric_limits<double>::infinity()));
  EXPECT_EQ(CheckRange("safety.max_step", 1e300, step).message(),
            "safety.max_step must be in (0, 1] rad per run, got 1e+300");
  EXPECT_EQ(CheckRange("stop.max_runs", 2147483647, ClosedRange(1, 10000)).message(),
            "stop.max_runs must be in [1, 10000], got 2147483647");
  EXPECT_TRUE(CheckRange("x", 0.0, ClosedRange(0.0, 2.0)).ok());
  const ValueRange open{0.0, 1.0, true, true, ""};
  EXPECT_EQ(open.ToString(), "(0, 1)");
  EXPECT_FALSE(open.Contains(1.0));
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(PositiveRange(inf).Contains(inf));
  EXPECT_EQ(PositiveRange(inf).ToString(), "(0, inf]");
}

}  // namespace
}  // namespace vilc
