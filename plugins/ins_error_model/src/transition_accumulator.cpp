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
// their products alike). Products with such blocks reduce to their column 2: times_near_identity_transpose()
// here, DpColumn and DpColumnT below. They form exactly the sums Eigen's dense 3x3 product forms, with the zero
// terms left out (x + 0 = x), so the bits are the same (up to the sign of an exact zero).

/// M R^T for R equal to I outside column 2.
Mat3 times_near_identity_transpose(const Mat3& M, const Mat3& R) {
  Mat3 out;
  out.col(0) = M.col(0) + R(0, 2) * M.col(2);
  out.col(1) = M.col(1) + R(1, 2) * M.col(2);
  out.col(2) = R(2, 2) * M.col(2);
  return out;
}

// Two 3x3 products at once, for two blocks that meet the same blocks of the other factor (the rows dv and dP of
// X; or the blocks (., dv) and (., dP) of M X^T). Eigen forms a fixed 3x3 product column by column with rows 0-1
// in one SSE2 register, as (x0 + x1) + x2, and row 2 alone, as x0 + (x1 + x2). pair_sum() forms the same sums
// for two products, puts their two rows 2 side by side so that the third register is full too, and adds the
// terms of a sum of products in the order Eigen adds them, one column at a time in registers. Every coefficient
// is therefore the same sum in the same order as the Eigen expression it replaces (test_transition_oracle.cpp
// holds that bit for bit). GCC vector extension: two doubles, lane-wise IEEE arithmetic.
typedef double V2 __attribute__((vector_size(16)));
#define SLVNAV_INLINE inline __attribute__((always_inline))  // a pair_sum() is inlined whole, in registers

SLVNAV_INLINE V2 splat(double x) { return V2{x, x}; }
SLVNAV_INLINE V2 load2(const double* p) {
  V2 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
SLVNAV_INLINE void store2(double* p, V2 v) { __builtin_memcpy(p, &v, sizeof v); }

/// The term (Lu R, Lw R), or (Lu R^T, Lw R^T) when kT. Column j reads R's column j (row j when kT).
template <bool kT>
struct SameRight {
  const Mat3& lu;
  const Mat3& lw;
  const Mat3& r;
  SLVNAV_INLINE void col(int j, V2& u, V2& w, V2& b) const {
    const V2 b0 = splat(kT ? r(j, 0) : r(0, j)), b1 = splat(kT ? r(j, 1) : r(1, j)),
             b2 = splat(kT ? r(j, 2) : r(2, j));
    u = (load2(&lu(0, 0)) * b0 + load2(&lu(0, 1)) * b1) + load2(&lu(0, 2)) * b2;
    w = (load2(&lw(0, 0)) * b0 + load2(&lw(0, 1)) * b1) + load2(&lw(0, 2)) * b2;
    b = V2{lu(2, 0), lw(2, 0)} * b0 + (V2{lu(2, 1), lw(2, 1)} * b1 + V2{lu(2, 2), lw(2, 2)} * b2);
  }
};
/// The term (L Ru, L Rw), or (L Ru^T, L Rw^T) when kT. Column j reads column j of Ru and Rw (row j when kT).
template <bool kT>
struct SameLeft {
  const Mat3& l;
  const Mat3& ru;
  const Mat3& rw;
  SLVNAV_INLINE void col(int j, V2& u, V2& w, V2& b) const {
    const double u0 = kT ? ru(j, 0) : ru(0, j), u1 = kT ? ru(j, 1) : ru(1, j), u2 = kT ? ru(j, 2) : ru(2, j);
    const double w0 = kT ? rw(j, 0) : rw(0, j), w1 = kT ? rw(j, 1) : rw(1, j), w2 = kT ? rw(j, 2) : rw(2, j);
    const V2 l0 = load2(&l(0, 0)), l1 = load2(&l(0, 1)), l2 = load2(&l(0, 2));
    u = (l0 * splat(u0) + l1 * splat(u1)) + l2 * splat(u2);
    w = (l0 * splat(w0) + l1 * splat(w1)) + l2 * splat(w2);
    b = splat(l(2, 0)) * V2{u0, w0} + (splat(l(2, 1)) * V2{u1, w1} + splat(l(2, 2)) * V2{u2, w2});
  }
};
/// The term (U, W). Column j reads column j.
struct Of {
  const Mat3& u_;
  const Mat3& w_;
  SLVNAV_INLINE void col(int j, V2& u, V2& w, V2& b) const {
    u = load2(&u_(0, j));
    w = load2(&w_(0, j));
    b = V2{u_(2, j), w_(2, j)};
  }
};

/// The term (Xvp R, Xpp R), or (Xvp R^T, Xpp R^T) when kT, for Xvp zero and Xpp I outside column 2:
/// (Xvp R)(i, j) = Xvp(i, 2) R(2, j); (Xpp R)(i, j) = R(i, j) + Xpp(i, 2) R(2, j) for i < 2, Xpp(2, 2) R(2, j).
/// Column j reads R's column j (row j when kT).
template <bool kT>
struct DpColumn {
  const Mat3& vp;
  const Mat3& pp;
  const Mat3& r;
  SLVNAV_INLINE void col(int j, V2& u, V2& w, V2& b) const {
    const double r2 = kT ? r(j, 2) : r(2, j);
    const V2 r01 = kT ? V2{r(j, 0), r(j, 1)} : load2(&r(0, j));
    const V2 s = splat(r2);
    u = load2(&vp(0, 2)) * s;
    w = r01 + load2(&pp(0, 2)) * s;
    b = V2{vp(2, 2), pp(2, 2)} * s;
  }
};
/// The term (M Xvp^T, M Xpp^T), for Xvp zero and Xpp I outside column 2: (M Xvp^T)(i, j) = M(i, 2) Xvp(j, 2);
/// column j of M Xpp^T is M's column j + Xpp(j, 2) M's column 2 for j < 2, Xpp(2, 2) M's column 2 for j = 2
/// (as times_near_identity_transpose()). Column j reads M whole.
struct DpColumnT {
  const Mat3& m;
  const Mat3& vp;
  const Mat3& pp;
  SLVNAV_INLINE void col(int j, V2& u, V2& w, V2& b) const {
    const V2 m2 = load2(&m(0, 2));
    u = m2 * splat(vp(j, 2));
    if (j < 2) {
      w = load2(&m(0, j)) + splat(pp(j, 2)) * m2;
      b = V2{m(2, 2) * vp(j, 2), m(2, j) + pp(j, 2) * m(2, 2)};
    } else {
      w = splat(pp(2, 2)) * m2;
      b = V2{m(2, 2) * vp(2, 2), pp(2, 2) * m(2, 2)};
    }
  }
};
/// The term (s U, s W).
struct Scaled {
  double s;
  const Mat3& u_;
  const Mat3& w_;
  SLVNAV_INLINE void col(int j, V2& u, V2& w, V2& b) const {
    const V2 k = splat(s);
    u = k * load2(&u_(0, j));
    w = k * load2(&w_(0, j));
    b = k * V2{u_(2, j), w_(2, j)};
  }
};

template <typename T>
SLVNAV_INLINE void add_col(const T& t, int j, V2& u, V2& w, V2& b) {
  V2 tu, tw, tb;
  t.col(j, tu, tw, tb);
  u += tu;
  w += tw;
  b += tb;
}

/// (U, W) = the sum of the terms, left to right. Column j of the outputs is written after column j of every
/// term is formed, so an output may be an input of the same sum in the roles that read column j only.
template <typename First, typename... Rest>
SLVNAV_INLINE void pair_sum(Mat3& U, Mat3& W, const First& first, const Rest&... rest) {
  for (int j = 0; j < 3; ++j) {
    V2 u, w, b;
    first.col(j, u, w, b);
    (add_col(rest, j, u, w, b), ...);
    store2(&U(0, j), u);
    store2(&W(0, j), w);
    U(2, j) = b[0];
    W(2, j) = b[1];
  }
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

  // The products with C on the right two at a time (pair_sum), the others as Eigen forms them.
  Mat3 AC, SC, R13, R10C, P11C, R11C;
  pair_sum(AC, SC, SameRight<false>{A, S, C});
  pair_sum(P11C, R11C, SameRight<false>{P11_, R11_, C});
  const Mat3 A2C = A * AC;
  const Mat3 A3C = A * A2C;
  const Mat3 P10 = S * A + 2.0 * A * S;          // F^2 (dv, phi)
  const Mat3 P15 = 2.0 * AC - ba * C;            // F^2 (dv, nabla)
  const Mat3 Q04 = A2C - bg * AC + bg * bg * C;  // F^3 (phi, eps_r)
  const Mat3 R10 = P10 * A + P11_ * S;           // F^3 row dv
  pair_sum(R13, R10C, SameRight<false>{P10, R10, C});
  const Mat3 R14 = R13 - bg * SC;
  const Mat3 R15 = P11C - ba * P15;
  const Mat3 ar2 = AC - bg * C;
  const Mat3 ar4 = A3C - bg * Q04;
  const Mat3 va4 = R10 * A + R11_ * S;
  const Mat3 vr4 = R10C - bg * R14;
  const Mat3 vn4 = R11C - ba * R15;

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
    pair_sum(Q.av, Q.ap, SameLeft<true>{m.aa, X.va, X.pa}, SameLeft<true>{m.ar, X.vr, X.pr});
    pair_sum(Q.vv, Q.vp, SameLeft<true>{m.va, X.va, X.pa}, SameLeft<true>{m.vv, X.vv, X.pv}, SameLeft<true>{m.vr, X.vr, X.pr},
             SameLeft<true>{m.vn, X.vn, X.pn});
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

    // Row phi: M_aa = X.aa Qaa + X.ar Q.ar^T, M_ar = X.aa Q.ar + rr X.ar, M_av and M_ap alike (pair_sum).
    Mat3 M_aa, M_av, M_ap, M_ar;
    {
      const Mat3 ar_ar = X.ar * Q.ar.transpose(), rr_ar = rr * X.ar;
      pair_sum(M_aa, M_ar, SameLeft<false>{X.aa, Qaa, Q.ar}, Of{ar_ar, rr_ar});
      pair_sum(M_av, M_ap, SameLeft<false>{X.aa, Q.av, Q.ap}, SameLeft<true>{X.ar, Q.vr, Q.pr});
    }
    // Rows dv and dP together (pair_sum); xp_* = (X.vp R, X.pp R) for the term of their dP blocks (X.vp zero
    // outside column 2, X.pp I outside it).
    Mat3 M_va, M_vv, M_vp, M_vr, M_vn, M_pa, M_pv, M_pp, M_pr, M_pn;
    pair_sum(M_va, M_pa, SameRight<false>{X.va, X.pa, Qaa}, SameRight<true>{X.vv, X.pv, Q.av},
             DpColumn<true>{X.vp, X.pp, Q.ap}, SameRight<true>{X.vr, X.pr, Q.ar});
    pair_sum(M_vv, M_pv, SameRight<false>{X.va, X.pa, Q.av}, SameRight<false>{X.vv, X.pv, Qvv},
             DpColumn<true>{X.vp, X.pp, Q.vp}, SameRight<true>{X.vr, X.pr, Q.vr}, SameRight<true>{X.vn, X.pn, Q.vn});
    pair_sum(M_vp, M_pp, SameRight<false>{X.va, X.pa, Q.ap}, SameRight<false>{X.vv, X.pv, Q.vp},
             DpColumn<false>{X.vp, X.pp, Q.pp}, SameRight<true>{X.vr, X.pr, Q.pr}, SameRight<true>{X.vn, X.pn, Q.pn});
    pair_sum(M_vr, M_pr, SameRight<false>{X.va, X.pa, Q.ar}, SameRight<false>{X.vv, X.pv, Q.vr},
             DpColumn<false>{X.vp, X.pp, Q.pr}, Scaled{rr, X.vr, X.pr});
    pair_sum(M_vn, M_pn, SameRight<false>{X.vv, X.pv, Q.vn}, DpColumn<false>{X.vp, X.pp, Q.pn},
             Scaled{nn, X.vn, X.pn});

    // Qd = M X^T, upper blocks only (M's (phi, nabla) block is zero).
    Q.aa.noalias() = M_aa * X.aa.transpose() + M_ar * X.ar.transpose();
    // (av, ap) and (vv, vp) together (pair_sum).
    pair_sum(Q.av, Q.ap, SameLeft<true>{M_aa, X.va, X.pa}, SameLeft<true>{M_av, X.vv, X.pv},
             DpColumnT{M_ap, X.vp, X.pp}, SameLeft<true>{M_ar, X.vr, X.pr});
    pair_sum(Q.vv, Q.vp, SameLeft<true>{M_va, X.va, X.pa}, SameLeft<true>{M_vv, X.vv, X.pv},
             DpColumnT{M_vp, X.vp, X.pp}, SameLeft<true>{M_vr, X.vr, X.pr}, SameLeft<true>{M_vn, X.vn, X.pn});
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
  pair_sum(Q.av, Q.ap, Of{Q.av, Q.ap}, SameLeft<true>{g.aa, H.va, H.pa}, SameLeft<true>{g.ar, H.vr, H.pr});
  pair_sum(Q.vv, Q.vp, Of{Q.vv, Q.vp}, SameLeft<true>{g.va, H.va, H.pa}, Of{c.h_vv_vv, c.h_vv_pv},
           SameLeft<true>{g.vr, H.vr, H.pr}, SameLeft<true>{g.vn, H.vn, H.pn});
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
  Mat3 AdC, SdC;
  pair_sum(AdC, SdC, SameRight<false>{A, S, dC});  // A dC, S dC
  SdC -= dS * C;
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
  // phi, eps_b (I), eps_r (dg I); X's rows dv, dP meet every row of Phi and are computed together (pair_sum;
  // each column block of them reads Phi's rows dv and dP in that column block only, column j for column j, so
  // it is written in place). x*_v, x*_p = (X.vp R, X.pp R) for the terms of their dP blocks (X.vp zero outside
  // column 2, X.pp I outside it). Rows dv and dP first: they read Phi's row phi, which the last step overwrites.
  PhiBlocks& P = Phi_;
  pair_sum(P.va, P.pa, SameRight<false>{X.va, X.pa, P.aa}, SameRight<false>{X.vv, X.pv, P.va},
           DpColumn<false>{X.vp, X.pp, P.pa});
  pair_sum(P.vv, P.pv, SameRight<false>{X.vv, X.pv, P.vv}, DpColumn<false>{X.vp, X.pp, P.pv});
  pair_sum(P.vp, P.pp, SameRight<false>{X.vv, X.pv, P.vp}, DpColumn<false>{X.vp, X.pp, P.pp});
  pair_sum(P.vb, P.pb, SameRight<false>{X.va, X.pa, P.ab}, SameRight<false>{X.vv, X.pv, P.vb},
           DpColumn<false>{X.vp, X.pp, P.pb}, Of{X.vb, X.pb});
  pair_sum(P.vr, P.pr, SameRight<false>{X.va, X.pa, P.ar}, SameRight<false>{X.vv, X.pv, P.vr},
           DpColumn<false>{X.vp, X.pp, P.pr}, Scaled{P.dg, X.vr, X.pr});
  pair_sum(P.vn, P.pn, SameRight<false>{X.vv, X.pv, P.vn}, DpColumn<false>{X.vp, X.pp, P.pn},
           Scaled{P.da, X.vn, X.pn});
  // Row phi: (ab, ar) = X.aa (ab, ar) + (X.ab, dg X.ar), then aa.
  const Mat3 dg_ar = P.dg * X.ar;
  pair_sum(P.ab, P.ar, SameLeft<false>{X.aa, P.ab, P.ar}, Of{X.ab, dg_ar});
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
