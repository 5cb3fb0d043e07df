// The 18-state error model (eqs 20-30) against docs/math.md §4 TV-E and an independent Van Loan computation.
#include "ins_test_util.hpp"

#include <slvnav_ins/error_model.hpp>
#include <slvnav_ins/ins_propagator.hpp>
#include <slvnav_ins/transition_accumulator.hpp>

#include <gtest/gtest.h>

namespace slvnav::ins {
namespace {

using test::expect_printed;
using test::expm_taylor;

// TV-E: C_bw = TV-A attitude (yaw 30, pitch 4, roll -3 deg), f^w = [0.2, -0.1, 9.78], L = 20 deg, T_g = T_a = 300 s,
// T = 0.1 s.
struct TvE {
  Mat3 C_bw = dcm_from_euler(-3.0 * kDegToRad, 4.0 * kDegToRad, 30.0 * kDegToRad);
  Vec3 f_w = Vec3(0.2, -0.1, 9.78);
  double T = 0.1;
  ErrorModelParams params() const {
    InsConfig c;  // defaults: L = 20 deg, earth rate on, T_g = T_a = 300 s, paper's noise assumptions
    return c.error_model();
  }
};

TEST(InsErrorModelTvE, SpecificForceInBody) {
  const TvE tv;
  const Vec3 f_b = tv.C_bw.transpose() * tv.f_w;
  expect_printed(f_b[0], "-0.559313354", "f_b x");
  expect_printed(f_b[1], "-0.697395423", "f_b y");
  expect_printed(f_b[2], "9.741622462", "f_b z");
}

TEST(InsErrorModelTvE, SystemMatrixBlocks) {
  const TvE tv;
  const ErrorMatrix F = system_matrix(tv.params(), tv.C_bw, tv.f_w);
  const char* vel_att[3][3] = {{"0", "9.78", "0.1"}, {"-9.78", "0", "0.2"}, {"-0.1", "-0.2", "0"}};
  const char* att_att[3][3] = {{"0", "2.4941e-5", "-6.8523e-5"}, {"-2.4941e-5", "0", "0"}, {"6.8523e-5", "0", "0"}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      expect_printed(F(3 + i, j), vel_att[i][j], "F[3:6,0:3](" + std::to_string(i) + "," + std::to_string(j) + ")");
      expect_printed(F(i, j), att_att[i][j], "F[0:3,0:3](" + std::to_string(i) + "," + std::to_string(j) + ")");
    }
  // Structure of eqs 22-25: F_S blocks are C_bw, F_M is diag(0, -1/T_g, -1/T_a), dP-dot = dv.
  EXPECT_LT((F.block<3, 3>(0, 9) - tv.C_bw).norm(), 1e-15);
  EXPECT_LT((F.block<3, 3>(0, 12) - tv.C_bw).norm(), 1e-15);
  EXPECT_LT((F.block<3, 3>(3, 15) - tv.C_bw).norm(), 1e-15);
  EXPECT_LT((F.block<3, 3>(6, 3) - Mat3::Identity()).norm(), 1e-15);
  EXPECT_LT((F.block<3, 3>(3, 3) - 2.0 * F.block<3, 3>(0, 0)).norm(), 1e-18);
  EXPECT_DOUBLE_EQ(F(12, 12), -1.0 / 300.0);
  EXPECT_DOUBLE_EQ(F(17, 17), -1.0 / 300.0);
  EXPECT_EQ((F.block<3, 18>(9, 0).norm()), 0.0);
  EXPECT_EQ(F(5, 8), 0.0);  // the paper omits delta-g/height coupling
}

void expect_tve_phi(const ErrorMatrix& Phi, const std::string& how) {
  const char* vel_att[3][3] = {{"-3.556e-6", "0.978000137", "0.01000005"},
                               {"-0.977999931", "-3.659e-6", "0.020003326"},
                               {"-0.009999975", "-0.019993311", "1.03e-7"}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      expect_printed(Phi(3 + i, j), vel_att[i][j], how + " Phi[3:6,0:3](" + std::to_string(i) + "," + std::to_string(j) + ")");
  const char* pos_att[3] = {"-1.19e-7", "0.048900005", "0.000500002"};
  const char* att_bias[3] = {"0.086391667", "-0.050247517", "0.00341568"};
  for (int j = 0; j < 3; ++j) {
    expect_printed(Phi(6, j), pos_att[j], how + " Phi[6,0:3]");
    expect_printed(Phi(0, 9 + j), att_bias[j], how + " Phi[0,9:12]");
  }
  expect_printed(Phi(12, 12), "0.999666722", how + " Phi[12,12]");
}

TEST(InsErrorModelTvE, TransitionMatrixBlocks) {
  const TvE tv;
  const ErrorMatrix F = system_matrix(tv.params(), tv.C_bw, tv.f_w);
  expect_tve_phi(transition_expm(F, tv.T), "expm(F T)");
  expect_tve_phi(expm_taylor(F * tv.T), "test Taylor expm");

  // The accumulator's block Taylor Phi (third order) at the same point and step.
  TransitionAccumulator acc;
  acc.configure(tv.params(), QdMethod::kVanLoan);
  const PhiBlocks X = acc.taylor_phi(tv.C_bw, tv.f_w, tv.T);
  ErrorMatrix Phi = ErrorMatrix::Identity();
  Phi.block<3, 3>(0, 0) = X.aa;
  Phi.block<3, 3>(0, 9) = X.ab;
  Phi.block<3, 3>(0, 12) = X.ar;
  Phi.block<3, 3>(3, 0) = X.va;
  Phi.block<3, 3>(3, 3) = X.vv;
  Phi.block<3, 3>(3, 6) = X.vp;
  Phi.block<3, 3>(3, 9) = X.vb;
  Phi.block<3, 3>(3, 12) = X.vr;
  Phi.block<3, 3>(3, 15) = X.vn;
  Phi.block<3, 3>(6, 0) = X.pa;
  Phi.block<3, 3>(6, 3) = X.pv;
  Phi.block<3, 3>(6, 6) = X.pp;
  Phi.block<3, 3>(6, 9) = X.pb;
  Phi.block<3, 3>(6, 12) = X.pr;
  Phi.block<3, 3>(6, 15) = X.pn;
  Phi.block<3, 3>(12, 12) *= X.dg;
  Phi.block<3, 3>(15, 15) *= X.da;
  expect_tve_phi(Phi, "block Taylor");
  // At T = 0.1 s the terms beyond fourth order carry (T/T_g)^2 or omega_ie: far below the printed digits.
  EXPECT_LT((Phi - expm_taylor(F * tv.T)).cwiseAbs().maxCoeff(), 1e-10) << (Phi - expm_taylor(F * tv.T));
}

// Independent Van Loan: the test's own expm of [[-F, Qc], [0, F^T]] T.
void reference_van_loan(const ErrorMatrix& F, const ErrorMatrix& Qc, double T, ErrorMatrix& Phi, ErrorMatrix& Qd) {
  Eigen::Matrix<double, 36, 36> M = Eigen::Matrix<double, 36, 36>::Zero();
  M.topLeftCorner<18, 18>() = -F * T;
  M.topRightCorner<18, 18>() = Qc * T;
  M.bottomRightCorner<18, 18>() = F.transpose() * T;
  const Eigen::Matrix<double, 36, 36> E = expm_taylor(M);
  Phi = E.bottomRightCorner<18, 18>().transpose();
  Qd = Phi * E.topRightCorner<18, 18>();
}

// |A_ij - B_ij| <= tol sqrt(B_ii B_jj): covariance entries compared on the scale of their correlation.
double max_normalised_difference(const ErrorMatrix& A, const ErrorMatrix& B) {
  double worst = 0.0;
  for (int i = 0; i < 18; ++i)
    for (int j = 0; j < 18; ++j) {
      const double scale = std::sqrt(B(i, i) * B(j, j));
      if (scale == 0.0) {
        worst = std::max(worst, A(i, j) == 0.0 ? 0.0 : 1e300);
        continue;
      }
      worst = std::max(worst, std::abs(A(i, j) - B(i, j)) / scale);
    }
  return worst;
}

TEST(InsErrorModelDiscrete, VanLoanPhiAndQdMatchIndependentExpm) {
  const TvE tv;
  InsConfig c;
  c.accel_white = 50e-6 * 9.80665;  // exercise the optional dv noise column too
  const ErrorModelParams p = c.error_model();
  const ErrorMatrix F = system_matrix(p, tv.C_bw, tv.f_w);
  const ErrorMatrix Qc = continuous_noise(p, tv.C_bw);
  ErrorMatrix Phi, Qd, Phi_ref, Qd_ref;
  van_loan(F, Qc, tv.T, Phi, Qd);
  reference_van_loan(F, Qc, tv.T, Phi_ref, Qd_ref);
  EXPECT_LT((Phi - Phi_ref).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT((Phi - expm_taylor(F * tv.T)).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT(max_normalised_difference(Qd, Qd_ref), 1e-9);
  // eps_b carries no process noise (random constant).
  EXPECT_EQ((Qd.block<3, 18>(9, 0).cwiseAbs().maxCoeff()), 0.0);
}

TEST(InsErrorModelDiscrete, GammaIsIntegralOfExpmTimesG) {
  // Corrected eq 30: Gamma = int_0^T e^{F s} ds G = upper-right block of expm([[F, G], [0, 0]] T).
  const TvE tv;
  const ErrorModelParams p = tv.params();
  const ErrorMatrix F = system_matrix(p, tv.C_bw, tv.f_w);
  const NoiseInput G = noise_input(tv.C_bw);
  Eigen::Matrix<double, 30, 30> M = Eigen::Matrix<double, 30, 30>::Zero();
  M.topLeftCorner<18, 18>() = F * tv.T;
  M.topRightCorner<18, 12>() = G * tv.T;
  const Eigen::Matrix<double, 30, 30> E = expm_taylor(M);
  const NoiseInput Gamma = gamma_paper(F, G, tv.T);
  EXPECT_LT((Gamma - E.topRightCorner<18, 12>()).cwiseAbs().maxCoeff(), 1e-14);
  // The paper's 18x9 G is the first nine columns.
  EXPECT_LT((G.leftCols<3>().topRows<3>() - tv.C_bw).norm(), 1e-15);
  EXPECT_EQ((G.block<15, 3>(3, 0).norm()), 0.0);
  EXPECT_LT((G.block<3, 3>(12, 3) - Mat3::Identity()).norm(), 1e-15);
  EXPECT_LT((G.block<3, 3>(15, 6) - Mat3::Identity()).norm(), 1e-15);
}

TEST(InsErrorModelDiscrete, PaperQdIsLowOnVelocityAndPositionAsMathMd10_5Says) {
  const TvE tv;
  const ErrorModelParams p = tv.params();
  const ErrorMatrix F = system_matrix(p, tv.C_bw, tv.f_w);
  const NoiseInput G = noise_input(tv.C_bw);
  ErrorMatrix Phi_ref, Qd_ref;
  reference_van_loan(F, continuous_noise(p, tv.C_bw), tv.T, Phi_ref, Qd_ref);
  const ErrorMatrix Qd_paper = qd_paper(F, G, noise_psd(p), tv.T);

  // Equal in norm (dominated by the phi and Markov diagonals), to about 0.1 % (docs/math.md §4).
  EXPECT_LT(std::abs(Qd_paper.norm() / Qd_ref.norm() - 1.0), 1e-3);
  // docs/math.md §10.5: velocity diagonal about 25 % low, position about 44 % low (zero-order hold: 3/4 and 20/36).
  for (int i = 0; i < 3; ++i) {
    const double rv = Qd_paper(3 + i, 3 + i) / Qd_ref(3 + i, 3 + i);
    const double rp = Qd_paper(6 + i, 6 + i) / Qd_ref(6 + i, 6 + i);
    EXPECT_NEAR(rv, 0.75, 0.02) << "axis " << i;
    EXPECT_NEAR(rp, 20.0 / 36.0, 0.02) << "axis " << i;
  }
  // Attitude and Markov diagonals agree closely.
  for (int i : {0, 1, 2, 12, 13, 14, 15, 16, 17}) EXPECT_NEAR(Qd_paper(i, i) / Qd_ref(i, i), 1.0, 1e-3) << i;
  // Using q instead of q/T would be T times too small (docs/math.md §4 units pitfall).
  const NoiseInput Gamma = gamma_paper(F, G, tv.T);
  const ErrorMatrix Qd_wrong = Gamma * noise_psd(p).asDiagonal() * Gamma.transpose();
  EXPECT_NEAR(Qd_wrong(0, 0) / Qd_ref(0, 0), tv.T, 1e-3 * tv.T);
}

TEST(InsErrorModelDiscrete, PsdsFromParameters) {
  InsConfig c;
  c.gyro_arw = 0.05 * kDegToRad / 60.0;
  c.gyro_markov_sigma = 2.0 * kDegToRad / 3600.0;
  c.gyro_markov_tau = 100.0;
  c.accel_markov_sigma = 3e-3 * 9.80665;
  c.accel_markov_tau = 50.0;
  c.accel_white = 20e-6 * 9.80665;
  const ErrorModelParams p = c.error_model();
  EXPECT_DOUBLE_EQ(p.q_g, c.gyro_arw * c.gyro_arw);
  EXPECT_DOUBLE_EQ(p.q_r, 2.0 * c.gyro_markov_sigma * c.gyro_markov_sigma / 100.0);
  EXPECT_DOUBLE_EQ(p.q_a, 2.0 * c.accel_markov_sigma * c.accel_markov_sigma / 50.0);
  EXPECT_DOUBLE_EQ(p.q_va, c.accel_white * c.accel_white);
  // A first-order Markov process with q = 2 sigma^2 / tau has stationary variance sigma^2: Van Loan over a long
  // interval from zero reaches it.
  const ErrorMatrix F = system_matrix(p, Mat3::Identity(), Vec3(0, 0, 9.8));
  ErrorMatrix Phi, Qd;
  van_loan(F, continuous_noise(p, Mat3::Identity()), 20.0 * 100.0, Phi, Qd);
  EXPECT_NEAR(Qd(12, 12), c.gyro_markov_sigma * c.gyro_markov_sigma, 1e-6 * Qd(12, 12));
}

}  // namespace
}  // namespace slvnav::ins
