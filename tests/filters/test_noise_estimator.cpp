// The Sage-Husa estimators against docs/math.md §6.4 (TV-F) and the chi-square gate quantile against closed forms.
#include <slvnav_filters/error_state_filter.hpp>
#include <slvnav_filters/noise_estimator.hpp>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace slvnav::filters {
namespace {

// TV-F inputs (docs/math.md §6.4).
MeasMatrix tvf_U_prev() {
  const double r0 = 0.5 * 0.3 * kDegToRad, r1 = 0.5 * 1.5 * kDegToRad;
  MeasVector d = MeasVector::Zero();  // rows past the six of the paper's measurement unused
  d.head<6>() << r0 * r0, r1 * r1, r1 * r1, 0.003 * 0.003, 0.003 * 0.003, 0.007 * 0.007;
  return d.asDiagonal();
}

ChannelArray tvf_beta() { return {0.1, 0.1, 0.1, 0.0, 0.0, 0.1}; }

TEST(SageHusaEq44, TvfOneStepMatchesPrintedValues) {
  MeasVector eps = MeasVector::Zero();
  eps.head<6>() << 1e-3, -2e-3, 5e-3, 0.004, -0.001, 0.012;
  MeasMatrix HPH = MeasMatrix::Zero();
  HPH.diagonal().head<6>() << 1e-6, 2e-6, 4e-6, 1e-5, 1e-5, 2e-5;
  HPH(0, 1) = HPH(1, 0) = 5e-7;
  HPH(2, 5) = HPH(5, 2) = 1e-6;
  const MeasMatrix U = sage_husa_eq44(tvf_U_prev(), eps, HPH, tvf_beta(), 6);

  // Diagonal to the printed digits (half a unit of the last printed digit).
  EXPECT_NEAR(U(0, 0), 6.169e-6, 0.5e-9);
  EXPECT_NEAR(U(1, 1), 1.54413e-4, 0.5e-9);
  EXPECT_NEAR(U(2, 2), 1.56313e-4, 0.5e-9);
  EXPECT_DOUBLE_EQ(U(3, 3), 9e-6);  // beta = 0: untouched
  EXPECT_DOUBLE_EQ(U(4, 4), 9e-6);
  EXPECT_NEAR(U(5, 5), 5.65e-5, 0.5e-8);
  // Off-diagonals (printed exactly).
  EXPECT_NEAR(U(0, 1), -2.5e-7, 1e-18);
  EXPECT_NEAR(U(0, 2), 5e-7, 1e-18);
  EXPECT_NEAR(U(0, 5), 1.2e-6, 1e-18);
  EXPECT_NEAR(U(1, 2), -1e-6, 1e-18);
  EXPECT_NEAR(U(1, 5), -2.4e-6, 1e-18);
  EXPECT_NEAR(U(2, 5), 5.9e-6, 1e-18);
  for (int j = 0; j < 6; ++j) {
    if (j != 3) {
      EXPECT_EQ(U(3, j), 0.0) << j;
    }
    if (j != 4) {
      EXPECT_EQ(U(4, j), 0.0) << j;
    }
  }
  EXPECT_EQ((U - U.transpose()).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::Matrix<double, 6, 6> U6 = U.topLeftCorner<6, 6>();
  const double eig_min = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(U6).eigenvalues().minCoeff();
  EXPECT_NEAR(eig_min, 6.139e-6, 0.5e-9);
  EXPECT_TRUE(is_positive_definite(U, 6));
}

struct LargeP {
  MeasVector eps = MeasVector::Zero();
  MeasMatrix HPH = MeasMatrix::Zero();
  LargeP() {
    eps.head<6>() << 1e-4, -1e-4, 1e-4, 0.0, 0.0, 1e-4;
    HPH.diagonal().head<6>() << 1e-4, 1e-4, 1e-4, 1e-5, 1e-5, 1e-3;
  }
};

TEST(SageHusaEq44, TvfLargePGoesIndefinite) {
  const LargeP c;
  const MeasMatrix U = sage_husa_eq44(tvf_U_prev(), c.eps, c.HPH, tvf_beta(), 6);
  EXPECT_NEAR(U(0, 0), -3.83e-6, 0.5e-8);
  EXPECT_NEAR(U(1, 1), 1.44214e-4, 0.5e-9);
  EXPECT_NEAR(U(2, 2), 1.44214e-4, 0.5e-9);
  EXPECT_DOUBLE_EQ(U(3, 3), 9e-6);
  EXPECT_DOUBLE_EQ(U(4, 4), 9e-6);
  EXPECT_NEAR(U(5, 5), -5.5899e-5, 0.5e-9);
  EXPECT_FALSE(is_positive_definite(U, 6));
}

TEST(SageHusaEstimator, PdGuardLeavesTvfUntouched) {
  // TV-F (docs/math.md §6.4) is positive definite: the paper mode returns eq 44's result bit for bit, the guard does
  // not fire.
  MeasVector eps = MeasVector::Zero();
  eps.head<6>() << 1e-3, -2e-3, 5e-3, 0.004, -0.001, 0.012;
  MeasMatrix HPH = MeasMatrix::Zero();
  HPH.diagonal().head<6>() << 1e-6, 2e-6, 4e-6, 1e-5, 1e-5, 2e-5;
  HPH(0, 1) = HPH(1, 0) = 5e-7;
  HPH(2, 5) = HPH(5, 2) = 1e-6;
  const MeasMatrix U_prev = tvf_U_prev();
  NoiseEstimatorConfig cfg;
  cfg.beta = tvf_beta();
  cfg.mode = EstimatorMode::kPaper;
  NoiseStepInfo info;
  const MeasMatrix U = estimate_noise(U_prev, U_prev, eps, HPH, cfg, 0, 6, info);
  EXPECT_FALSE(info.pd_guard);
  EXPECT_EQ(info.pd_guard_eigenvalues, 0);
  EXPECT_EQ(U, sage_husa_eq44(U_prev, eps, HPH, cfg.beta, 6));
  EXPECT_EQ(info.clamped_floor + info.clamped_ceiling + info.held_warmup, 0);  // no robust-mode rule applied
  MeasMatrix V = sage_husa_eq44(U_prev, eps, HPH, cfg.beta, 6);
  int raised = -1;
  EXPECT_FALSE(eq44_pd_guard(V, 6, raised));
  EXPECT_EQ(raised, 0);
  EXPECT_EQ(V, U);
}

TEST(SageHusaEstimator, PdGuardMakesLargePDefiniteAndChangesOnlyTheBadDirections) {
  const LargeP c;
  const MeasMatrix U_prev = tvf_U_prev();
  NoiseEstimatorConfig cfg;
  cfg.beta = tvf_beta();
  cfg.mode = EstimatorMode::kPaper;
  cfg.warmup_updates = 20;  // robust-mode settings must have no effect in the paper mode
  cfg.u_min_factor = 0.25;
  NoiseStepInfo info;
  const MeasMatrix eq44 = sage_husa_eq44(U_prev, c.eps, c.HPH, cfg.beta, 6);
  ASSERT_FALSE(is_positive_definite(eq44, 6));
  const MeasMatrix U = estimate_noise(U_prev, U_prev, c.eps, c.HPH, cfg, 0, 6, info);
  EXPECT_TRUE(info.pd_guard);
  EXPECT_TRUE(is_positive_definite(U, 6));
  EXPECT_EQ(info.clamped_floor + info.clamped_ceiling + info.held_warmup, 0);
  EXPECT_EQ((U - U.transpose()).cwiseAbs().maxCoeff(), 0.0);

  using M6 = Eigen::Matrix<double, 6, 6>;
  const Eigen::SelfAdjointEigenSolver<M6> before(M6(eq44.topLeftCorner<6, 6>()));
  const Eigen::SelfAdjointEigenSolver<M6> after(M6(U.topLeftCorner<6, 6>()));
  const double scale = before.eigenvalues().cwiseAbs().maxCoeff();
  const double f = kEq44PdGuardRelativeFloor * scale;
  int negative = 0;
  for (int i = 0; i < 6; ++i) negative += before.eigenvalues()(i) < f ? 1 : 0;
  EXPECT_EQ(info.pd_guard_eigenvalues, negative);
  EXPECT_GE(negative, 2);  // at least the directions of entries 0 and 5 (negative diagonals)
  // The raised eigenvalues sit at the margin, the others are eq 44's (to rounding).
  for (int i = 0; i < 6; ++i) {
    const double expected = std::max(before.eigenvalues()(i), f);
    EXPECT_NEAR(after.eigenvalues()(i), expected, 1e-14 * scale) << i;
  }
  EXPECT_GT(after.eigenvalues().minCoeff(), 0.5 * f);
  // The PD directions of eq 44 are untouched: U v = lambda v for every eigenvector with lambda >= f.
  for (int i = 0; i < 6; ++i) {
    if (before.eigenvalues()(i) < f) continue;
    const Eigen::Matrix<double, 6, 1> v = before.eigenvectors().col(i);
    EXPECT_NEAR((M6(U.topLeftCorner<6, 6>()) * v - before.eigenvalues()(i) * v).norm(), 0.0, 1e-14 * scale) << i;
  }
  // The beta = 0 channels keep U0 (they are decoupled from the adapted ones).
  EXPECT_NEAR(U(3, 3), U_prev(3, 3), 1e-15 * scale);
  EXPECT_NEAR(U(4, 4), U_prev(4, 4), 1e-15 * scale);
}

TEST(SageHusaEstimator, PdGuardFiresExactlyWhenEq44IsNotDefinite) {
  // Random steps around the §6.1 threshold (HPH from 0.1x to 30x U): the paper mode returns eq 44 bit for bit
  // whenever it is positive definite, and a definite U whenever it is not; both cases occur.
  std::mt19937_64 rng(44);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  NoiseEstimatorConfig cfg;
  cfg.beta = tvf_beta();
  cfg.mode = EstimatorMode::kPaper;
  const MeasMatrix U_prev = tvf_U_prev();
  int fired = 0, untouched = 0;
  for (int k = 0; k < 2000; ++k) {
    MeasMatrix HPH = MeasMatrix::Zero();
    MeasVector eps = MeasVector::Zero();
    for (int i = 0; i < 6; ++i) {
      HPH(i, i) = U_prev(i, i) * std::pow(10.0, -1.0 + 2.5 * unit(rng));
      eps(i) = normal(rng) * std::sqrt(HPH(i, i) + U_prev(i, i));
    }
    HPH(0, 1) = HPH(1, 0) = 0.3 * std::sqrt(HPH(0, 0) * HPH(1, 1));
    const MeasMatrix eq44 = sage_husa_eq44(U_prev, eps, HPH, cfg.beta, 6);
    NoiseStepInfo info;
    const MeasMatrix U = estimate_noise(U_prev, U_prev, eps, HPH, cfg, k, 6, info);
    ASSERT_TRUE(is_positive_definite(U, 6)) << k;
    if (is_positive_definite(eq44, 6)) {
      ASSERT_FALSE(info.pd_guard) << k;
      ASSERT_EQ(U, eq44) << k;
      ++untouched;
    } else {
      ASSERT_TRUE(info.pd_guard) << k;
      ASSERT_GE(info.pd_guard_eigenvalues, 1) << k;
      ++fired;
    }
  }
  EXPECT_GT(fired, 100);
  EXPECT_GT(untouched, 100);
}

TEST(SageHusaEstimator, PdGuardOnAnAllNegativeEstimate) {
  // One channel, eq 44 negative: the guard raises it to the margin of its own magnitude.
  MeasMatrix U = MeasMatrix::Zero();
  U(0, 0) = -2e-6;
  int raised = 0;
  EXPECT_TRUE(eq44_pd_guard(U, 1, raised));
  EXPECT_EQ(raised, 1);
  EXPECT_NEAR(U(0, 0), kEq44PdGuardRelativeFloor * 2e-6, 1e-15 * 2e-6);  // (to the rounding of -2e-6 + (f + 2e-6))
  EXPECT_TRUE(is_positive_definite(U, 1));
}

TEST(SageHusaEstimator, RobustClampsOnLargeP) {
  const LargeP c;
  const MeasMatrix U_prev = tvf_U_prev();
  NoiseEstimatorConfig cfg;
  cfg.beta = tvf_beta();
  cfg.warmup_updates = 0;
  cfg.mode = EstimatorMode::kRobust;
  NoiseStepInfo robust_info;
  const MeasMatrix U_robust = estimate_noise(U_prev, U_prev, c.eps, c.HPH, cfg, 10, 6, robust_info);
  EXPECT_FALSE(robust_info.pd_guard);
  EXPECT_TRUE(is_positive_definite(U_robust, 6));
  EXPECT_EQ(robust_info.clamped_floor, 2);  // channels 0 and 5
  EXPECT_DOUBLE_EQ(U_robust(0, 0), 0.25 * U_prev(0, 0));
  EXPECT_DOUBLE_EQ(U_robust(5, 5), 0.25 * U_prev(5, 5));
  // Unclamped channels follow the per-channel recursion, identical to eq 44's diagonal.
  EXPECT_NEAR(U_robust(1, 1), 1.44214e-4, 0.5e-9);
  EXPECT_EQ(U_robust(3, 3), U_prev(3, 3));
}

TEST(SageHusaEstimator, WarmupHoldsOnlyWhileHphDominates) {
  const LargeP c;
  const MeasMatrix U_prev = tvf_U_prev();
  NoiseEstimatorConfig cfg;
  cfg.beta = tvf_beta();
  cfg.warmup_updates = 20;
  NoiseStepInfo info;
  const MeasMatrix U = sage_husa_robust(U_prev, U_prev, c.eps, c.HPH, cfg, 0, 6, info);
  // Held where HPH_ii > (1-b)/b U_ii = 9 U_ii: channel 0 (1e-4 > 6.2e-5) and channel 5 (1e-3 > 4.4e-4).
  EXPECT_EQ(info.held_warmup, 2);
  EXPECT_EQ(U(0, 0), U_prev(0, 0));
  EXPECT_EQ(U(5, 5), U_prev(5, 5));
  EXPECT_NEAR(U(1, 1), 1.44214e-4, 0.5e-9);  // HPH 1e-4 < 9 * 1.7e-4: adapted during warm-up
  NoiseStepInfo later;
  sage_husa_robust(U_prev, U_prev, c.eps, c.HPH, cfg, 20, 6, later);
  EXPECT_EQ(later.held_warmup, 0);
}

TEST(SageHusaEstimator, CeilingAndAbsoluteBounds) {
  MeasMatrix U0 = MeasMatrix::Zero();
  U0.diagonal().setConstant(1e-6);
  MeasVector eps = MeasVector::Constant(1.0);  // huge innovation
  const MeasMatrix HPH = MeasMatrix::Zero();
  NoiseEstimatorConfig cfg;
  cfg.beta.fill(0.5);
  cfg.u_max_factor = 100.0;
  cfg.ceiling_sigma = {0, 0.05, 0, 0, 0, 0};
  NoiseStepInfo info;
  const MeasMatrix U = sage_husa_robust(U0, U0, eps, HPH, cfg, 100, 6, info);
  EXPECT_DOUBLE_EQ(U(0, 0), 1e-4);           // factor ceiling
  EXPECT_DOUBLE_EQ(U(1, 1), 0.05 * 0.05);    // absolute ceiling above the factor one
  EXPECT_EQ(info.clamped_ceiling, 6);
  cfg.floor_sigma = {0.01, 0, 0, 0, 0, 0};
  const MeasVector zero = MeasVector::Zero();
  NoiseStepInfo low;
  const MeasMatrix Ul = sage_husa_robust(U0, U0, zero, HPH, cfg, 100, 6, low);
  EXPECT_DOUBLE_EQ(Ul(0, 0), 1e-4);          // absolute floor above 0.25 U0
  EXPECT_DOUBLE_EQ(Ul(1, 1), 0.5e-6);        // (1-b) U + 0 = 0.5e-6 > 0.25e-6: not clamped
}

TEST(SageHusaEstimator, BetaZeroLeavesUUnchangedInBothModes) {
  const LargeP c;
  const MeasMatrix U_prev = tvf_U_prev();
  NoiseEstimatorConfig cfg;
  cfg.beta.fill(0.0);
  NoiseStepInfo info;
  EXPECT_EQ(sage_husa_eq44(U_prev, c.eps, c.HPH, cfg.beta, 6), U_prev);
  EXPECT_EQ(sage_husa_robust(U_prev, U_prev, c.eps, c.HPH, cfg, 0, 6, info), U_prev);
}

TEST(SageHusaEstimator, RobustKeepsNominalCorrelation) {
  MeasMatrix U0 = MeasMatrix::Zero();
  U0.topLeftCorner(2, 2) << 4e-6, 1e-6, 1e-6, 1e-6;
  MeasVector eps = MeasVector::Zero();
  eps.head(2) << 3e-3, -1e-3;
  NoiseEstimatorConfig cfg;
  cfg.beta.fill(0.2);
  NoiseStepInfo info;
  const MeasMatrix U = sage_husa_robust(U0, U0, eps, MeasMatrix::Zero(), cfg, 50, 2, info);
  const double corr0 = U0(0, 1) / std::sqrt(U0(0, 0) * U0(1, 1));
  EXPECT_NEAR(U(0, 1) / std::sqrt(U(0, 0) * U(1, 1)), corr0, 1e-15);
  EXPECT_TRUE(is_positive_definite(U, 2));
}

// Chi-square CDFs in closed form: even dof by the Poisson sum, odd dof by erf and the half-integer recursion.
double chi2_cdf(int k, double x) {
  if (k % 2 == 0) {
    double term = 1.0, sum = 1.0;
    for (int j = 1; j < k / 2; ++j) {
      term *= (x / 2.0) / j;
      sum += term;
    }
    return 1.0 - std::exp(-x / 2.0) * sum;
  }
  double cdf = std::erf(std::sqrt(x / 2.0));
  double term = std::sqrt(2.0 * x / kPi) * std::exp(-x / 2.0);  // density-like term for dof 3
  for (int j = 3; j <= k; j += 2) {
    cdf -= term;
    term *= x / j;
  }
  return cdf;
}

TEST(ChiSquareGate, QuantileInvertsClosedFormCdf) {
  for (double p : {0.9, 0.99, 0.999, 0.9999}) {
    for (int k = 1; k <= 6; ++k) {
      const double q = chi_square_quantile(k, p);
      EXPECT_NEAR(chi2_cdf(k, q), p, 1e-12) << "dof " << k << " p " << p;
    }
  }
  EXPECT_NEAR(chi_square_quantile(6, 0.999), 22.46, 0.005);  // docs/math.md §6.3
  EXPECT_NEAR(chi_square_quantile(2, 0.999), -2.0 * std::log(1.0 - 0.999), 1e-10);
}

}  // namespace
}  // namespace slvnav::filters
