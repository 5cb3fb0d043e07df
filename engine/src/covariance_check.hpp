// The engine's check of a filter's covariance (method_runner.cpp, after every accepted update and at output points
// where P may have changed; README "Limits"): finite, symmetric to 1e-9 of the largest variance, positive
// definite. Definiteness is judged by a Cholesky (LDL^T) factorisation of the correlation matrix D^-1/2 P D^-1/2,
// so that variances of 1e-12 beside 1 m^2 do not fail by rounding.
//
// One pass over the lower triangle forms the correlations and the asymmetry, and an LDL^T factorisation runs in
// place on it, stopping at the first pivot that is not positive: the decision of Eigen::LLT on the full correlation
// matrix (test_covariance_check.cpp holds the two side by side; they may differ only where the matrix is singular
// up to rounding) at two thirds of its instructions (10.1 k against 16 k a call, callgrind on the paper's job).
#pragma once

#include <slvnav/nav_state.hpp>

#include <algorithm>

#include <cmath>

namespace slvnav::engine {

inline bool covariance_is_positive_definite(const ErrorMatrix& P) {
  constexpr int n = kErrorDim;
  double inv_sigma[n];
  double largest = 0.0;
  for (int i = 0; i < n; ++i) {
    const double v = P(i, i);
    if (!(v > 0.0) || !std::isfinite(v)) return false;  // also NaN
    inv_sigma[i] = 1.0 / std::sqrt(v);
    largest = std::max(largest, v);
  }
  // L holds the correlations' lower triangle, then its LDL^T factorisation (column-major, as P): the pivots on
  // the diagonal, below them the columns of L times their pivots.
  double L[n][n];  // L[j][i]: column j, row i >= j
  const double tolerance = 1e-9 * largest;
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) {
      const double lower = P(i, j), upper = P(j, i);
      if (!(std::abs(lower - upper) <= tolerance)) return false;  // also NaN; an infinity gives inf or NaN here
      L[j][i] = inv_sigma[i] * lower * inv_sigma[j];
    }
  }
  // LDL^T, right-looking: the pivots are those of the Cholesky factorisation squared (d_j = l_jj^2), so the
  // decision is the same, without the square root and the division of each column on the critical path (0.40
  // against 0.56 us a call). Each column over its pivot is subtracted from the columns to its right, whose inner
  // loops run down contiguous columns without a reduction (the compiler vectorises them).
  for (int j = 0; j < n; ++j) {
    const double pivot = L[j][j];
    if (!(pivot > 0.0)) return false;
    const double r = 1.0 / pivot;
    for (int k = j + 1; k < n; ++k) {
      const double c = L[j][k] * r;
      for (int i = k; i < n; ++i) L[k][i] -= L[j][i] * c;
    }
  }
  return true;
}

}  // namespace slvnav::engine
