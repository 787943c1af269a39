#pragma once

// Test helper for the Validate() of options structs: each case spoils one
// field of valid options and gives the whole message Validate() must return.

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "vilc/util/status.h"

namespace vilc::testing {

template <typename Options>
using SpoiledOptions = std::vector<std::pair<std::function<void(Options&)>, std::string>>;

// `valid` (by default the default options) must validate; every case must
// fail with kInvalidArgument and exactly its message.
template <typename Options>
void ExpectValidateMessages(const SpoiledOptions<Options>& cases, const Options& valid = {}) {
  const Status ok = valid.Validate();
  EXPECT_TRUE(ok.ok()) << ok.message();
  for (const auto& [spoil, message] : cases) {
    Options options = valid;
    spoil(options);
    const Status status = options.Validate();
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << message;
    EXPECT_EQ(status.message(), message);
  }
}

}  // namespace vilc::testing
