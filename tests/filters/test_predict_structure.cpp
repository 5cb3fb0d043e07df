// ErrorStateFilter's structured algebra against its dense oracles, over whole 300 s flights with the
// ins_error_model transitions:
// - predict()'s structured time update (diagonal bias rows) against dense_predict_reference.hpp, with updates with
//   and without a clone, at every predict: relative Frobenius error <= 1e-12 on P and P_xc, P exactly symmetric.
//   Any Phi whose bias rows are not diagonal takes the dense path and matches the oracle bit for bit.
// - update()'s fixed-size regrouped Joseph form against dense_update_reference.hpp (the dense A P A^T + K U K^T), at
//   every update of 1..16 rows, 18-state and 24-state (clone), fixed and adapted U: relative error <= 1e-12 on P,
//   dx and the NIS, P exactly symmetric.
#include "dense_predict_reference.hpp"
#include "dense_update_reference.hpp"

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

// The ins_error_model over a 300 s flight (3000 intervals of 0.1 s, five IMU steps each) with a noisy manoeuvre;
// next() gives the transition of the next interval. correct() feeds an update's dx back, as the engine does.
class Flight {
 public:
  static constexpr int kIntervals = 3000;
  Flight() : gen_(21), a_(imu(0.0)) {
    ins::InsConfig c;
    c.gravity_height_coupling = true;
    c.accel_white = 50e-6 * 9.80665;
    EXPECT_TRUE(ins_.configure(c).is_ok());
    NavState x0;
    x0.C_bw = dcm_from_euler(0.1, -0.05, 0.7);
    x0.v_w = Vec3(1.0, -0.5, 0.2);
    x0.p_w = Vec3(0.0, 0.0, 10.0);
    EXPECT_TRUE(ins_.initialize(x0).is_ok());
  }
  ErrorMatrix initial_covariance() const { return ins_.initial_covariance(); }
  ErrorTransition next() {
    for (int s = 1; s <= 5; ++s) {
      const ImuSample b = imu((5 * k_ + s) * kDt);
      ins_.propagate(a_, b);
      a_ = b;
    }
    ++k_;
    return ins_.take_transition();
  }
  void correct(const ErrorVector& dx) { ins_.correct(dx); }
  std::mt19937& gen() { return gen_; }

 private:
  static constexpr double kDt = 0.02;
  ImuSample imu(double t) {
    std::normal_distribution<double> n(0.0, 1.0);
    ImuSample s;
    s.t = from_seconds(t);
    s.gyro = Vec3(0.3 * std::sin(1.1 * t), 0.2 * std::cos(0.7 * t), 0.1 + 0.5 * std::sin(0.3 * t));
    s.accel = Vec3(0.8 * std::sin(0.9 * t), -0.5 + 0.3 * std::cos(1.3 * t), 9.8 + 0.4 * std::sin(0.5 * t));
    for (int i = 0; i < 3; ++i) {
      s.gyro(i) += 0.01 * n(gen_);
      s.accel(i) += 0.05 * n(gen_);
    }
    return s;
  }
  ins::InsErrorModel ins_;
  std::mt19937 gen_;
  ImuSample a_;
  int k_ = 0;
};

TEST(FilterPredictStructure, MatchesDenseOracleOverAFlightWithClones) {
  Flight flight;
  ErrorStateFilter f = make_filter(flight.initial_covariance());
  std::normal_distribution<double> n(0.0, 1.0);
  std::mt19937& gen = flight.gen();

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

  double worst_p = 0.0, worst_xc = 0.0;
  for (int k = 0; k < Flight::kIntervals; ++k) {
    const ErrorTransition tr = flight.next();
    Snapshot ref(f);
    test::dense_predict_reference(tr, ref.P, &ref.P_xc);
    f.predict(tr);
    const AugMatrix Pa = f.augmented_covariance();
    worst_p = std::max(worst_p, relative_frobenius(f.covariance(), ref.P));
    worst_xc = std::max(worst_xc, (Pa.topRightCorner<kErrorDim, kCloneDim>() - ref.P_xc).norm() / ref.P_xc.norm());
    ASSERT_EQ((f.covariance() - f.covariance().transpose()).cwiseAbs().maxCoeff(), 0.0) << "interval " << k;

    for (int i = 0; i < 6; ++i) rel.z(i) = std::sqrt(rel.R(i, i)) * n(gen);
    ASSERT_TRUE(f.update(rel, dx).accepted) << "interval " << k;
    flight.correct(dx);
    if (k % 10 == 9) {
      height.z(0) = 0.1 * n(gen);
      ASSERT_TRUE(f.update(height, dx).accepted) << "interval " << k;
      flight.correct(dx);
    }
  }
  EXPECT_LE(worst_p, kTol);
  EXPECT_LE(worst_xc, kTol);
  RecordProperty("worst_p", scientific(worst_p));
  RecordProperty("worst_p_xc", scientific(worst_xc));
}

// update() against the dense oracle at every accepted update of a flight. Each interval brings one measurement of
// 1..16 rows (cycling, so every fixed-size path and the dynamic one run) with a random H over the navigation and
// bias states and a random diagonal R, through three filters driven by the same transitions:
//   plain:  kalman_filter (U = R), 18 states;
//   clone:  the same on the 24-state augmented covariance (H_clone random, re-cloned by a dim-0 request afterwards);
//   paper:  eq 44 with beta = 0.1 (U adapted; the oracle takes the U the filter kept), 18 states.
TEST(FilterUpdateStructure, MatchesDenseOracleOverAFlight) {
  Flight flight;
  const ErrorMatrix P0 = flight.initial_covariance();
  ErrorStateFilter plain = make_filter(P0), clone = make_filter(P0), paper;
  FilterConfig pc;
  pc.gate_probability = 1.0;
  pc.noise.beta.fill(0.1);
  pc.noise.mode = EstimatorMode::kPaper;
  ASSERT_TRUE(paper.configure(pc).is_ok());
  ASSERT_TRUE(paper.initialize(P0).is_ok());
  Linearization first;
  first.clone_after_update = true;
  ErrorVector dx;
  clone.update(first, dx);

  std::normal_distribution<double> n(0.0, 1.0);
  std::mt19937& gen = flight.gen();
  double worst_p = 0.0, worst_x = 0.0, worst_nis = 0.0;
  int compared = 0;
  const auto check = [&](ErrorStateFilter& f, const Linearization& lin, int k) {
    const bool aug = lin.uses_clone;
    const int m = lin.dim;
    const UpdateResult r = [&] {
      if (aug) {
        AugMatrix P = f.augmented_covariance();
        const UpdateResult res = f.update(lin, dx);
        if (!res.accepted) return res;
        test::DenseJacobian<kAugDim> H(m, kAugDim);
        H << lin.H.topRows(m), lin.H_clone.topRows(m);
        Eigen::Matrix<double, kAugDim, 1> x;
        double nis = 0.0;
        const test::DenseMeasMatrix U = lin.R.topLeftCorner(m, m);
        EXPECT_TRUE(test::dense_update_reference<kAugDim>(P, H, U, lin.z.head(m), x, nis));
        const AugMatrix Pf = f.augmented_covariance();
        worst_p = std::max(worst_p, (Pf - P).norm() / P.norm());
        worst_x = std::max(worst_x, (dx - x.head<kErrorDim>()).norm() / x.head<kErrorDim>().norm());
        worst_nis = std::max(worst_nis, std::abs(res.nis - nis) / nis);
        EXPECT_EQ((Pf - Pf.transpose()).cwiseAbs().maxCoeff(), 0.0) << "interval " << k;
        return res;
      }
      ErrorMatrix P = f.covariance();
      const UpdateResult res = f.update(lin, dx);
      if (!res.accepted) return res;
      const MeasMatrix* adapted = f.adapted_noise(lin.source, m);
      const test::DenseMeasMatrix U =
          adapted != nullptr ? adapted->topLeftCorner(m, m) : lin.R.topLeftCorner(m, m);
      ErrorVector x;
      double nis = 0.0;
      EXPECT_TRUE(test::dense_update_reference<kErrorDim>(P, lin.H.topRows(m), U, lin.z.head(m), x, nis));
      worst_p = std::max(worst_p, relative_frobenius(f.covariance(), P));
      worst_x = std::max(worst_x, (dx - x).norm() / x.norm());
      worst_nis = std::max(worst_nis, std::abs(res.nis - nis) / nis);
      EXPECT_EQ((f.covariance() - f.covariance().transpose()).cwiseAbs().maxCoeff(), 0.0) << "interval " << k;
      return res;
    }();
    ++compared;
    return r.accepted;
  };

  for (int k = 0; k < Flight::kIntervals; ++k) {
    const ErrorTransition tr = flight.next();
    plain.predict(tr);
    clone.predict(tr);
    paper.predict(tr);
    Linearization lin;
    lin.dim = 1 + k % kMaxMeasDim;
    // Every third interval H has the paper's relative pose's pattern, nonzero in the attitude and position columns
    // only: the update then leaves P's other columns out (column_product<true>), which must change nothing.
    const bool sparse = k % 3 == 2;
    for (int i = 0; i < lin.dim; ++i) {
      for (int j = 0; j < kErrorDim; ++j) {
        const bool kept = !sparse || j < err::kVel || (j >= err::kPos && j < err::kPos + 3);
        lin.H(i, j) = kept ? (j < err::kGyroBias ? 1.0 : 0.1) * n(gen) : 0.0;
      }
      for (int j = 0; j < kCloneDim; ++j) lin.H_clone(i, j) = n(gen);
      lin.R(i, i) = 1e-4 * (1.0 + 99.0 * std::abs(n(gen)));
      lin.z(i) = 0.01 * n(gen);
    }
    EXPECT_TRUE(check(plain, lin, k)) << "plain, interval " << k;
    // The plain filter's dx corrects the nominal state; the others see the same transitions (their own estimates
    // are of no interest here, only the algebra of each update).
    flight.correct(dx);
    EXPECT_TRUE(check(paper, lin, k)) << "paper, interval " << k;
    lin.uses_clone = true;
    EXPECT_TRUE(check(clone, lin, k)) << "clone, interval " << k;
    clone.update(first, dx);
  }
  EXPECT_EQ(compared, 3 * Flight::kIntervals);
  EXPECT_LE(worst_p, kTol);
  EXPECT_LE(worst_x, kTol);
  EXPECT_LE(worst_nis, kTol);
  RecordProperty("worst_p", scientific(worst_p));
  RecordProperty("worst_dx", scientific(worst_x));
  RecordProperty("worst_nis", scientific(worst_nis));
  std::printf("update vs dense oracle over %d updates: worst relative P %s, dx %s, NIS %s\n", compared,
              scientific(worst_p).c_str(), scientific(worst_x).c_str(), scientific(worst_nis).c_str());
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
