// The paper's 18-state INS error model (eqs 20-30) with docs/math.md §4's conventions and errata.
//
// Error state (nav_state.hpp): [phi dv dP eps_b eps_r nabla], world ENU for phi/dv/dP, body for the biases.
// phi: C_bw_est = (I + [phi x]) C_bw_true. The biases are residual sensor biases: the compensated reading is the
// true rate plus eps_b + eps_r (gyro) and the true specific force plus nabla (accelerometer).
//
// Continuous model: dx/dt = F x + G w, w = [w_g w_r w_a w_va] (12), white with PSDs q (diagonal):
//   w_g  gyro angle random walk into phi via C_bw (eq 27),          q_g  = ARW^2              (rad^2/s)
//   w_r  drives the gyro Markov bias eps_r (eq 27),                 q_r  = 2 sigma_r^2 / T_g  (rad^2/s^3)
//   w_a  drives the accelerometer Markov bias nabla (eq 27),        q_a  = 2 sigma_a^2 / T_a  (m^2/s^5)
//   w_va accelerometer white noise into dv via C_bw (not in the paper, docs/math.md §4 note; PSD 0 by default),
//        q_va = (noise density)^2 (m^2/s^3).
// The first nine columns of G are exactly the paper's 18x9 eq 27.
//
// Everything here is plain functions on dense matrices: the reference implementation (TV-E, Van Loan, the paper's
// discretisation). The hot path (per-IMU-step accumulation) is TransitionAccumulator, which exploits sparsity.
#pragma once

#include <slvnav/nav_state.hpp>

namespace slvnav::ins {

inline constexpr int kNoiseDim = 12;
namespace noise {
inline constexpr int kGyroWhite = 0;    ///< w_g, body, rad/sqrt(s)
inline constexpr int kGyroMarkov = 3;   ///< w_r, drives eps_r
inline constexpr int kAccelMarkov = 6;  ///< w_a, drives nabla
inline constexpr int kAccelWhite = 9;   ///< w_va, body, m/s^2/sqrt(Hz)
}  // namespace noise

using NoiseInput = Eigen::Matrix<double, kErrorDim, kNoiseDim>;
using NoiseVector = Eigen::Matrix<double, kNoiseDim, 1>;

/// Constants of the error model, all SI. Built by the propagator from its parameters.
struct ErrorModelParams {
  Vec3 omega_ie_w = Vec3::Zero();  ///< Earth rate in world ENU, rad/s (zero when earth_rate is off)
  double tau_g = 300.0;            ///< gyro Markov correlation time T_g, s (> 0)
  double tau_a = 300.0;            ///< accelerometer Markov correlation time T_a, s (> 0)
  /// d g_z / d z of the gravity model, 1/s^2 (+3.086e-6 for normal gravity). The paper omits this coupling
  /// (docs/math.md §4); it enters F only when the propagator enables gravity_height_coupling.
  double gravity_gradient = 0.0;
  double q_g = 0.0;   ///< rad^2/s
  double q_r = 0.0;   ///< rad^2/s^3
  double q_a = 0.0;   ///< m^2/s^5
  double q_va = 0.0;  ///< m^2/s^3
};

/// PSDs on the diagonal of E[w w^T] (order of kNoiseDim columns).
NoiseVector noise_psd(const ErrorModelParams& p);

/// F of eqs 22-25 (18x18) at attitude C_bw and specific force in world f_w = C_bw f_b (m/s^2).
ErrorMatrix system_matrix(const ErrorModelParams& p, const Mat3& C_bw, const Vec3& f_w);

/// G of eq 27 (first 9 columns) plus the accelerometer white-noise column block C_bw into dv.
NoiseInput noise_input(const Mat3& C_bw);

/// Continuous process noise G diag(q) G^T.
ErrorMatrix continuous_noise(const ErrorModelParams& p, const Mat3& C_bw);

/// Eq 29: Phi = expm(F T), by Pade scaling and squaring (Eigen's MatrixFunctions).
ErrorMatrix transition_expm(const ErrorMatrix& F, double T);

/// Corrected eq 30: Gamma = [sum_{n>=1} (F T)^{n-1} / n!] G T (= int_0^T e^{F s} ds G). Series summed to
/// convergence (relative 1e-17) with Horner's scheme.
NoiseInput gamma_paper(const ErrorMatrix& F, const NoiseInput& G, double T);

/// The paper's discretisation (docs/math.md §4 units pitfall): Q_d = Gamma (q / T) Gamma^T (zero-order hold).
ErrorMatrix qd_paper(const ErrorMatrix& F, const NoiseInput& G, const NoiseVector& q, double T);

/// Van Loan: expm([[-F, Qc], [0, F^T]] T) = [[., Phi^-1 Qd], [0, Phi^T]]; returns Phi and the exact Qd of the
/// continuous model with constant F over T (docs/math.md §10.5 prefers this).
void van_loan(const ErrorMatrix& F, const ErrorMatrix& Qc, double T, ErrorMatrix& Phi, ErrorMatrix& Qd);

}  // namespace slvnav::ins
