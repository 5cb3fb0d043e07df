#include <slvnav_ins/error_model.hpp>

#include <unsupported/Eigen/MatrixFunctions>

namespace slvnav::ins {

NoiseVector noise_psd(const ErrorModelParams& p) {
  NoiseVector q;
  q.segment<3>(noise::kGyroWhite).setConstant(p.q_g);
  q.segment<3>(noise::kGyroMarkov).setConstant(p.q_r);
  q.segment<3>(noise::kAccelMarkov).setConstant(p.q_a);
  q.segment<3>(noise::kAccelWhite).setConstant(p.q_va);
  return q;
}

ErrorMatrix system_matrix(const ErrorModelParams& p, const Mat3& C_bw, const Vec3& f_w) {
  ErrorMatrix F = ErrorMatrix::Zero();
  const Mat3 omega_x = skew(p.omega_ie_w);
  // F_N, eq 23 (docs/math.md §4): Earth-fixed world, so omega_iw = omega_ie and -2[omega x] is the Coriolis term.
  F.block<3, 3>(err::kAtt, err::kAtt) = -omega_x;
  F.block<3, 3>(err::kVel, err::kAtt) = -skew(f_w);
  F.block<3, 3>(err::kVel, err::kVel) = -2.0 * omega_x;
  F(err::kVel + 2, err::kPos + 2) = p.gravity_gradient;  // delta-g / height coupling, omitted by the paper
  F.block<3, 3>(err::kPos, err::kVel) = Mat3::Identity();
  // F_S, eq 24.
  F.block<3, 3>(err::kAtt, err::kGyroBias) = C_bw;
  F.block<3, 3>(err::kAtt, err::kGyroMarkov) = C_bw;
  F.block<3, 3>(err::kVel, err::kAccelMarkov) = C_bw;
  // F_M, eq 25.
  F.block<3, 3>(err::kGyroMarkov, err::kGyroMarkov) = -Mat3::Identity() / p.tau_g;
  F.block<3, 3>(err::kAccelMarkov, err::kAccelMarkov) = -Mat3::Identity() / p.tau_a;
  return F;
}

NoiseInput noise_input(const Mat3& C_bw) {
  NoiseInput G = NoiseInput::Zero();
  G.block<3, 3>(err::kAtt, noise::kGyroWhite) = C_bw;                        // eq 27 rows 1-3
  G.block<3, 3>(err::kGyroMarkov, noise::kGyroMarkov) = Mat3::Identity();    // eq 27 rows 13-15
  G.block<3, 3>(err::kAccelMarkov, noise::kAccelMarkov) = Mat3::Identity();  // eq 27 rows 16-18
  G.block<3, 3>(err::kVel, noise::kAccelWhite) = C_bw;                       // docs/math.md §4 note
  return G;
}

ErrorMatrix continuous_noise(const ErrorModelParams& p, const Mat3& C_bw) {
  const NoiseInput G = noise_input(C_bw);
  return G * noise_psd(p).asDiagonal() * G.transpose();
}

ErrorMatrix transition_expm(const ErrorMatrix& F, double T) {
  const ErrorMatrix FT = F * T;
  return FT.exp();
}

NoiseInput gamma_paper(const ErrorMatrix& F, const NoiseInput& G, double T) {
  // sum_{n>=1} X^{n-1}/n! = I + X/2 (I + X/3 (I + ...)), X = F T. Find the number of terms first, then Horner.
  const ErrorMatrix X = F * T;
  const double x_norm = X.lpNorm<Eigen::Infinity>();
  int terms = 1;
  double term = 1.0;
  while (terms < 60) {
    term *= x_norm / static_cast<double>(terms + 1);
    if (term < 1e-17) break;
    ++terms;
  }
  NoiseInput Y = G;
  for (int n = terms; n >= 1; --n) Y = G + (X * Y) / static_cast<double>(n + 1);
  // The loop leaves Y = G + X/2 (G + X/3 (...)) = [sum_{n>=1} X^{n-1}/n!] G.
  return Y * T;
}

ErrorMatrix qd_paper(const ErrorMatrix& F, const NoiseInput& G, const NoiseVector& q, double T) {
  const NoiseInput Gamma = gamma_paper(F, G, T);
  return Gamma * (q / T).asDiagonal() * Gamma.transpose();
}

void van_loan(const ErrorMatrix& F, const ErrorMatrix& Qc, double T, ErrorMatrix& Phi, ErrorMatrix& Qd) {
  Eigen::Matrix<double, 2 * kErrorDim, 2 * kErrorDim> M = Eigen::Matrix<double, 2 * kErrorDim, 2 * kErrorDim>::Zero();
  M.topLeftCorner<kErrorDim, kErrorDim>() = -F * T;
  M.topRightCorner<kErrorDim, kErrorDim>() = Qc * T;
  M.bottomRightCorner<kErrorDim, kErrorDim>() = F.transpose() * T;
  const Eigen::Matrix<double, 2 * kErrorDim, 2 * kErrorDim> E = M.exp();
  Phi = E.bottomRightCorner<kErrorDim, kErrorDim>().transpose();
  Qd = Phi * E.topRightCorner<kErrorDim, kErrorDim>();
  Qd = 0.5 * (Qd + Qd.transpose()).eval();
}

}  // namespace slvnav::ins
