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

namespace {

// The fifteen 3x3 blocks of PhiBlocks in one array, so that powers of F can be combined generically.
constexpr int kBlocks = 15;
Mat3 PhiBlocks::* const kMembers[kBlocks] = {&PhiBlocks::aa, &PhiBlocks::ab, &PhiBlocks::ar, &PhiBlocks::va,
                                             &PhiBlocks::vv, &PhiBlocks::vp, &PhiBlocks::vb, &PhiBlocks::vr,
                                             &PhiBlocks::vn, &PhiBlocks::pa, &PhiBlocks::pv, &PhiBlocks::pp,
                                             &PhiBlocks::pb, &PhiBlocks::pr, &PhiBlocks::pn};

}  // namespace

void TransitionAccumulator::taylor_phi_pair(const Mat3& C, const Vec3& f_w, double tau1, double tau2,
                                            PhiBlocks& X1, PhiBlocks* X2) const {
  // Block powers of F (eqs 22-25) to fourth order, computed once and evaluated at two step lengths; see the
  // header for what the truncation drops. F1..F4 hold the blocks of F^n (row dP of F^n is row dv of F^(n-1)).
  const Mat3 I = Mat3::Identity();
  const Mat3 Z = Mat3::Zero();
  const Mat3 A = -skew(params_.omega_ie_w);
  const Mat3 S = -skew(f_w);
  Mat3 K = Mat3::Zero();
  K(2, 2) = params_.gravity_gradient;
  const double bg = 1.0 / params_.tau_g;
  const double ba = 1.0 / params_.tau_a;

  const Mat3 A2 = A * A;
  const Mat3 A3 = A2 * A;
  const Mat3 AC = A * C;
  const Mat3 A2C = A * AC;
  const Mat3 A3C = A * A2C;
  const Mat3 SC = S * C;
  const Mat3 P10 = S * A + 2.0 * A * S;          // F^2 (dv, phi)
  const Mat3 P11 = 4.0 * A2 + K;                 // F^2 (dv, dv)
  const Mat3 P12 = 2.0 * A * K;                  // F^2 (dv, dP)
  const Mat3 P15 = 2.0 * AC - ba * C;            // F^2 (dv, nabla)
  const Mat3 Q04 = A2C - bg * AC + bg * bg * C;  // F^3 (phi, eps_r)
  const Mat3 R10 = P10 * A + P11 * S;            // F^3 row dv
  const Mat3 R11 = 2.0 * P11 * A + P12;
  const Mat3 R12 = P11 * K;
  const Mat3 R13 = P10 * C;
  const Mat3 R14 = R13 - bg * SC;
  const Mat3 R15 = P11 * C - ba * P15;

  // Order: aa ab ar | va vv vp vb vr vn | pa pv pp pb pr pn.
  const Mat3 F1[kBlocks] = {A, C, C, S, 2.0 * A, K, Z, Z, C, Z, I, Z, Z, Z, Z};
  const Mat3 F2[kBlocks] = {A2, AC, AC - bg * C, P10, P11, P12, SC, SC, P15, S, 2.0 * A, K, Z, Z, C};
  const Mat3 F3[kBlocks] = {A3, A2C, Q04, R10, R11, R12, R13, R14, R15, P10, P11, P12, SC, SC, P15};
  const Mat3 F4[kBlocks] = {A3 * A, A3C, A3C - bg * Q04, R10 * A + R11 * S, 2.0 * R11 * A + R12, R11 * K,
                            R10 * C, R10 * C - bg * R14, R11 * C - ba * R15, R10, R11, R12, R13, R14, R15};

  PhiBlocks* out[2] = {&X1, X2};
  const double taus[2] = {tau1, tau2};
  for (int k = 0; k < (X2 != nullptr ? 2 : 1); ++k) {
    const double tau = taus[k];
    const double t1 = tau, t2 = tau * tau / 2.0, t3 = t2 * tau / 3.0, t4 = t3 * tau / 4.0;
    PhiBlocks& X = *out[k];
    for (int b = 0; b < kBlocks; ++b) X.*kMembers[b] = t1 * F1[b] + t2 * F2[b] + t3 * F3[b] + t4 * F4[b];
    X.aa += I;
    X.vv += I;
    X.pp += I;
    X.dg = std::exp(-bg * tau);
    X.da = std::exp(-ba * tau);
  }
}

PhiBlocks TransitionAccumulator::taylor_phi(const Mat3& C, const Vec3& f_w, double tau) const {
  PhiBlocks X;
  taylor_phi_pair(C, f_w, tau, 0.0, X, nullptr);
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

  // + 2T/3 H Qc H^T from the noise columns of H = Phi(T/2): w_g via column phi, w_va via dv, w_r via eps_r, w_a
  // via nabla. Written out by blocks (18 3x3 products instead of a dense 15x12x15 product).
  const double wh = 2.0 * T / 3.0;
  const Mat3 g_aa = (wh * q_g) * H.aa, g_va = (wh * q_g) * H.va, g_pa = (wh * q_g) * H.pa;
  const Mat3 w_vv = (wh * q_va) * H.vv, w_pv = (wh * q_va) * H.pv;
  const Mat3 r_ar = (wh * q_r) * H.ar, r_vr = (wh * q_r) * H.vr, r_pr = (wh * q_r) * H.pr;
  const Mat3 a_vn = (wh * q_a) * H.vn, a_pn = (wh * q_a) * H.pn;
  const auto add_sym = [this](int bi, int bj, const Mat3& U) {
    Qd_.block<3, 3>(bi, bj) += U;
    if (bi != bj) Qd_.block<3, 3>(bj, bi) += U.transpose();
  };
  add_sym(0, 0, g_aa * H.aa.transpose() + r_ar * H.ar.transpose());
  add_sym(3, 0, g_va * H.aa.transpose() + r_vr * H.ar.transpose());
  add_sym(6, 0, g_pa * H.aa.transpose() + r_pr * H.ar.transpose());
  add_sym(3, 3, g_va * H.va.transpose() + w_vv * H.vv.transpose() + r_vr * H.vr.transpose() + a_vn * H.vn.transpose());
  add_sym(6, 3, g_pa * H.va.transpose() + w_pv * H.vv.transpose() + r_pr * H.vr.transpose() + a_pn * H.vn.transpose());
  add_sym(6, 6, g_pa * H.pa.transpose() + w_pv * H.pv.transpose() + r_pr * H.pr.transpose() + a_pn * H.pn.transpose());
  add_sym(kActR, 0, H.dg * r_ar.transpose());
  add_sym(kActR, 3, H.dg * r_vr.transpose());
  add_sym(kActR, 6, H.dg * r_pr.transpose());
  add_sym(kActN, 3, H.da * a_vn.transpose());
  add_sym(kActN, 6, H.da * a_pn.transpose());
  for (int i = 0; i < 3; ++i) {
    Qd_(kActR + i, kActR + i) += wh * q_r * H.dg * H.dg;
    Qd_(kActN + i, kActN + i) += wh * q_a * H.da * H.da;
  }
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
  PhiBlocks X, H;
  // Simpson's midpoint Phi(T/2) is needed only for the per-step Qd.
  taylor_phi_pair(lin.C_bw_mid, lin.f_w_mid, T, 0.5 * T, X, method_ == QdMethod::kVanLoan ? &H : nullptr);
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

  if (method_ == QdMethod::kVanLoan) propagate_qd(X, T, H);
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
