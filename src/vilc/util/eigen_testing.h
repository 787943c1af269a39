#pragma once

// Test helpers: an assertion that two Eigen matrices agree entry-wise within
// a tolerance, reporting the largest deviation and both matrices on failure.

#include <gtest/gtest.h>
#include <Eigen/Core>

#include <sstream>

namespace vilc::testing {

template <typename A, typename B>
::testing::AssertionResult MatrixNear(const char* a_expr, const char* b_expr, const char* /*tol*/,
                                      const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b,
                                      double tolerance) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure()
           << a_expr << " is " << a.rows() << "x" << a.cols() << " but " << b_expr << " is "
           << b.rows() << "x" << b.cols();
  }
  const double max_error = (a - b).cwiseAbs().maxCoeff();
  if (max_error <= tolerance && a.allFinite() && b.allFinite()) {
    return ::testing::AssertionSuccess();
  }
  std::ostringstream out;
  out << "max |" << a_expr << " - " << b_expr << "| = " << max_error << " > " << tolerance << "\n"
      << a_expr << " =\n"
      << a << "\n"
      << b_expr << " =\n"
      << b;
  return ::testing::AssertionFailure() << out.str();
}

}  // namespace vilc::testing

#define EXPECT_MATRIX_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::vilc::testing::MatrixNear, a, b, tol)
#define ASSERT_MATRIX_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::vilc::testing::MatrixNear, a, b, tol)
