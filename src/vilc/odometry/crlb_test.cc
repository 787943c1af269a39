#include "vilc/odometry/crlb.h"

#include <gtest/gtest.h>

#include "vilc/odometry/odometry_testing.h"
#include "vilc/odometry/synthetic.h"
#include "vilc/sim/random.h"
#include "vilc/util/eigen_testing.h"

namespace vilc {
namespace {
TEST(Crlb, Placeholder) {}
}  // namespace
}  // namespace vilc
