// slvnav SDK: the chi-square quantile, for innovation gates and consistency bounds. One function for every user
// (the filters' gate, measurement models' own association gates, tests), so that all of them mean the same bound.
// Header-only: Boost.Math's distributions are header-only (libboost-dev).
#pragma once

#include <boost/math/distributions/chi_squared.hpp>

#include <limits>

namespace slvnav {

/// The p-quantile of the chi-square distribution with `dof` degrees of freedom; p >= 1 gives infinity (no bound).
inline double chi_square_quantile(int dof, double p) {
  if (p >= 1.0) return std::numeric_limits<double>::infinity();
  return boost::math::quantile(boost::math::chi_squared_distribution<double>(static_cast<double>(dof)), p);
}

}  // namespace slvnav
