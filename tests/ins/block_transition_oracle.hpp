// The test oracle of TransitionAccumulator's block arithmetic: a verbatim copy (namespace and inline aside) of the
// block-structured code as it stood before the per-step work was restructured (commit fd1edd0,
// plugins/ins_error_model/src/transition_accumulator.cpp). Its arithmetic is the one the output digests were
// recorded with, so tests/ins/test_transition_speedup_oracle.cpp holds the product code to it block by block over
// whole flights. Not on any product path; do not "optimise" it.
#pragma once

#include <slvnav_ins/error_model.hpp>
#include <slvnav_ins/mechanization.hpp>
#include <slvnav_ins/transition_accumulator.hpp>  // QdMethod

#include <cmath>

namespace slvnav::ins::test::oracle {

/// Non-zero 3x3 blocks of a matrix with the pattern of expm(F): rows phi, dv, dP (the bias rows are diagonal).
struct PhiBlocks {
  // row phi: columns phi, eps_b, eps_r
  Mat3 aa, ab, ar;
  // row dv: columns phi, dv, dP, eps_b, eps_r, nabla
  Mat3 va, vv, vp, vb, vr, vn;
  // row dP
  Mat3 pa, pv, pp, pb, pr, pn;
  double dg = 1.0;  ///< eps_r diagonal
  double da = 1.0;  ///< nabla diagonal

  /// The identity transition (diagonal blocks I, all others zero).
  static PhiBlocks identity();
  /// The 18x18 matrix (row eps_b is I).
  ErrorMatrix matrix() const;
};

/// The accumulated Qd over [phi dv dP eps_r nabla] by its non-zero 3x3 blocks (upper triangle; the pattern is
/// explained in the file comment). Units: those of the error states squared (rad^2, m^2/s^2, ...).
struct QdBlocks {
  Mat3 aa, av, ap, vv, vp, pp;  ///< among phi, dv, dP (aa, vv, pp symmetric up to rounding)
  Mat3 ar, vr, pr;              ///< (phi|dv|dP, eps_r)
  Mat3 vn, pn;                  ///< (dv|dP, nabla); (phi, nabla) is zero
  double rr = 0.0;              ///< (eps_r, eps_r) = rr I
  double nn = 0.0;              ///< (nabla, nabla) = nn I; (eps_r, nabla) is zero

  static QdBlocks zero();
};

class TransitionAccumulator {
 public:
  /// linearization_interval (s): 0 linearises every IMU step; > 0 groups consecutive steps until their length
  /// reaches it (or the transition is taken) and linearises each group once (header comment, "Groups").
  void configure(const ErrorModelParams& params, QdMethod method, double linearization_interval = 0.0);
  /// Starts an empty accumulation at time t (Phi = I, Qd = 0).
  void reset(Timestamp t);
  /// Adds one mechanization step ending at t_end.
  void add_step(const StepLinearization& lin, Timestamp t_end);
  /// The accumulated transition since the last reset; resets (starting at the returned t_to).
  ErrorTransition take();
  /// The accumulated transition without resetting.
  ErrorTransition peek() const;

  int steps() const { return steps_; }

  /// Phi_k(tau) = sum_{n<=4} (F tau)^n / n! for F at (C_bw, f_w); exposed for tests.
  PhiBlocks taylor_phi(const Mat3& C_bw, const Vec3& f_w, double tau) const;

 private:
  void propagate_qd(const PhiBlocks& X, double T, const PhiBlocks& X_half);
  /// Phi(tau1) into X1 and, when X2 is not null, Phi(tau2) into X2, sharing the block powers of F.
  void taylor_phi_pair(const Mat3& C_bw, const Vec3& f_w, double tau1, double tau2, PhiBlocks& X1,
                       PhiBlocks* X2) const;
  void add_magnus_correction(const StepLinearization& lin, double T, PhiBlocks& X) const;
  /// Phi_k and Qd_k of one step (or group) of length lin.dt, composed into the accumulation.
  void integrate(const StepLinearization& lin);
  /// Integrates the open group, if any.
  void flush_group();

  ErrorModelParams params_;
  QdMethod method_ = QdMethod::kVanLoan;
  double linearization_interval_ = 0.0;  ///< s; 0 = every step
  StepLinearization group_;  ///< the open group: dt, first start, last end, midpoint sums weighted by dt (one step: as given)
  int group_steps_ = 0;
  Timestamp t_from_ = 0;
  Timestamp t_to_ = 0;
  int steps_ = 0;
  PhiBlocks Phi_ = PhiBlocks::identity();
  QdBlocks Qd_ = QdBlocks::zero();  ///< over [phi dv dP eps_r nabla]
  Mat3 C_last_ = Mat3::Identity();  ///< end-of-interval linearisation point (paper method)
  Vec3 f_last_ = Vec3::Zero();
};


inline PhiBlocks PhiBlocks::identity() {
  PhiBlocks X;
  for (Mat3* b : {&X.ab, &X.ar, &X.va, &X.vp, &X.vb, &X.vr, &X.vn, &X.pa, &X.pv, &X.pb, &X.pr, &X.pn}) b->setZero();
  X.aa.setIdentity();
  X.vv.setIdentity();
  X.pp.setIdentity();
  X.dg = 1.0;
  X.da = 1.0;
  return X;
}

inline ErrorMatrix PhiBlocks::matrix() const {
  ErrorMatrix Phi = ErrorMatrix::Zero();
  const auto put = [&Phi](int row, int col, const Mat3& b) { Phi.block<3, 3>(row, col) = b; };
  put(err::kAtt, err::kAtt, aa);
  put(err::kAtt, err::kGyroBias, ab);
  put(err::kAtt, err::kGyroMarkov, ar);
  put(err::kVel, err::kAtt, va);
  put(err::kVel, err::kVel, vv);
  put(err::kVel, err::kPos, vp);
  put(err::kVel, err::kGyroBias, vb);
  put(err::kVel, err::kGyroMarkov, vr);
  put(err::kVel, err::kAccelMarkov, vn);
  put(err::kPos, err::kAtt, pa);
  put(err::kPos, err::kVel, pv);
  put(err::kPos, err::kPos, pp);
  put(err::kPos, err::kGyroBias, pb);
  put(err::kPos, err::kGyroMarkov, pr);
  put(err::kPos, err::kAccelMarkov, pn);
  Phi.block<3, 3>(err::kGyroBias, err::kGyroBias).setIdentity();
  Phi.block<3, 3>(err::kGyroMarkov, err::kGyroMarkov).diagonal().setConstant(dg);
  Phi.block<3, 3>(err::kAccelMarkov, err::kAccelMarkov).diagonal().setConstant(da);
  return Phi;
}

inline QdBlocks QdBlocks::zero() {
  QdBlocks Q;
  for (Mat3* b : {&Q.aa, &Q.av, &Q.ap, &Q.vv, &Q.vp, &Q.pp, &Q.ar, &Q.vr, &Q.pr, &Q.vn, &Q.pn}) b->setZero();
  Q.rr = 0.0;
  Q.nn = 0.0;
  return Q;
}

inline void TransitionAccumulator::configure(const ErrorModelParams& params, QdMethod method,
                                      double linearization_interval) {
  params_ = params;
  method_ = method;
  linearization_interval_ = linearization_interval;
  reset(0);
}

inline void TransitionAccumulator::reset(Timestamp t) {
  t_from_ = t;
  t_to_ = t;
  steps_ = 0;
  Phi_ = PhiBlocks::identity();
  Qd_ = QdBlocks::zero();
  group_steps_ = 0;
}


// The fifteen 3x3 blocks of PhiBlocks in one array, so that powers of F can be combined generically.
inline constexpr int kBlocks = 15;
inline Mat3 PhiBlocks::* const kMembers[kBlocks] = {&PhiBlocks::aa, &PhiBlocks::ab, &PhiBlocks::ar, &PhiBlocks::va,
                                             &PhiBlocks::vv, &PhiBlocks::vp, &PhiBlocks::vb, &PhiBlocks::vr,
                                             &PhiBlocks::vn, &PhiBlocks::pa, &PhiBlocks::pv, &PhiBlocks::pp,
                                             &PhiBlocks::pb, &PhiBlocks::pr, &PhiBlocks::pn};


inline void TransitionAccumulator::taylor_phi_pair(const Mat3& C, const Vec3& f_w, double tau1, double tau2,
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

inline PhiBlocks TransitionAccumulator::taylor_phi(const Mat3& C, const Vec3& f_w, double tau) const {
  PhiBlocks X;
  taylor_phi_pair(C, f_w, tau, 0.0, X, nullptr);
  return X;
}

inline void TransitionAccumulator::propagate_qd(const PhiBlocks& X, double T, const PhiBlocks& H) {
  const double q_g = params_.q_g, q_r = params_.q_r, q_a = params_.q_a, q_va = params_.q_va;
  const Mat3 I = Mat3::Identity();

  // Simpson, with its end term folded in: Qd <- X (Qd + T/6 Qc) X^T + T/6 Qc + 2T/3 H Qc H^T, where Qc is
  // diag(q_g, q_va, 0, q_r, q_a) on [phi dv dP eps_r nabla] (C_bw q C_bw^T = q I).
  const double w0 = T / 6.0;
  QdBlocks Q = Qd_;
  Q.aa.diagonal().array() += w0 * q_g;
  Q.vv.diagonal().array() += w0 * q_va;
  Q.rr += w0 * q_r;
  Q.nn += w0 * q_a;

  // M = X Q for the rows phi, dv, dP (the rows eps_r, nabla of X are scalars). Q's lower blocks are the
  // transposes of the stored upper ones; its zero blocks (phi, nabla), (eps_r, nabla) drop out.
  const Mat3 M_aa = X.aa * Q.aa + X.ar * Q.ar.transpose();
  const Mat3 M_av = X.aa * Q.av + X.ar * Q.vr.transpose();
  const Mat3 M_ap = X.aa * Q.ap + X.ar * Q.pr.transpose();
  const Mat3 M_ar = X.aa * Q.ar + Q.rr * X.ar;
  const auto row = [&Q](const Mat3& Xa, const Mat3& Xv, const Mat3& Xp, const Mat3& Xr, const Mat3& Xn, Mat3& Ma,
                        Mat3& Mv, Mat3& Mp, Mat3& Mr, Mat3& Mn) {
    Ma.noalias() = Xa * Q.aa + Xv * Q.av.transpose() + Xp * Q.ap.transpose() + Xr * Q.ar.transpose();
    Mv.noalias() = Xa * Q.av + Xv * Q.vv + Xp * Q.vp.transpose() + Xr * Q.vr.transpose() + Xn * Q.vn.transpose();
    Mp.noalias() = Xa * Q.ap + Xv * Q.vp + Xp * Q.pp + Xr * Q.pr.transpose() + Xn * Q.pn.transpose();
    Mr.noalias() = Xa * Q.ar + Xv * Q.vr + Xp * Q.pr + Q.rr * Xr;
    Mn.noalias() = Xv * Q.vn + Xp * Q.pn + Q.nn * Xn;
  };
  Mat3 M_va, M_vv, M_vp, M_vr, M_vn, M_pa, M_pv, M_pp, M_pr, M_pn;
  row(X.va, X.vv, X.vp, X.vr, X.vn, M_va, M_vv, M_vp, M_vr, M_vn);
  row(X.pa, X.pv, X.pp, X.pr, X.pn, M_pa, M_pv, M_pp, M_pr, M_pn);

  // Qd = M X^T, upper blocks only (M's (phi, nabla) block is zero).
  Qd_.aa.noalias() = M_aa * X.aa.transpose() + M_ar * X.ar.transpose();
  Qd_.av.noalias() = M_aa * X.va.transpose() + M_av * X.vv.transpose() + M_ap * X.vp.transpose() +
                     M_ar * X.vr.transpose();
  Qd_.ap.noalias() = M_aa * X.pa.transpose() + M_av * X.pv.transpose() + M_ap * X.pp.transpose() +
                     M_ar * X.pr.transpose();
  Qd_.vv.noalias() = M_va * X.va.transpose() + M_vv * X.vv.transpose() + M_vp * X.vp.transpose() +
                     M_vr * X.vr.transpose() + M_vn * X.vn.transpose();
  Qd_.vp.noalias() = M_va * X.pa.transpose() + M_vv * X.pv.transpose() + M_vp * X.pp.transpose() +
                     M_vr * X.pr.transpose() + M_vn * X.pn.transpose();
  Qd_.pp.noalias() = M_pa * X.pa.transpose() + M_pv * X.pv.transpose() + M_pp * X.pp.transpose() +
                     M_pr * X.pr.transpose() + M_pn * X.pn.transpose();
  Qd_.ar = X.dg * M_ar;
  Qd_.vr = X.dg * M_vr;
  Qd_.pr = X.dg * M_pr;
  Qd_.vn = X.da * M_vn;
  Qd_.pn = X.da * M_pn;
  Qd_.rr = X.dg * X.dg * Q.rr;
  Qd_.nn = X.da * X.da * Q.nn;

  // + 2T/3 H Qc H^T from the noise columns of H = Phi(T/2): w_g via column phi, w_va via dv, w_r via eps_r, w_a
  // via nabla.
  const double wh = 2.0 * T / 3.0;
  const Mat3 g_aa = (wh * q_g) * H.aa, g_va = (wh * q_g) * H.va, g_pa = (wh * q_g) * H.pa;
  const Mat3 w_vv = (wh * q_va) * H.vv, w_pv = (wh * q_va) * H.pv;
  const Mat3 r_ar = (wh * q_r) * H.ar, r_vr = (wh * q_r) * H.vr, r_pr = (wh * q_r) * H.pr;
  const Mat3 a_vn = (wh * q_a) * H.vn, a_pn = (wh * q_a) * H.pn;
  Qd_.aa.noalias() += g_aa * H.aa.transpose() + r_ar * H.ar.transpose();
  Qd_.av.noalias() += g_aa * H.va.transpose() + r_ar * H.vr.transpose();
  Qd_.ap.noalias() += g_aa * H.pa.transpose() + r_ar * H.pr.transpose();
  Qd_.vv.noalias() +=
      g_va * H.va.transpose() + w_vv * H.vv.transpose() + r_vr * H.vr.transpose() + a_vn * H.vn.transpose();
  Qd_.vp.noalias() +=
      g_va * H.pa.transpose() + w_vv * H.pv.transpose() + r_vr * H.pr.transpose() + a_vn * H.pn.transpose();
  Qd_.pp.noalias() +=
      g_pa * H.pa.transpose() + w_pv * H.pv.transpose() + r_pr * H.pr.transpose() + a_pn * H.pn.transpose();
  Qd_.ar += H.dg * r_ar;
  Qd_.vr += H.dg * r_vr;
  Qd_.pr += H.dg * r_pr;
  Qd_.vn += H.da * a_vn;
  Qd_.pn += H.da * a_pn;
  Qd_.rr += wh * q_r * H.dg * H.dg + w0 * q_r;
  Qd_.nn += wh * q_a * H.da * H.da + w0 * q_a;
  Qd_.aa += (w0 * q_g) * I;
  Qd_.vv += (w0 * q_va) * I;
}

inline void TransitionAccumulator::add_magnus_correction(const StepLinearization& lin, double T, PhiBlocks& X) const {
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

inline void TransitionAccumulator::add_step(const StepLinearization& lin, Timestamp t_end) {
  C_last_ = lin.C_bw_end;
  f_last_ = lin.f_w_end;
  t_to_ = t_end;
  ++steps_;
  if (linearization_interval_ <= 0.0) {
    integrate(lin);
    return;
  }
  // One linearisation per group: F at the time-weighted mean of the steps' midpoint C_bw and f_w (the exact
  // integral of the steps' frozen F, so the first-order terms of Phi are unchanged), the group's first start and
  // last end for the Magnus term.
  if (group_steps_ == 0) {
    group_ = lin;
  } else {
    if (group_steps_ == 1) {  // a group of one step stays that step, bit for bit
      group_.C_bw_mid *= group_.dt;
      group_.f_w_mid *= group_.dt;
    }
    group_.dt += lin.dt;
    group_.C_bw_mid += lin.dt * lin.C_bw_mid;
    group_.f_w_mid += lin.dt * lin.f_w_mid;
    group_.C_bw_end = lin.C_bw_end;
    group_.f_w_end = lin.f_w_end;
  }
  ++group_steps_;
  if (group_.dt >= linearization_interval_ * (1.0 - 1e-9)) flush_group();
}

inline void TransitionAccumulator::flush_group() {
  if (group_steps_ == 0) return;
  StepLinearization lin = group_;
  if (group_steps_ > 1) {
    lin.C_bw_mid /= group_.dt;
    lin.f_w_mid /= group_.dt;
  }
  group_steps_ = 0;
  integrate(lin);
}

inline void TransitionAccumulator::integrate(const StepLinearization& lin) {
  const double T = lin.dt;
  PhiBlocks X, H;
  // Simpson's midpoint Phi(T/2) is needed only for the per-step Qd.
  taylor_phi_pair(lin.C_bw_mid, lin.f_w_mid, T, 0.5 * T, X, method_ == QdMethod::kVanLoan ? &H : nullptr);
  add_magnus_correction(lin, T, X);

  // Phi <- X Phi on the blocks of expm(F)'s pattern (file comment of the header): X's row phi meets Phi's rows
  // phi, eps_b (I), eps_r (dg I); X's rows dv, dP meet every row of Phi.
  PhiBlocks& P = Phi_;
  const auto row = [&P](const Mat3& Xa, const Mat3& Xv, const Mat3& Xp, const Mat3& Xb, const Mat3& Xr,
                        const Mat3& Xn, Mat3& a, Mat3& v, Mat3& p, Mat3& b, Mat3& r, Mat3& n) {
    // Outputs may alias P's blocks of the same row only; every right-hand side reads P's other rows or is
    // evaluated into a temporary before the row is overwritten.
    const Mat3 a_new = Xa * P.aa + Xv * P.va + Xp * P.pa;
    const Mat3 v_new = Xv * P.vv + Xp * P.pv;
    const Mat3 p_new = Xv * P.vp + Xp * P.pp;
    const Mat3 b_new = Xa * P.ab + Xv * P.vb + Xp * P.pb + Xb;
    const Mat3 r_new = Xa * P.ar + Xv * P.vr + Xp * P.pr + P.dg * Xr;
    const Mat3 n_new = Xv * P.vn + Xp * P.pn + P.da * Xn;
    a = a_new, v = v_new, p = p_new, b = b_new, r = r_new, n = n_new;
  };
  // Rows dv and dP first: they read Phi's row phi, which the last step overwrites.
  Mat3 va, vv, vp, vb, vr, vn;
  row(X.va, X.vv, X.vp, X.vb, X.vr, X.vn, va, vv, vp, vb, vr, vn);
  row(X.pa, X.pv, X.pp, X.pb, X.pr, X.pn, P.pa, P.pv, P.pp, P.pb, P.pr, P.pn);
  P.va = va, P.vv = vv, P.vp = vp, P.vb = vb, P.vr = vr, P.vn = vn;
  P.ab = X.aa * P.ab + X.ab;
  P.ar = X.aa * P.ar + P.dg * X.ar;
  P.aa = X.aa * P.aa;
  P.dg *= X.dg;
  P.da *= X.da;

  if (method_ == QdMethod::kVanLoan) propagate_qd(X, T, H);
}

inline ErrorTransition TransitionAccumulator::peek() const {
  if (group_steps_ > 0) {
    // The open group belongs to the transition asked for; fold it into a copy so that peeking twice, or peeking
    // and then taking, gives the same result.
    TransitionAccumulator folded = *this;
    folded.flush_group();
    return folded.peek();
  }
  ErrorTransition out;
  out.t_from = t_from_;
  out.t_to = t_to_;
  out.Phi = Phi_.matrix();
  out.Qd.setZero();
  if (steps_ == 0) return out;
  if (method_ == QdMethod::kVanLoan) {
    // Each off-diagonal block is stored once, so the full Qd is symmetric by construction; the per-step products
    // leave rounding-level asymmetry inside the diagonal blocks, and filters get an exactly symmetric Qd.
    const auto put = [&out](int row, int col, const Mat3& b) {
      out.Qd.block<3, 3>(row, col) = b;
      out.Qd.block<3, 3>(col, row) = b.transpose();
    };
    const auto put_diagonal = [&out](int at, const Mat3& b) {
      out.Qd.block<3, 3>(at, at) = 0.5 * (b + b.transpose());
    };
    put_diagonal(err::kAtt, Qd_.aa);
    put_diagonal(err::kVel, Qd_.vv);
    put_diagonal(err::kPos, Qd_.pp);
    put(err::kAtt, err::kVel, Qd_.av);
    put(err::kAtt, err::kPos, Qd_.ap);
    put(err::kVel, err::kPos, Qd_.vp);
    put(err::kAtt, err::kGyroMarkov, Qd_.ar);
    put(err::kVel, err::kGyroMarkov, Qd_.vr);
    put(err::kPos, err::kGyroMarkov, Qd_.pr);
    put(err::kVel, err::kAccelMarkov, Qd_.vn);
    put(err::kPos, err::kAccelMarkov, Qd_.pn);
    out.Qd.block<3, 3>(err::kGyroMarkov, err::kGyroMarkov).diagonal().setConstant(Qd_.rr);
    out.Qd.block<3, 3>(err::kAccelMarkov, err::kAccelMarkov).diagonal().setConstant(Qd_.nn);
  } else {
    const double T = to_seconds(t_to_ - t_from_);
    const ErrorMatrix F = system_matrix(params_, C_last_, f_last_);
    out.Qd = qd_paper(F, noise_input(C_last_), noise_psd(params_), T);
  }
  return out;
}

inline ErrorTransition TransitionAccumulator::take() {
  flush_group();
  ErrorTransition out = peek();
  reset(t_to_);
  return out;
}

}  // namespace slvnav::ins::test::oracle
