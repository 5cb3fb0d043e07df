// ErrorStateFilter::predict()'s structured time update (diagonal bias rows) against its dense oracle
// (dense_predict_reference.hpp): over a whole 300 s flight with the ins_error_model transitions and updates with
// and without a clone, at every predict: relative Frobenius error <= 1e-12 on P and P_xc, P exactly symmetric.
// Any Phi whose bias rows are not diagonal takes the dense path and matches the oracle bit for bit.
#include "dense_predict_reference.hpp"

#include <slvnav_filters/error_state_filter.hpp>
#include <slvnav_ins/ins_propagator.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

namespace slvnav::filters {
namespace {

using CrossMatrix = Eigen::Matrix<double, kErrorDim, kCloneDim>;
constexpr double kTol = 1e-12;

std::string scientific(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

double relative_frobenius(const ErrorMatrix& A, const ErrorMatrix& ref) { return (A - ref).norm() / ref.norm(); }

ErrorStateFilter make_filter(const ErrorMatrix& P0) {
  FilterConfig c;
  c.gate_probability = 1.0;  // every update is applied: P keeps changing as in the paper's filters
  ErrorStateFilter f;
  EXPECT_TRUE(f.configure(c).is_ok());
  EXPECT_TRUE(f.initialize(P0).is_ok());
  return f;
}

// The filter's P before predict(), as the oracle's input: the 18-state block and the clone cross-covariance.
struct Snapshot {
  ErrorMatrix P;
  CrossMatrix P_xc;
  explicit Snapshot(const ErrorStateFilter& f)
      : P(f.covariance()), P_xc(f.augmented_covariance().topRightCorner<kErrorDim, kCloneDim>()) {}
};

TEST(FilterPredictStructure, MatchesDenseOracleOverAFlightWithClones) {
  ins::InsConfig c;
  c.gravity_height_coupling = true;
  c.accel_white = 50e-6 * 9.80665;
  ins::InsErrorModel ins;
  ASSERT_TRUE(ins.configure(c).is_ok());
  NavState x0;
  x0.C_bw = dcm_from_euler(0.1, -0.05, 0.7);
  x0.v_w = Vec3(1.0, -0.5, 0.2);
  x0.p_w = Vec3(0.0, 0.0, 10.0);
  ASSERT_TRUE(ins.initialize(x0).is_ok());
  ErrorStateFilter f = make_filter(ins.initial_covariance());

  std::mt19937 gen(21);
  std::normal_distribution<double> n(0.0, 1.0);
  const auto imu = [&](double t) {
    ImuSample s;
    s.t = from_seconds(t);
    s.gyro = Vec3(0.3 * std::sin(1.1 * t), 0.2 * std::cos(0.7 * t), 0.1 + 0.5 * std::sin(0.3 * t));
    s.accel = Vec3(0.8 * std::sin(0.9 * t), -0.5 + 0.3 * std::cos(1.3 * t), 9.8 + 0.4 * std::sin(0.5 * t));
    for (int i = 0; i < 3; ++i) {
      s.gyro(i) += 0.01 * n(gen);
      s.accel(i) += 0.05 * n(gen);
    }
    return s;
  };

  // Relative pose with a clone at 10 Hz (rows [phi; dP] of now minus the clone), an absolute height every second
  // through the augmented path too (zero clone columns, no re-clone), so that P_xc is carried over two predicts.
  Linearization rel;
  rel.dim = 6;
  rel.uses_clone = true;
  rel.clone_after_update = true;
  for (int i = 0; i < 3; ++i) {
    rel.H(i, err::kAtt + i) = 1.0;
    rel.H(3 + i, err::kPos + i) = 1.0;
  }
  rel.H_clone.topRows<6>() = -Eigen::Matrix<double, 6, 6>::Identity();
  rel.R.topLeftCorner<6, 6>().diagonal() << 1e-6, 1e-6, 1e-6, 1e-4, 1e-4, 1e-4;
  Linearization height;
  height.dim = 1;
  height.H(0, err::kPos + 2) = 1.0;
  height.R(0, 0) = 0.01;
  height.uses_clone = true;
  Linearization first;
  first.clone_after_update = true;
  ErrorVector dx;
  f.update(first, dx);

  const double dt = 0.02;
  const int intervals = 3000;  // 300 s, five IMU steps each
  double worst_p = 0.0, worst_xc = 0.0;
  ImuSample a = imu(0.0);
  for (int k = 0; k < intervals; ++k) {
    for (int s = 1; s <= 5; ++s) {
      const ImuSample b = imu((5 * k + s) * dt);
      ins.propagate(a, b);
      a = b;
    }
    const ErrorTransition tr = ins.take_transition();
    Snapshot ref(f);
    test::dense_predict_reference(tr, ref.P, &ref.P_xc);
    f.predict(tr);
    const AugMatrix Pa = f.augmented_covariance();
    worst_p = std::max(worst_p, relative_frobenius(f.covariance(), ref.P));
    worst_xc = std::max(worst_xc, (Pa.topRightCorner<kErrorDim, kCloneDim>() - ref.P_xc).norm() / ref.P_xc.norm());
    ASSERT_EQ((f.covariance() - f.covariance().transpose()).cwiseAbs().maxCoeff(), 0.0) << "interval " << k;

    for (int i = 0; i < 6; ++i) rel.z(i) = std::sqrt(rel.R(i, i)) * n(gen);
    ASSERT_TRUE(f.update(rel, dx).accepted) << "interval " << k;
    ins.correct(dx);
    if (k % 10 == 9) {
      height.z(0) = 0.1 * n(gen);
      ASSERT_TRUE(f.update(height, dx).accepted) << "interval " << k;
      ins.correct(dx);
    }
  }
  EXPECT_LE(worst_p, kTol);
  EXPECT_LE(worst_xc, kTol);
  RecordProperty("worst_p", scientific(worst_p));
  RecordProperty("worst_p_xc", scientific(worst_xc));
}

// A Phi with any coupling into the bias rows (here one off-diagonal entry at a time, in each of the two parts of
// the check) is not the structured case: the dense products run and agree with the oracle exactly.
TEST(FilterPredictStructure, NonDiagonalBiasRowsTakeTheDensePath) {
  std::mt19937 gen(5);
  std::normal_distribution<double> n(0.0, 1.0);
  ErrorMatrix A;
  for (int i = 0; i < kErrorDim; ++i)
    for (int j = 0; j < kErrorDim; ++j) A(i, j) = n(gen);
  const ErrorMatrix P0 = 0.01 * A * A.transpose() + 1e-3 * ErrorMatrix::Identity();
  ErrorTransition tr;
  tr.Phi = ErrorMatrix::Identity() + 0.01 * A;
  tr.Phi.bottomRows<9>().setZero();
  tr.Phi.bottomRightCorner<9, 9>().diagonal().setConstant(0.999);
  tr.Qd = 1e-6 * ErrorMatrix::Identity();
  for (const auto& [row, col] : {std::pair{10, 2}, std::pair{13, 14}, std::pair{17, 9}}) {
    ErrorTransition t = tr;
    t.Phi(row, col) = 1e-3;
    ErrorStateFilter f = make_filter(P0);
    ErrorMatrix P_ref = f.covariance();  // P0 symmetrised
    test::dense_predict_reference(t, P_ref);
    f.predict(t);
    EXPECT_EQ((f.covariance() - P_ref).cwiseAbs().maxCoeff(), 0.0) << "Phi(" << row << "," << col << ")";
  }
  // The structured case on the same matrices: equal to rounding, not bit for bit (other summation order).
  ErrorStateFilter f = make_filter(P0);
  ErrorMatrix P_ref = f.covariance();
  test::dense_predict_reference(tr, P_ref);
  f.predict(tr);
  EXPECT_LE(relative_frobenius(f.covariance(), P_ref), kTol);
  EXPECT_EQ((f.covariance() - f.covariance().transpose()).cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace slvnav::filters
