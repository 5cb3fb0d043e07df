// TransitionAccumulator's block-structured Phi and Q_d accumulation against its dense oracle
// (dense_transition_reference.hpp: the same scheme with 18x18 products) over a whole 300 s flight at 50 Hz, step
// by step: relative Frobenius error <= 1e-12 on Phi and Qd, Qd exactly symmetric, no fill outside the pattern.
#include "dense_transition_reference.hpp"
#include "ins_test_util.hpp"

#include <slvnav_ins/ins_propagator.hpp>
#include <slvnav_ins/transition_accumulator.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>

namespace slvnav::ins {
namespace {

using test::DenseTransitionReference;

constexpr double kRate = 50.0;     // Hz, the paper scenario's IMU rate
constexpr double kFlight = 300.0;  // s, the paper's flight
constexpr double kTol = 1e-12;

std::string scientific(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

double relative_frobenius(const ErrorMatrix& A, const ErrorMatrix& ref) { return (A - ref).norm() / ref.norm(); }

// |A_ij - B_ij| / sqrt(B_ii B_jj): the error on the scale of each entry's correlation, so that the small blocks
// (biases, their cross terms) are held as tightly as the large ones that dominate the Frobenius norm.
double max_normalised_difference(const ErrorMatrix& A, const ErrorMatrix& B) {
  double worst = 0.0;
  for (int i = 0; i < kErrorDim; ++i)
    for (int j = 0; j < kErrorDim; ++j) {
      const double scale = std::sqrt(B(i, i) * B(j, j));
      if (scale > 0.0) worst = std::max(worst, std::abs(A(i, j) - B(i, j)) / scale);
    }
  return worst;
}

// A manoeuvring flight with sensor-like noise on top (0.01 rad/s, 0.05 m/s^2 per sample): realistic magnitudes
// of rate and specific force, and F changing within and between steps as on real data.
class NoisyFlight {
 public:
  explicit NoisyFlight(unsigned seed) : gen_(seed) {}
  ImuSample at(double t) {
    ImuSample s = test::manoeuvre_imu(t);
    for (int i = 0; i < 3; ++i) {
      s.gyro(i) += 0.01 * n_(gen_);
      s.accel(i) += 0.05 * n_(gen_);
    }
    return s;
  }

 private:
  std::mt19937 gen_;
  std::normal_distribution<double> n_{0.0, 1.0};
};

struct Worst {
  double phi = 0.0, qd = 0.0, qd_normalised = 0.0;
  int compared = 0;
};

// Drives the mechanization over the flight and feeds every step to both accumulations; they are compared after
// every step. `steps_per_take` > 0 takes (and resets) the transition at that interval, as the filter does; 0 keeps
// one accumulation over the whole flight.
Worst run_flight(const InsConfig& c, QdMethod method, int steps_per_take, unsigned seed) {
  const ErrorModelParams p = c.error_model();
  const MechanizationConfig mech = c.mechanization();
  TransitionAccumulator acc;
  acc.configure(p, method);
  DenseTransitionReference ref(p);
  NavState x;
  x.C_bw = dcm_from_euler(0.1, -0.05, 0.7);
  x.v_w = Vec3(1.0, -0.5, 0.2);
  x.p_w = Vec3(0.0, 0.0, 10.0);
  NoisyFlight flight(seed);
  const double dt = 1.0 / kRate;
  const int steps = static_cast<int>(kFlight * kRate);
  ImuSample a = flight.at(0.0);
  Worst w;
  for (int k = 1; k <= steps; ++k) {
    const ImuSample b = flight.at(k * dt);
    StepLinearization lin;
    strapdown_step(mech, a, b, x, lin);
    acc.add_step(lin, b.t);
    ref.add_step(lin);
    a = b;
    // As InsErrorModel does: without it C_bw leaves SO(3) by ~1e-12 over the flight, and the oracle's
    // C_bw q C_bw^T then differs from the q I that the structured code uses by that much.
    if (k % 100 == 0) x.C_bw = orthonormalize(x.C_bw);

    const ErrorTransition tr = acc.peek();
    w.phi = std::max(w.phi, relative_frobenius(tr.Phi, ref.Phi()));
    for (int i = 0; i < kErrorDim; ++i)
      for (int j = 0; j < kErrorDim; ++j) {
        // The structured code creates no fill: where the dense oracle has an exact zero, so does it.
        if (ref.Phi()(i, j) == 0.0) {
          EXPECT_EQ(tr.Phi(i, j), 0.0) << "Phi fill at " << i << "," << j << " step " << k;
        }
        if (method == QdMethod::kVanLoan && ref.Qd()(i, j) == 0.0) {
          EXPECT_EQ(tr.Qd(i, j), 0.0) << "Qd fill at " << i << "," << j << " step " << k;
        }
      }
    if (method == QdMethod::kVanLoan) {
      w.qd = std::max(w.qd, relative_frobenius(tr.Qd, ref.Qd()));
      w.qd_normalised = std::max(w.qd_normalised, max_normalised_difference(tr.Qd, ref.Qd()));
      EXPECT_EQ((tr.Qd - tr.Qd.transpose()).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
    }
    ++w.compared;
    if (steps_per_take > 0 && k % steps_per_take == 0) {
      (void)acc.take();
      ref.reset();
    }
  }
  return w;
}

InsConfig all_inputs_config() {
  InsConfig c;
  c.gravity_height_coupling = true;  // the (dv, dP) block of F is non-zero
  c.accel_white = 50e-6 * 9.80665;   // all four noise inputs active
  return c;
}

TEST(InsTransitionStructure, MatchesDenseOracleAtFilterIntervalsOverTheFlight) {
  for (const InsConfig& c : {InsConfig{}, all_inputs_config()}) {
    SCOPED_TRACE(c.gravity_height_coupling ? "all inputs" : "paper defaults");
    const Worst w = run_flight(c, QdMethod::kVanLoan, 5, 11);  // 10 Hz updates on 50 Hz IMU
    EXPECT_EQ(w.compared, static_cast<int>(kFlight * kRate));
    EXPECT_LE(w.phi, kTol);
    EXPECT_LE(w.qd, kTol);
    EXPECT_LE(w.qd_normalised, kTol);
    RecordProperty("worst_phi", scientific(w.phi));
    RecordProperty("worst_qd", scientific(w.qd));
  }
}

TEST(InsTransitionStructure, MatchesDenseOracleInOneAccumulationOverTheWholeFlight) {
  // 15000 steps without a take: Phi reaches hundreds of metres per radian and Qd spans 20 orders of magnitude;
  // the structured products must not drift from the dense ones.
  const Worst w = run_flight(all_inputs_config(), QdMethod::kVanLoan, 0, 12);
  EXPECT_LE(w.phi, kTol);
  EXPECT_LE(w.qd, kTol);
  EXPECT_LE(w.qd_normalised, kTol);
}

TEST(InsTransitionStructure, PaperMethodPhiMatchesDenseOracle) {
  // qd_method = paper accumulates Phi the same way (its Qd is the dense eq 30 at take time, nothing per step).
  const Worst w = run_flight(all_inputs_config(), QdMethod::kPaper, 5, 13);
  EXPECT_LE(w.phi, kTol);
}

// The oracle itself is the scheme that InsTransition.AccumulationMatchesFineVanLoan* (test_propagator.cpp) hold
// against a fine Van Loan reference through the product code; agreement here to 1e-12 carries that over.

}  // namespace
}  // namespace slvnav::ins
