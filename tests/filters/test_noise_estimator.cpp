// The Sage-Husa estimators against math.md §6.4 (TV-F) and the chi-square gate quantile against closed forms.
#include <slvnav_filters/error_state_filter.hpp>
#include <slvnav_filters/noise_estimator.hpp>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>

namespace slvnav::filters {
namespace {

// TV-F inputs (math.md §6.4).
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

TEST(SageHusaEstimator, PaperModeFallsBackAndRobustClampsOnLargeP) {
  const LargeP c;
  const MeasMatrix U_prev = tvf_U_prev();
  NoiseEstimatorConfig cfg;
  cfg.beta = tvf_beta();
  cfg.warmup_updates = 0;

  cfg.mode = EstimatorMode::kPaper;
  NoiseStepInfo paper_info;
  const MeasMatrix U_paper = estimate_noise(U_prev, U_prev, c.eps, c.HPH, cfg, 10, 6, paper_info);
  EXPECT_TRUE(paper_info.paper_fallback);
  EXPECT_TRUE(is_positive_definite(U_paper, 6));

  cfg.mode = EstimatorMode::kRobust;
  NoiseStepInfo robust_info;
  const MeasMatrix U_robust = estimate_noise(U_prev, U_prev, c.eps, c.HPH, cfg, 10, 6, robust_info);
  EXPECT_FALSE(robust_info.paper_fallback);
  EXPECT_TRUE(is_positive_definite(U_robust, 6));
  EXPECT_EQ(robust_info.clamped_floor, 2);  // channels 0 and 5
  EXPECT_DOUBLE_EQ(U_robust(0, 0), 0.25 * U_prev(0, 0));
  EXPECT_DOUBLE_EQ(U_robust(5, 5), 0.25 * U_prev(5, 5));
  // Unclamped channels follow the per-channel recursion, identical to eq 44's diagonal.
  EXPECT_NEAR(U_robust(1, 1), 1.44214e-4, 0.5e-9);
  EXPECT_EQ(U_robust(3, 3), U_prev(3, 3));
  EXPECT_EQ(U_paper, U_robust);  // the fallback is exactly the robust result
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
  EXPECT_NEAR(chi_square_quantile(6, 0.999), 22.46, 0.005);  // math.md §6.3
  EXPECT_NEAR(chi_square_quantile(2, 0.999), -2.0 * std::log(1.0 - 0.999), 1e-10);
}

}  // namespace
}  // namespace slvnav::filters
