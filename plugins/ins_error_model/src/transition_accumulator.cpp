#include <slvnav_ins/transition_accumulator.hpp>

#include <cmath>

namespace slvnav::ins {
namespace {

// Offsets in the 15-state active space [phi dv dP eps_r nabla] that carries process noise.
constexpr int kActR = 9;
constexpr int kActN = 12;
// Full-state offset of each active 3-block.
constexpr int kActToFull[5] = {err::kAtt, err::kVel, err::kPos, err::kGyroMarkov, err::kAccelMarkov};

}  // namespace

void TransitionAccumulator::configure(const ErrorModelParams& params, QdMethod method) {
  params_ = params;
  method_ = method;
  reset(0);
}

void TransitionAccumulator::reset(Timestamp t) {
  t_from_ = t;
  t_to_ = t;
  steps_ = 0;
  Phi_.setIdentity();
  Qd_.setZero();
}

PhiBlocks TransitionAccumulator::taylor_phi(const Mat3& C, const Vec3& f_w, double tau) const {
  // Block powers of F (eqs 22-25) to fourth order; see the header for what the truncation drops.
  const Mat3 I = Mat3::Identity();
  const Mat3 A = -skew(params_.omega_ie_w);
  const Mat3 S = -skew(f_w);
  Mat3 K = Mat3::Zero();
  K(2, 2) = params_.gravity_gradient;
  const double bg = 1.0 / params_.tau_g;
  const double ba = 1.0 / params_.tau_a;

  // F^2 and F^3 rows phi, dv (Q*, R*: row phi / row dv of F^3; row dP of F^n is row dv of F^(n-1)).
  const Mat3 A2 = A * A;
  const Mat3 A3 = A2 * A;
  const Mat3 AC = A * C;
  const Mat3 A2C = A * AC;
  const Mat3 SC = S * C;
  const Mat3 P10 = S * A + 2.0 * A * S;  // F^2 (dv, phi)
  const Mat3 P11 = 4.0 * A2 + K;         // F^2 (dv, dv)
  const Mat3 P12 = 2.0 * A * K;          // F^2 (dv, dP)
  const Mat3 P15 = 2.0 * AC - ba * C;    // F^2 (dv, nabla)
  const Mat3 Q04 = A2C - bg * AC + bg * bg * C;  // F^3 (phi, eps_r)
  const Mat3 R10 = P10 * A + P11 * S;
  const Mat3 R11 = 2.0 * P11 * A + P12;
  const Mat3 R12 = P11 * K;
  const Mat3 R13 = P10 * C;
  const Mat3 R14 = R13 - bg * SC;
  const Mat3 R15 = P11 * C - ba * P15;

  const double t1 = tau, t2 = tau * tau / 2.0, t3 = t2 * tau / 3.0, t4 = t3 * tau / 4.0;
  PhiBlocks X;
  X.aa = I + t1 * A + t2 * A2 + t3 * A3 + t4 * (A3 * A);
  X.ab = t1 * C + t2 * AC + t3 * A2C + t4 * (A3 * C);
  X.ar = t1 * C + t2 * (AC - bg * C) + t3 * Q04 + t4 * (A3 * C - bg * Q04);

  X.va = t1 * S + t2 * P10 + t3 * R10 + t4 * (R10 * A + R11 * S);
  X.vv = I + t1 * 2.0 * A + t2 * P11 + t3 * R11 + t4 * (2.0 * R11 * A + R12);
  X.vp = t1 * K + t2 * P12 + t3 * R12 + t4 * (R11 * K);
  X.vb = t2 * SC + t3 * R13 + t4 * (R10 * C);
  X.vr = t2 * SC + t3 * R14 + t4 * (R10 * C - bg * R14);
  X.vn = t1 * C + t2 * P15 + t3 * R15 + t4 * (R11 * C - ba * R15);

  X.pa = t2 * S + t3 * P10 + t4 * R10;
  X.pv = t1 * I + t2 * 2.0 * A + t3 * P11 + t4 * R11;
  X.pp = I + t2 * K + t3 * P12 + t4 * R12;
  X.pb = t3 * SC + t4 * R13;
  X.pr = t3 * SC + t4 * R14;
  X.pn = t2 * C + t3 * P15 + t4 * R15;

  X.dg = std::exp(-bg * tau);
  X.da = std::exp(-ba * tau);
  return X;
}

void TransitionAccumulator::propagate_qd(const PhiBlocks& X, double T, const PhiBlocks& H) {
  const double q_g = params_.q_g, q_r = params_.q_r, q_a = params_.q_a, q_va = params_.q_va;

  // Simpson, with its end term folded in: Qd <- X (Qd + T/6 Qc) X^T + T/6 Qc + 2T/3 H Qc H^T.
  ActiveMatrix Q = Qd_;
  const double w0 = T / 6.0;
  for (int i = 0; i < 3; ++i) {
    Q(i, i) += w0 * q_g;
    Q(3 + i, 3 + i) += w0 * q_va;
    Q(kActR + i, kActR + i) += w0 * q_r;
    Q(kActN + i, kActN + i) += w0 * q_a;
  }

  // Rows phi, dv, dP of X on the active columns (the eps_b column meets zero rows of Qd).
  Eigen::Matrix<double, 9, 15> Xt = Eigen::Matrix<double, 9, 15>::Zero();
  Xt.block<3, 3>(0, 0) = X.aa;
  Xt.block<3, 3>(0, kActR) = X.ar;
  Xt.block<3, 3>(3, 0) = X.va;
  Xt.block<3, 3>(3, 3) = X.vv;
  Xt.block<3, 3>(3, 6) = X.vp;
  Xt.block<3, 3>(3, kActR) = X.vr;
  Xt.block<3, 3>(3, kActN) = X.vn;
  Xt.block<3, 3>(6, 0) = X.pa;
  Xt.block<3, 3>(6, 3) = X.pv;
  Xt.block<3, 3>(6, 6) = X.pp;
  Xt.block<3, 3>(6, kActR) = X.pr;
  Xt.block<3, 3>(6, kActN) = X.pn;

  const Eigen::Matrix<double, 9, 15> M = Xt * Q;
  Qd_.topLeftCorner<9, 9>().noalias() = M * Xt.transpose();
  Qd_.block<9, 3>(0, kActR) = X.dg * M.middleCols<3>(kActR);
  Qd_.block<9, 3>(0, kActN) = X.da * M.middleCols<3>(kActN);
  Qd_.block<3, 3>(kActR, kActR) = (X.dg * X.dg) * Q.block<3, 3>(kActR, kActR);
  Qd_.block<3, 3>(kActR, kActN) = (X.dg * X.da) * Q.block<3, 3>(kActR, kActN);
  Qd_.block<3, 3>(kActN, kActN) = (X.da * X.da) * Q.block<3, 3>(kActN, kActN);
  Qd_.bottomLeftCorner<6, 9>() = Qd_.topRightCorner<9, 6>().transpose();
  Qd_.block<3, 3>(kActN, kActR) = Qd_.block<3, 3>(kActR, kActN).transpose();

  // H Qc H^T from the noise columns of Phi(T/2): w_g via column phi, w_va via dv, w_r via eps_r, w_a via nabla.
  const double sg = std::sqrt(q_g), sva = std::sqrt(q_va), sr = std::sqrt(q_r), sa = std::sqrt(q_a);
  Eigen::Matrix<double, 15, 12> B = Eigen::Matrix<double, 15, 12>::Zero();
  B.block<3, 3>(0, 0) = sg * H.aa;
  B.block<3, 3>(3, 0) = sg * H.va;
  B.block<3, 3>(6, 0) = sg * H.pa;
  B.block<3, 3>(3, 3) = sva * H.vv;
  B.block<3, 3>(6, 3) = sva * H.pv;
  B.block<3, 3>(0, 6) = sr * H.ar;
  B.block<3, 3>(3, 6) = sr * H.vr;
  B.block<3, 3>(6, 6) = sr * H.pr;
  B.block<3, 3>(kActR, 6) = (sr * H.dg) * Mat3::Identity();
  B.block<3, 3>(3, 9) = sa * H.vn;
  B.block<3, 3>(6, 9) = sa * H.pn;
  B.block<3, 3>(kActN, 9) = (sa * H.da) * Mat3::Identity();
  Qd_.noalias() += (2.0 * T / 3.0) * (B * B.transpose());
  for (int i = 0; i < 3; ++i) {
    Qd_(i, i) += w0 * q_g;
    Qd_(3 + i, 3 + i) += w0 * q_va;
    Qd_(kActR + i, kActR + i) += w0 * q_r;
    Qd_(kActN + i, kActN + i) += w0 * q_a;
  }
}

void TransitionAccumulator::add_magnus_correction(const StepLinearization& lin, double T, PhiBlocks& X) const {
  // Fourth-order Magnus about the midpoint: Omega = F(t_mid) T - (T^3/12) [F(t_mid), F'(t_mid)] + O(T^5), with
  // F' T = F(end) - F(start). Without it the frozen-F step misses, e.g., -(T^3/12) dS/dt in the (dP, phi) block,
  // a per-step relative error of order omega T / 6. Only C_bw and f_w vary, so dF has blocks dC (phi,eps),
  // (dv,nabla) and dS = -[df_w x] (dv,phi); the commutator's non-zero blocks follow.
  const Mat3 A = -skew(params_.omega_ie_w);
  const Mat3 S = -skew(lin.f_w_mid);
  const Mat3& C = lin.C_bw_mid;
  const Mat3 dC = lin.C_bw_end - lin.C_bw_start;
  const Mat3 dS = -skew(lin.f_w_end - lin.f_w_start);
  const double w = -T * T / 12.0;
  const Mat3 AdC = A * dC;
  const Mat3 SdC = S * dC - dS * C;
  X.ab += w * AdC;
  X.ar += w * (AdC + dC / params_.tau_g);
  X.va += w * (2.0 * A * dS - dS * A);
  X.vb += w * SdC;
  X.vr += w * SdC;
  X.vn += w * (2.0 * AdC + dC / params_.tau_a);
  X.pa += w * dS;
  X.pn += w * dC;
}

void TransitionAccumulator::add_step(const StepLinearization& lin, Timestamp t_end) {
  const double T = lin.dt;
  PhiBlocks X = taylor_phi(lin.C_bw_mid, lin.f_w_mid, T);
  add_magnus_correction(lin, T, X);

  // Phi <- X Phi using X's block rows; the old rows are copied first because the update is in place.
  const Eigen::Matrix<double, 3, kErrorDim> Ra = Phi_.middleRows<3>(err::kAtt);
  const Eigen::Matrix<double, 3, kErrorDim> Rv = Phi_.middleRows<3>(err::kVel);
  const Eigen::Matrix<double, 3, kErrorDim> Rp = Phi_.middleRows<3>(err::kPos);
  const auto Rb = Phi_.middleRows<3>(err::kGyroBias);
  const auto Rr = Phi_.middleRows<3>(err::kGyroMarkov);
  const auto Rn = Phi_.middleRows<3>(err::kAccelMarkov);
  Phi_.middleRows<3>(err::kAtt).noalias() = X.aa * Ra + X.ab * Rb + X.ar * Rr;
  Phi_.middleRows<3>(err::kVel).noalias() = X.va * Ra + X.vv * Rv + X.vp * Rp + X.vb * Rb + X.vr * Rr + X.vn * Rn;
  Phi_.middleRows<3>(err::kPos).noalias() = X.pa * Ra + X.pv * Rv + X.pp * Rp + X.pb * Rb + X.pr * Rr + X.pn * Rn;
  Phi_.middleRows<3>(err::kGyroMarkov) *= X.dg;
  Phi_.middleRows<3>(err::kAccelMarkov) *= X.da;

  if (method_ == QdMethod::kVanLoan) {
    const PhiBlocks H = taylor_phi(lin.C_bw_mid, lin.f_w_mid, 0.5 * T);
    propagate_qd(X, T, H);
  }
  C_last_ = lin.C_bw_end;
  f_last_ = lin.f_w_end;
  t_to_ = t_end;
  ++steps_;
}

ErrorTransition TransitionAccumulator::peek() const {
  ErrorTransition out;
  out.t_from = t_from_;
  out.t_to = t_to_;
  out.Phi = Phi_;
  out.Qd.setZero();
  if (steps_ == 0) return out;
  // The per-step products leave rounding-level asymmetry; filters get an exactly symmetric Qd.
  if (method_ == QdMethod::kVanLoan) {
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j)
        out.Qd.block<3, 3>(kActToFull[i], kActToFull[j]) =
            0.5 * (Qd_.block<3, 3>(3 * i, 3 * j) + Qd_.block<3, 3>(3 * j, 3 * i).transpose());
  } else {
    const double T = to_seconds(t_to_ - t_from_);
    const ErrorMatrix F = system_matrix(params_, C_last_, f_last_);
    out.Qd = qd_paper(F, noise_input(C_last_), noise_psd(params_), T);
  }
  return out;
}

ErrorTransition TransitionAccumulator::take() {
  ErrorTransition out = peek();
  reset(t_to_);
  return out;
}

}  // namespace slvnav::ins
