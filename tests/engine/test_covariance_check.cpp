// The engine's covariance check (engine/src/covariance_check.hpp) against the plain formulation it replaces: finite,
// symmetric to 1e-9 of the largest variance, and Eigen::LLT of the full correlation matrix succeeding.
#include "covariance_check.hpp"

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include <limits>
#include <random>

namespace slvnav::engine {
namespace {

bool reference_check(const ErrorMatrix& P) {
  if (!P.allFinite() || !(P.diagonal().array() > 0.0).all()) return false;
  const ErrorVector inv_sigma = P.diagonal().cwiseSqrt().cwiseInverse();
  const ErrorMatrix C = inv_sigma.asDiagonal() * P * inv_sigma.asDiagonal();
  return (P - P.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * P.diagonal().maxCoeff() &&
         Eigen::LLT<ErrorMatrix>(C).info() == Eigen::Success;
}

/// A random covariance with variances spread over 24 decades, made of `rank` outer products plus `floor` I.
ErrorMatrix random_covariance(std::mt19937_64& rng, int rank, double floor) {
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> decade(-12.0, 12.0);
  ErrorMatrix G = ErrorMatrix::Zero();
  for (int c = 0; c < rank; ++c)
    for (int r = 0; r < kErrorDim; ++r) G(r, c) = n01(rng);
  ErrorMatrix P = G * G.transpose() + floor * ErrorMatrix::Identity();
  ErrorVector scale;
  for (int i = 0; i < kErrorDim; ++i) scale(i) = std::pow(10.0, 0.5 * decade(rng));
  return scale.asDiagonal() * P * scale.asDiagonal();
}

TEST(CovarianceCheck, DecidesAsTheFullCorrelationCholeskyDoes) {
  std::mt19937_64 rng(11);
  int definite = 0, refused = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    // Well conditioned, ill conditioned (a correlation matrix of condition ~1e8), indefinite, asymmetric. A
    // rank-deficient matrix is left out: its last pivot is zero up to rounding, and either answer is right.
    const int kind = trial % 4;
    ErrorMatrix P = random_covariance(rng, kind == 1 ? 17 : kErrorDim, kind == 1 ? 1e-7 : 1e-3);
    if (kind == 2) {
      const int i = static_cast<int>(rng() % kErrorDim);
      P(i, i) *= 0.01;  // an inconsistent variance makes it indefinite, mostly
    }
    if (kind == 3) {
      const int i = static_cast<int>(rng() % kErrorDim), j = (i + 1 + static_cast<int>(rng() % 17)) % kErrorDim;
      P(i, j) += 1e-8 * std::sqrt(P(i, i) * P(j, j)) * (trial % 8 == 3 ? 1.0 : 1e6);  // asymmetric, slightly or much
    }
    const bool want = reference_check(P);
    ASSERT_EQ(covariance_is_positive_definite(P), want) << "trial " << trial << " kind " << kind << "\n" << P;
    (want ? definite : refused) += 1;
  }
  // Both answers are exercised.
  EXPECT_GT(definite, 4000);
  EXPECT_GT(refused, 4000);
}

TEST(CovarianceCheck, RefusesWhatIsNoCovariance) {
  std::mt19937_64 rng(5);
  const ErrorMatrix good = random_covariance(rng, kErrorDim, 1e-3);
  ASSERT_TRUE(covariance_is_positive_definite(good));
  ErrorMatrix P = good;
  P(3, 3) = 0.0;
  EXPECT_FALSE(covariance_is_positive_definite(P));
  P = good;
  P(4, 4) = -1.0;
  EXPECT_FALSE(covariance_is_positive_definite(P));
  P = good;
  P(2, 7) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(covariance_is_positive_definite(P));
  P = good;
  P(17, 17) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(covariance_is_positive_definite(P));
  P = good;
  P(0, 1) += 1e-6 * P.diagonal().maxCoeff();  // asymmetric beyond 1e-9 of the largest variance
  EXPECT_FALSE(covariance_is_positive_definite(P));
  P = good;
  P(5, 9) = P(9, 5) = 1.01 * std::sqrt(P(5, 5) * P(9, 9));  // a correlation above one
  EXPECT_FALSE(covariance_is_positive_definite(P));
}

}  // namespace
}  // namespace slvnav::engine
