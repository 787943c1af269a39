#include "vilc/util/status_path.h"

#include <gtest/gtest.h>

namespace vilc {
namespace {

TEST(StatusPath, FirstErrorInOrder) {
  EXPECT_TRUE(FirstError({}).ok());
  EXPECT_TRUE(FirstError({Status::Ok(), Status::Ok()}).ok());
  const Status first = FirstError(
      {Status::Ok(), InvalidArgument("kp must be > 0, got 0"), NotFound("no file 'a.yaml'")});
  EXPECT_EQ(first.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(first.message(), "kp must be > 0, got 0");
}

TEST(StatusPath, WithPathPrefixesErrorsAndKeepsOk) {
  const Status error =
      WithPath(ParseError("max_gain must be in (0, 1], got 1.5"), "laws.adaptive: ");
  EXPECT_EQ(error.code(), StatusCode::kParseError);
  EXPECT_EQ(error.message(), "laws.adaptive: max_gain must be in (0, 1], got 1.5");
  const Status ok = WithPath(Status::Ok(), "laws.adaptive: ");
  EXPECT_TRUE(ok.ok());
  EXPECT_EQ(ok.message(), Status::Ok().message());
}

}  // namespace
}  // namespace vilc
