// The test oracle of TransitionAccumulator (QdMethod::kVanLoan): the same per-step scheme written with dense
// 18x18 matrices built by system_matrix() and continuous_noise(), with none of the block structure the product
// code exploits. Used by tests/ins/test_transition_structure.cpp and bench_ins.cpp; not on any product path.
//
// Per IMU step of length T (transition_accumulator.hpp): F at the midpoint, dF = F(end) - F(start),
//   X  = sum_{n=0..4} (F T)^n / n! - (T^2/12) (F dF - dF F),  H = sum_{n=0..4} (F T/2)^n / n!,
//   Qd_k = (T/6) (Qc + 4 H Qc H^T + X Qc X^T),   Phi <- X Phi,   Qd <- X Qd X^T + Qd_k.
// The bias-row exponentials exp(-T/T_g) are the Taylor polynomial here; the difference, (T/T_g)^5/120, is below
// 1e-20 relative for any IMU step.
#pragma once

#include <slvnav_ins/error_model.hpp>
#include <slvnav_ins/mechanization.hpp>

namespace slvnav::ins::test {

class DenseTransitionReference {
 public:
  explicit DenseTransitionReference(const ErrorModelParams& params) : params_(params) {}

  void reset() {
    Phi_.setIdentity();
    Qd_.setZero();
  }

  void add_step(const StepLinearization& lin) {
    const double T = lin.dt;
    const ErrorMatrix F = system_matrix(params_, lin.C_bw_mid, lin.f_w_mid);
    const ErrorMatrix dF = system_matrix(params_, lin.C_bw_end, lin.f_w_end) -
                           system_matrix(params_, lin.C_bw_start, lin.f_w_start);
    const ErrorMatrix X = taylor(F, T) - (T * T / 12.0) * (F * dF - dF * F);
    const ErrorMatrix H = taylor(F, 0.5 * T);
    const ErrorMatrix Qc = continuous_noise(params_, lin.C_bw_mid);
    const ErrorMatrix Qd_k = (T / 6.0) * (Qc + 4.0 * H * Qc * H.transpose() + X * Qc * X.transpose());
    Phi_ = (X * Phi_).eval();
    Qd_ = (X * Qd_ * X.transpose() + Qd_k).eval();
  }

  const ErrorMatrix& Phi() const { return Phi_; }
  const ErrorMatrix& Qd() const { return Qd_; }

 private:
  static ErrorMatrix taylor(const ErrorMatrix& F, double tau) {
    const ErrorMatrix A = F * tau;
    ErrorMatrix term = ErrorMatrix::Identity();
    ErrorMatrix sum = term;
    for (int n = 1; n <= 4; ++n) {
      term = (term * A / static_cast<double>(n)).eval();
      sum += term;
    }
    return sum;
  }

  ErrorModelParams params_;
  ErrorMatrix Phi_ = ErrorMatrix::Identity();
  ErrorMatrix Qd_ = ErrorMatrix::Zero();
};

}  // namespace slvnav::ins::test
