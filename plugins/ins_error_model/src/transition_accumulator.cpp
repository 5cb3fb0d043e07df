#include <slvnav_ins/transition_accumulator.hpp>

#include <cmath>

namespace slvnav::ins {

PhiBlocks PhiBlocks::identity() {
  PhiBlocks X;
  for (Mat3* b : {&X.ab, &X.ar, &X.va, &X.vp, &X.vb, &X.vr, &X.vn, &X.pa, &X.pv, &X.pb, &X.pr, &X.pn}) b->setZero();
  X.aa.setIdentity();
  X.vv.setIdentity();
  X.pp.setIdentity();
  X.dg = 1.0;
  X.da = 1.0;
  return X;
}

ErrorMatrix PhiBlocks::matrix() const {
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

QdBlocks QdBlocks::zero() {
  QdBlocks Q;
  for (Mat3* b : {&Q.aa, &Q.av, &Q.ap, &Q.vv, &Q.vp, &Q.pp, &Q.ar, &Q.vr, &Q.pr, &Q.vn, &Q.pn}) b->setZero();
  Q.rr = 0.0;
  Q.nn = 0.0;
  return Q;
}

void TransitionAccumulator::configure(const ErrorModelParams& params, QdMethod method,
                                      double linearization_interval) {
  params_ = params;
  method_ = method;
  linearization_interval_ = linearization_interval;
  // F's constant blocks and their products in F^2..F^4 (eqs 22-25; taylor_phi_pair() says which block each one
  // is). Written as the per-step code wrote them before it moved here, so the values are the same bits.
  A_ = -skew(params_.omega_ie_w);
  K_.setZero();
  K_(2, 2) = params_.gravity_gradient;
  bg_ = 1.0 / params_.tau_g;
  ba_ = 1.0 / params_.tau_a;
  A2_ = A_ * A_;
  A3_ = A2_ * A_;
  A4_ = A3_ * A_;
  A2x_ = 2.0 * A_;
  P11_ = 4.0 * A2_ + K_;
  P12_ = 2.0 * A_ * K_;
  R11_ = 2.0 * P11_ * A_ + P12_;
  R12_ = P11_ * K_;
  F4vv_ = 2.0 * R11_ * A_ + R12_;
  F4vp_ = R11_ * K_;
  for (StepTerms& e : step_) e.X.tau = -1.0;  // no step length cached (the terms depend on the constants above)
  reset(0);
}

void TransitionAccumulator::reset(Timestamp t) {
  t_from_ = t;
  t_to_ = t;
  steps_ = 0;
  integrated_ = 0;
  Phi_ = PhiBlocks::identity();
  Qd_ = QdBlocks::zero();
  group_steps_ = 0;
}

namespace {

// K = diag(0, 0, dg_z/dz), so every block of F^n in the columns dP is some matrix times K: Phi's (dv, dP) block
// is zero outside its column 2, and its (dP, dP) block is I outside its column 2 (for Phi_k, Phi_k(T/2) and
// their products alike). Products with such blocks reduce to their column 2; the helpers below compute exactly
// the sums Eigen's dense 3x3 product forms, with the zero terms left out (x + 0 = x), so the bits are the same
// (up to the sign of an exact zero).

/// L R for L zero outside column 2.
template <typename R>
Mat3 col2_times(const Mat3& L, const Eigen::MatrixBase<R>& r) {
  return L.col(2) * r.row(2);
}
/// L R for L equal to I outside column 2.
template <typename R>
Mat3 near_identity_times(const Mat3& L, const Eigen::MatrixBase<R>& r) {
  Mat3 out;
  out.row(0) = r.row(0) + L(0, 2) * r.row(2);
  out.row(1) = r.row(1) + L(1, 2) * r.row(2);
  out.row(2) = L(2, 2) * r.row(2);
  return out;
}
/// M R^T for R zero outside column 2.
Mat3 times_col2_transpose(const Mat3& M, const Mat3& R) { return M.col(2) * R.col(2).transpose(); }
/// M R^T for R equal to I outside column 2.
Mat3 times_near_identity_transpose(const Mat3& M, const Mat3& R) {
  Mat3 out;
  out.col(0) = M.col(0) + R(0, 2) * M.col(2);
  out.col(1) = M.col(1) + R(1, 2) * M.col(2);
  out.col(2) = R(2, 2) * M.col(2);
  return out;
}

}  // namespace

TransitionAccumulator::TauTerms TransitionAccumulator::tau_terms(double tau) const {
  // The constant blocks of sum_{n<=4} (F tau)^n / n! (F1..F4 of taylor_phi_pair()).
  const Mat3 I = Mat3::Identity();
  const Mat3 Z = Mat3::Zero();
  TauTerms c;
  c.tau = tau;
  c.t1 = tau;
  c.t2 = tau * tau / 2.0;
  c.t3 = c.t2 * tau / 3.0;
  c.t4 = c.t3 * tau / 4.0;
  const double t1 = c.t1, t2 = c.t2, t3 = c.t3, t4 = c.t4;
  c.aa = t1 * A_ + t2 * A2_ + t3 * A3_ + t4 * A4_;
  c.vv = t1 * A2x_ + t2 * P11_ + t3 * R11_ + t4 * F4vv_;
  c.vp = t1 * K_ + t2 * P12_ + t3 * R12_ + t4 * F4vp_;
  c.pv = t1 * I + t2 * A2x_ + t3 * P11_ + t4 * R11_;
  c.pp = t1 * Z + t2 * K_ + t3 * P12_ + t4 * R12_;
  c.aa += I;
  c.vv += I;
  c.pp += I;
  c.dg = std::exp(-bg_ * tau);
  c.da = std::exp(-ba_ * tau);
  return c;
}

const TransitionAccumulator::StepTerms& TransitionAccumulator::step_terms(double T) {
  // A run's steps (or groups) nearly all have the same length; the engine splits a step at a measurement time
  // into two of lengths seen once, which must not evict the regular one (header: step_).
  for (int i = 0; i < 2; ++i)
    if (step_[i].X.tau == T) {
      last_hit_ = i;
      return step_[i];
    }
  StepTerms& e = step_[1 - last_hit_];
  e.X = tau_terms(T);
  e.H = tau_terms(0.5 * T);
  const double wh = 2.0 * T / 3.0;
  const TauTerms& H = e.H;
  const Mat3 g_aa = (wh * params_.q_g) * H.aa, w_vv = (wh * params_.q_va) * H.vv,
             w_pv = (wh * params_.q_va) * H.pv;
  e.h_aa_aa = g_aa * H.aa.transpose();
  e.h_vv_vv = w_vv * H.vv.transpose();
  e.h_vv_pv = w_vv * H.pv.transpose();
  e.h_pv_pv = w_pv * H.pv.transpose();
  return e;
}

void TransitionAccumulator::taylor_phi_pair(const Mat3& C, const Vec3& f_w, const TauTerms& c1,
                                            const TauTerms* c2, PhiBlocks& X1, PhiBlocks* X2) const {
  // Block powers of F (eqs 22-25) to fourth order, computed once and evaluated at two step lengths; see the
  // header for what the truncation drops. Block by block (row dP of F^n is row dv of F^(n-1)), F^1..F^4 are
  //   aa: A, A^2, A^3, A^4                         ab: C, AC, A^2C, A^3C
  //   ar: C, AC - bg C, Q04, A^3C - bg Q04          va: S, P10, R10, R10 A + R11 S
  //   vv: 2A, P11, R11, 2 R11 A + R12              vp: K, P12, R12, R11 K
  //   vb: 0, SC, R13, R10 C                        vr: 0, SC, R14, R10 C - bg R14
  //   vn: C, P15, R15, R11 C - ba R15              pa: 0, S, P10, R10
  //   pv: I, 2A, P11, R11                          pp: 0, K, P12, R12
  //   pb: 0, 0, SC, R13                            pr: 0, 0, SC, R14
  //   pn: 0, C, P15, R15
  // The blocks made of constants only (aa, vv, vp, pv, pp, the bias diagonals) come from TauTerms; the zero
  // terms are left out (x + 0 = x).
  const Mat3& A = A_;
  const Mat3 S = -skew(f_w);
  const double bg = bg_, ba = ba_;

  const Mat3 AC = A * C;
  const Mat3 A2C = A * AC;
  const Mat3 A3C = A * A2C;
  const Mat3 SC = S * C;
  const Mat3 P10 = S * A + 2.0 * A * S;          // F^2 (dv, phi)
  const Mat3 P15 = 2.0 * AC - ba * C;            // F^2 (dv, nabla)
  const Mat3 Q04 = A2C - bg * AC + bg * bg * C;  // F^3 (phi, eps_r)
  const Mat3 R10 = P10 * A + P11_ * S;           // F^3 row dv
  const Mat3 R13 = P10 * C;
  const Mat3 R14 = R13 - bg * SC;
  const Mat3 R15 = P11_ * C - ba * P15;
  const Mat3 ar2 = AC - bg * C;
  const Mat3 ar4 = A3C - bg * Q04;
  const Mat3 va4 = R10 * A + R11_ * S;
  const Mat3 R10C = R10 * C;
  const Mat3 vr4 = R10C - bg * R14;
  const Mat3 vn4 = R11_ * C - ba * R15;

  const auto fill = [&](const TauTerms& c, PhiBlocks& X, bool with_eps_b) {
    const double t1 = c.t1, t2 = c.t2, t3 = c.t3, t4 = c.t4;
    X.aa = c.aa;
    X.ar = t1 * C + t2 * ar2 + t3 * Q04 + t4 * ar4;
    X.va = t1 * S + t2 * P10 + t3 * R10 + t4 * va4;
    X.vv = c.vv;
    X.vp = c.vp;
    X.vr = t2 * SC + t3 * R14 + t4 * vr4;
    X.vn = t1 * C + t2 * P15 + t3 * R15 + t4 * vn4;
    X.pa = t2 * S + t3 * P10 + t4 * R10;
    X.pv = c.pv;
    X.pp = c.pp;
    X.pr = t3 * SC + t4 * R14;
    X.pn = t2 * C + t3 * P15 + t4 * R15;
    X.dg = c.dg;
    X.da = c.da;
    if (with_eps_b) {
      X.ab = t1 * C + t2 * AC + t3 * A2C + t4 * A3C;
      X.vb = t2 * SC + t3 * R13 + t4 * R10C;
      X.pb = t3 * SC + t4 * R13;
    }
  };
  fill(c1, X1, true);
  if (X2 != nullptr) fill(*c2, *X2, false);
}

PhiBlocks TransitionAccumulator::taylor_phi(const Mat3& C, const Vec3& f_w, double tau) const {
  PhiBlocks X;
  taylor_phi_pair(C, f_w, tau_terms(tau), nullptr, X, nullptr);
  return X;
}

void TransitionAccumulator::propagate_qd(const PhiBlocks& X, double T, const PhiBlocks& H, const StepTerms& c) {
  const double q_g = params_.q_g, q_r = params_.q_r, q_a = params_.q_a, q_va = params_.q_va;

  // Simpson, with its end term folded in: Qd <- X (Qd + T/6 Qc) X^T + T/6 Qc + 2T/3 H Qc H^T, where Qc is
  // diag(q_g, q_va, 0, q_r, q_a) on [phi dv dP eps_r nabla] (C_bw q C_bw^T = q I).
  const double w0 = T / 6.0;
  const double wh = 2.0 * T / 3.0;

  // The noise columns of X (w0 q) and H (wh q): w_g via column phi, w_va via dv, w_r via eps_r, w_a via nabla.
  // On the first step after a reset (Qd = 0) X (Qd + T/6 Qc) X^T is made of the first ones alone.
  const auto noise_columns = [](const PhiBlocks& Y, double w, double qg, double qva, double qr, double qa) {
    struct {
      Mat3 aa, va, pa, vv, pv, ar, vr, pr, vn, pn;
    } g{(w * qg) * Y.aa, (w * qg) * Y.va, (w * qg) * Y.pa, (w * qva) * Y.vv, (w * qva) * Y.pv,
        (w * qr) * Y.ar, (w * qr) * Y.vr, (w * qr) * Y.pr, (w * qa) * Y.vn, (w * qa) * Y.pn};
    return g;
  };

  QdBlocks& Q = Qd_;
  const double rr = Q.rr + w0 * q_r, nn = Q.nn + w0 * q_a;
  if (integrated_ == 0) {
    // X (T/6 Qc) X^T, upper blocks: the general branch's sums with their zero terms left out.
    const auto m = noise_columns(X, w0, q_g, q_va, q_r, q_a);
    Q.aa.noalias() = m.aa * X.aa.transpose() + m.ar * X.ar.transpose();
    Q.av.noalias() = m.aa * X.va.transpose() + m.ar * X.vr.transpose();
    Q.ap.noalias() = m.aa * X.pa.transpose() + m.ar * X.pr.transpose();
    Q.vv.noalias() = m.va * X.va.transpose() + m.vv * X.vv.transpose() + m.vr * X.vr.transpose() +
                     m.vn * X.vn.transpose();
    Q.vp.noalias() = m.va * X.pa.transpose() + m.vv * X.pv.transpose() + m.vr * X.pr.transpose() +
                     m.vn * X.pn.transpose();
    Q.pp.noalias() = m.pa * X.pa.transpose() + m.pv * X.pv.transpose() + m.pr * X.pr.transpose() +
                     m.pn * X.pn.transpose();
    Q.ar = X.dg * m.ar;
    Q.vr = X.dg * m.vr;
    Q.pr = X.dg * m.pr;
    Q.vn = X.da * m.vn;
    Q.pn = X.da * m.pn;
  } else {
    // M = X (Qd + T/6 Qc) for the rows phi, dv, dP (the rows eps_r, nabla of X are scalars). Q's lower blocks
    // are the transposes of the stored upper ones; its zero blocks (phi, nabla), (eps_r, nabla) drop out. Only
    // the diagonals of (phi, phi), (dv, dv) and the scalars rr, nn take the T/6 Qc term.
    Mat3 Qaa = Q.aa, Qvv = Q.vv;
    Qaa.diagonal().array() += w0 * q_g;
    Qvv.diagonal().array() += w0 * q_va;

    const Mat3 M_aa = X.aa * Qaa + X.ar * Q.ar.transpose();
    const Mat3 M_av = X.aa * Q.av + X.ar * Q.vr.transpose();
    const Mat3 M_ap = X.aa * Q.ap + X.ar * Q.pr.transpose();
    const Mat3 M_ar = X.aa * Q.ar + rr * X.ar;
    // Xp_times(R) = Xp R for the row's dP block: X.vp (zero outside column 2) or X.pp (I outside it).
    const auto row = [&](const Mat3& Xa, const Mat3& Xv, const auto& Xp_times, const Mat3& Xr, const Mat3& Xn,
                         Mat3& Ma, Mat3& Mv, Mat3& Mp, Mat3& Mr, Mat3& Mn) {
      Ma.noalias() = Xa * Qaa + Xv * Q.av.transpose() + Xp_times(Q.ap.transpose()) + Xr * Q.ar.transpose();
      Mv.noalias() = Xa * Q.av + Xv * Qvv + Xp_times(Q.vp.transpose()) + Xr * Q.vr.transpose() +
                     Xn * Q.vn.transpose();
      Mp.noalias() = Xa * Q.ap + Xv * Q.vp + Xp_times(Q.pp) + Xr * Q.pr.transpose() + Xn * Q.pn.transpose();
      Mr.noalias() = Xa * Q.ar + Xv * Q.vr + Xp_times(Q.pr) + rr * Xr;
      Mn.noalias() = Xv * Q.vn + Xp_times(Q.pn) + nn * Xn;
    };
    Mat3 M_va, M_vv, M_vp, M_vr, M_vn, M_pa, M_pv, M_pp, M_pr, M_pn;
    row(X.va, X.vv, [&X](const auto& R) { return col2_times(X.vp, R); }, X.vr, X.vn, M_va, M_vv, M_vp, M_vr,
        M_vn);
    row(X.pa, X.pv, [&X](const auto& R) { return near_identity_times(X.pp, R); }, X.pr, X.pn, M_pa, M_pv, M_pp,
        M_pr, M_pn);

    // Qd = M X^T, upper blocks only (M's (phi, nabla) block is zero).
    Q.aa.noalias() = M_aa * X.aa.transpose() + M_ar * X.ar.transpose();
    Q.av.noalias() = M_aa * X.va.transpose() + M_av * X.vv.transpose() + times_col2_transpose(M_ap, X.vp) +
                     M_ar * X.vr.transpose();
    Q.ap.noalias() = M_aa * X.pa.transpose() + M_av * X.pv.transpose() +
                     times_near_identity_transpose(M_ap, X.pp) + M_ar * X.pr.transpose();
    Q.vv.noalias() = M_va * X.va.transpose() + M_vv * X.vv.transpose() + times_col2_transpose(M_vp, X.vp) +
                     M_vr * X.vr.transpose() + M_vn * X.vn.transpose();
    Q.vp.noalias() = M_va * X.pa.transpose() + M_vv * X.pv.transpose() +
                     times_near_identity_transpose(M_vp, X.pp) + M_vr * X.pr.transpose() +
                     M_vn * X.pn.transpose();
    Q.pp.noalias() = M_pa * X.pa.transpose() + M_pv * X.pv.transpose() +
                     times_near_identity_transpose(M_pp, X.pp) + M_pr * X.pr.transpose() +
                     M_pn * X.pn.transpose();
    Q.ar = X.dg * M_ar;
    Q.vr = X.dg * M_vr;
    Q.pr = X.dg * M_pr;
    Q.vn = X.da * M_vn;
    Q.pn = X.da * M_pn;
  }
  Q.rr = X.dg * X.dg * rr;
  Q.nn = X.da * X.da * nn;

  // + 2T/3 H Qc H^T; the products of H's constant blocks (aa, vv, pv) come from the step's terms.
  const auto g = noise_columns(H, wh, q_g, q_va, q_r, q_a);
  // One term at a time, in the order of the sums (Eigen adds a sum of products to a block term by term).
  Q.aa += c.h_aa_aa;
  Q.aa.noalias() += g.ar * H.ar.transpose();
  Q.av.noalias() += g.aa * H.va.transpose() + g.ar * H.vr.transpose();
  Q.ap.noalias() += g.aa * H.pa.transpose() + g.ar * H.pr.transpose();
  Q.vv.noalias() += g.va * H.va.transpose();
  Q.vv += c.h_vv_vv;
  Q.vv.noalias() += g.vr * H.vr.transpose() + g.vn * H.vn.transpose();
  Q.vp.noalias() += g.va * H.pa.transpose();
  Q.vp += c.h_vv_pv;
  Q.vp.noalias() += g.vr * H.pr.transpose() + g.vn * H.pn.transpose();
  Q.pp.noalias() += g.pa * H.pa.transpose();
  Q.pp += c.h_pv_pv;
  Q.pp.noalias() += g.pr * H.pr.transpose() + g.pn * H.pn.transpose();
  Q.ar += H.dg * g.ar;
  Q.vr += H.dg * g.vr;
  Q.pr += H.dg * g.pr;
  Q.vn += H.da * g.vn;
  Q.pn += H.da * g.pn;
  Q.rr += wh * q_r * H.dg * H.dg + w0 * q_r;
  Q.nn += wh * q_a * H.da * H.da + w0 * q_a;
  Q.aa.diagonal().array() += w0 * q_g;
  Q.vv.diagonal().array() += w0 * q_va;
}

void TransitionAccumulator::add_magnus_correction(const StepLinearization& lin, double T, PhiBlocks& X) const {
  // Fourth-order Magnus about the midpoint: Omega = F(t_mid) T - (T^3/12) [F(t_mid), F'(t_mid)] + O(T^5), with
  // F' T = F(end) - F(start). Without it the frozen-F step misses, e.g., -(T^3/12) dS/dt in the (dP, phi) block,
  // a per-step relative error of order omega T / 6. Only C_bw and f_w vary, so dF has blocks dC (phi,eps),
  // (dv,nabla) and dS = -[df_w x] (dv,phi); the commutator's non-zero blocks follow.
  const Mat3& A = A_;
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

void TransitionAccumulator::flush_group() {
  if (group_steps_ == 0) return;
  StepLinearization lin = group_;
  if (group_steps_ > 1) {
    lin.C_bw_mid /= group_.dt;
    lin.f_w_mid /= group_.dt;
  }
  group_steps_ = 0;
  integrate(lin);
}

void TransitionAccumulator::integrate(const StepLinearization& lin) {
  const double T = lin.dt;
  const StepTerms& c = step_terms(T);
  PhiBlocks X, H;
  // Simpson's midpoint Phi(T/2) is needed only for the per-step Qd.
  const bool van_loan = method_ == QdMethod::kVanLoan;
  taylor_phi_pair(lin.C_bw_mid, lin.f_w_mid, c.X, van_loan ? &c.H : nullptr, X, van_loan ? &H : nullptr);
  add_magnus_correction(lin, T, X);
  if (van_loan) propagate_qd(X, T, H, c);  // reads integrated_ (Qd = 0 on the first step)

  if (integrated_++ == 0) {
    Phi_ = X;  // X I, exactly
    return;
  }
  // Phi <- X Phi on the blocks of expm(F)'s pattern (file comment of the header): X's row phi meets Phi's rows
  // phi, eps_b (I), eps_r (dg I); X's rows dv, dP meet every row of Phi. Xp_times(R) = Xp R for the row's dP
  // block (X.vp: zero outside column 2; X.pp: I outside it).
  PhiBlocks& P = Phi_;
  const auto row = [&P](const Mat3& Xa, const Mat3& Xv, const auto& Xp_times, const Mat3& Xb, const Mat3& Xr,
                        const Mat3& Xn, Mat3& a, Mat3& v, Mat3& p, Mat3& b, Mat3& r, Mat3& n) {
    // Outputs may alias P's blocks of the same row only; every right-hand side reads P's other rows or is
    // evaluated into a temporary before the row is overwritten.
    const Mat3 a_new = Xa * P.aa + Xv * P.va + Xp_times(P.pa);
    const Mat3 v_new = Xv * P.vv + Xp_times(P.pv);
    const Mat3 p_new = Xv * P.vp + Xp_times(P.pp);
    const Mat3 b_new = Xa * P.ab + Xv * P.vb + Xp_times(P.pb) + Xb;
    const Mat3 r_new = Xa * P.ar + Xv * P.vr + Xp_times(P.pr) + P.dg * Xr;
    const Mat3 n_new = Xv * P.vn + Xp_times(P.pn) + P.da * Xn;
    a = a_new, v = v_new, p = p_new, b = b_new, r = r_new, n = n_new;
  };
  // Rows dv and dP first: they read Phi's row phi, which the last step overwrites.
  Mat3 va, vv, vp, vb, vr, vn;
  row(X.va, X.vv, [&X](const Mat3& R) { return col2_times(X.vp, R); }, X.vb, X.vr, X.vn, va, vv, vp, vb, vr, vn);
  row(X.pa, X.pv, [&X](const Mat3& R) { return near_identity_times(X.pp, R); }, X.pb, X.pr, X.pn, P.pa, P.pv,
      P.pp, P.pb, P.pr, P.pn);
  P.va = va, P.vv = vv, P.vp = vp, P.vb = vb, P.vr = vr, P.vn = vn;
  P.ab = X.aa * P.ab + X.ab;
  P.ar = X.aa * P.ar + P.dg * X.ar;
  P.aa = X.aa * P.aa;
  P.dg *= X.dg;
  P.da *= X.da;
}

ErrorTransition TransitionAccumulator::peek() const {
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

ErrorTransition TransitionAccumulator::take() {
  flush_group();
  ErrorTransition out = peek();
  reset(t_to_);
  return out;
}

}  // namespace slvnav::ins
