// TransitionAccumulator against the copy of its previous block arithmetic (block_transition_oracle.hpp) over whole
// 300 s flights of the noisy test manoeuvre with all four noise inputs and the gravity-height coupling on: every
// 3x3 block of Phi and Qd, after every IMU step, within 1e-12 relative (Frobenius norm of the block; a block the
// oracle holds at exactly zero must be exactly zero). Per step at 50 Hz with 10 Hz takes, one accumulation over the
// whole flight, 200 Hz grouped into 20 ms (and steps of varying length, so that a cached step length is missed
// and refilled), the paper's Qd method. Today every block is equal bit for bit, and the test holds that too.
#include "block_transition_oracle.hpp"
#include "ins_test_util.hpp"

#include <slvnav_ins/ins_propagator.hpp>
#include <slvnav_ins/transition_accumulator.hpp>

#include <gtest/gtest.h>

#include <random>
#include <string>

namespace slvnav::ins {
namespace {

constexpr double kFlight = 300.0;  // s
constexpr double kTol = 1e-12;

struct Agreement {
  double worst = 0.0;      // worst relative block error over Phi and Qd, all steps
  long blocks = 0;         // blocks compared
  long bit_identical = 0;  // of which equal coefficient for coefficient
  int steps = 0;
};

// Compares every 3x3 block of a against the oracle's b; `what` names the matrix in failure messages.
void compare_blocks(const ErrorMatrix& a, const ErrorMatrix& b, const char* what, int step, Agreement& agreement) {
  for (int r = 0; r < kErrorDim; r += 3)
    for (int c = 0; c < kErrorDim; c += 3) {
      const Mat3 x = a.block<3, 3>(r, c), y = b.block<3, 3>(r, c);
      ++agreement.blocks;
      if (x == y) {
        ++agreement.bit_identical;
        continue;
      }
      const double ref = y.norm();
      ASSERT_GT(ref, 0.0) << what << " block (" << r << "," << c << ") step " << step
                          << ": the oracle's block is zero, the product code's is not";
      const double rel = (x - y).norm() / ref;
      agreement.worst = std::max(agreement.worst, rel);
      ASSERT_LE(rel, kTol) << what << " block (" << r << "," << c << ") step " << step;
    }
}

struct Flight {
  double rate = 50.0;                  // Hz
  int steps_per_take = 5;              // 0: one accumulation over the whole flight
  double linearization_interval = 0.0;
  QdMethod method = QdMethod::kVanLoan;
  bool jitter = false;                 // vary the step length (+-10 %, fresh every step)
  unsigned seed = 1;
};

Agreement run(const Flight& f) {
  InsConfig c;
  c.gravity_height_coupling = true;  // the (dv, dP) block of F is non-zero
  c.accel_white = 50e-6 * 9.80665;   // all four noise inputs active
  const ErrorModelParams p = c.error_model();
  const MechanizationConfig mech = c.mechanization();
  TransitionAccumulator acc;
  acc.configure(p, f.method, f.linearization_interval);
  test::oracle::TransitionAccumulator ref;
  ref.configure(p, f.method, f.linearization_interval);

  std::mt19937 gen(f.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  const auto sample = [&](double t) {
    ImuSample s = test::manoeuvre_imu(t);
    for (int i = 0; i < 3; ++i) {
      s.gyro(i) += 0.01 * noise(gen);
      s.accel(i) += 0.05 * noise(gen);
    }
    return s;
  };
  NavState x;
  x.C_bw = dcm_from_euler(0.1, -0.05, 0.7);
  x.v_w = Vec3(1.0, -0.5, 0.2);
  x.p_w = Vec3(0.0, 0.0, 10.0);
  const double dt = 1.0 / f.rate;
  double t = 0.0;
  ImuSample a = sample(t);
  Agreement agreement;
  for (int k = 1; t < kFlight; ++k) {
    t += f.jitter ? dt * (1.0 + jitter(gen)) : dt;
    const ImuSample b = sample(t);
    StepLinearization lin;
    strapdown_step(mech, a, b, x, lin);
    acc.add_step(lin, b.t);
    ref.add_step(lin, b.t);
    a = b;
    if (k % 100 == 0) x.C_bw = orthonormalize(x.C_bw);
    const bool take = f.steps_per_take > 0 && k % f.steps_per_take == 0;
    const ErrorTransition got = take ? acc.take() : acc.peek();
    const ErrorTransition want = take ? ref.take() : ref.peek();
    EXPECT_EQ(got.t_from, want.t_from);
    EXPECT_EQ(got.t_to, want.t_to);
    compare_blocks(got.Phi, want.Phi, "Phi", k, agreement);
    compare_blocks(got.Qd, want.Qd, "Qd", k, agreement);
    if (testing::Test::HasFatalFailure()) return agreement;
    ++agreement.steps;
  }
  return agreement;
}

void report(const Agreement& a, const Flight& f) {
  EXPECT_GE(a.steps, static_cast<int>(kFlight * f.rate * (f.jitter ? 0.85 : 1.0)));
  // The restructuring kept Eigen's order of every sum (the left-out terms are exact zeros), so the product code
  // is the oracle's arithmetic bit for bit, and the output digests stand. The 1e-12 bound alone would let a
  // wrong term of relative size 1e-13 through: a dropped gravity-gradient term in the (dP, dP) block stays
  // below it for the first 3000 steps. A change that reorders sums on purpose replaces this check by the bound
  // and regenerates the digests (plugin README, "Transition").
  EXPECT_EQ(a.bit_identical, a.blocks) << "worst relative block difference " << a.worst;
  testing::Test::RecordProperty("worst_relative", std::to_string(a.worst));
  testing::Test::RecordProperty("bit_identical_blocks",
                                std::to_string(a.bit_identical) + " of " + std::to_string(a.blocks));
}

TEST(InsTransitionOracle, PerStepAt50HzWithTakesAt10Hz) {
  Flight f;
  const Agreement a = run(f);
  report(a, f);
}

TEST(InsTransitionOracle, OneAccumulationOverTheWholeFlight) {
  Flight f;
  f.steps_per_take = 0;
  f.seed = 2;
  const Agreement a = run(f);
  report(a, f);
}

TEST(InsTransitionOracle, GroupsOf20msAt200Hz) {
  Flight f;
  f.rate = 200.0;
  f.steps_per_take = 10;
  f.linearization_interval = 0.02;
  f.seed = 3;
  const Agreement a = run(f);
  report(a, f);
}

TEST(InsTransitionOracle, VaryingStepLengths) {
  // Every step length differs: a per-length cache must never serve a stale entry.
  Flight f;
  f.jitter = true;
  f.seed = 4;
  const Agreement a = run(f);
  report(a, f);
}

TEST(InsTransitionOracle, PaperQdMethod) {
  Flight f;
  f.method = QdMethod::kPaper;
  f.seed = 5;
  const Agreement a = run(f);
  report(a, f);
}

}  // namespace
}  // namespace slvnav::ins
