// Matrix comparison for tests: on failure, prints both matrices and their difference.
#pragma once

#include <sstream>

#include <Eigen/Core>
#include <gtest/gtest.h>

namespace imucal::testing {

// Passes when every |actual − expected| <= tolerance (a scalar or a same-shape bound).
template <typename A, typename B, typename T>
::testing::AssertionResult IsNear(const Eigen::MatrixBase<A>& actual,
                                  const Eigen::MatrixBase<B>& expected, const T& tolerance) {
  const auto diff = (actual - expected).eval();
  bool ok = actual.rows() == expected.rows() && actual.cols() == expected.cols();
  if (ok) {
    if constexpr (std::is_arithmetic_v<T>) {
      ok = (diff.cwiseAbs().array() <= tolerance).all();
    } else {
      ok = (diff.cwiseAbs().array() <= tolerance.array()).all();
    }
  }
  if (ok) return ::testing::AssertionSuccess();
  std::ostringstream s;
  s.precision(9);
  s << "\nactual:\n" << actual << "\nexpected:\n" << expected << "\ndifference:\n" << diff
    << "\ntolerance:\n" << tolerance;
  return ::testing::AssertionFailure() << s.str();
}

}  // namespace imucal::testing
