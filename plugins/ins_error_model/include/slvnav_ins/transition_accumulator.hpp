// Accumulates the discrete error-state transition over several IMU steps between two filter time updates.
//
// Called by InsErrorModel: add_step() after every mechanization step, take() from take_transition().
//
// Scheme (README "Transition"): per IMU step k of length T, F_k is evaluated at the step's midpoint (C_bw and
// f_w from the mechanization), held constant over the step, and
//   Phi_k = sum_{n=0..4} (F_k T)^n / n! - (T^2/12) [F_k, F_end - F_start]   (block-wise, non-zero blocks only)
//   Qd_k  = (T/6) [Qc + 4 Phi_k(T/2) Qc Phi_k(T/2)^T + Phi_k Qc Phi_k^T]  (Simpson on the Van Loan integral)
//   Phi_acc <- Phi_k Phi_acc,  Qd_acc <- Phi_k Qd_acc Phi_k^T + Qd_k.
// The chain eps -> phi -> v -> P is nilpotent (longest path three edges), so third order already holds every
// leading term; the fourth keeps the Markov-decay corrections (T/T_g) of the eps_r -> P column. The dropped
// terms carry (T/T_g)^2, omega_ie T or the gravity gradient: below 1e-10 absolute even at T = 0.1 s. The
// commutator is the fourth-order Magnus term for F varying within the step (attitude and specific force change);
// without it the per-step relative error in blocks such as (dP, phi) is about omega T / 6. Simpson is exact for the cubic parts
// of the integrand, which include every leading term but the (v, P) -> P ones, whose share of an accumulated Qd
// falls as 1/N^4 with the number N of steps. Simpson's Qd_k Phi_k Qc Phi_k^T term is folded into the propagation
// (Qd_acc + T/6 Qc), so one step costs one extra product with Phi_k(T/2).
//
// Structure used (every product is a fixed-size 3x3 one; no 18x18 or 9x15 product is formed):
// - Phi_k and the accumulated Phi share the pattern of expm(F): row phi has blocks only in columns phi, eps_b,
//   eps_r; rows dv and dP in all six; row eps_b is I, rows eps_r and nabla are scalar multiples of I. Both are
//   kept as PhiBlocks, so Phi_acc <- Phi_k Phi_acc is 33 block products instead of three 3x18 rows times 3x3.
// - eps_b has no process noise, so Qd lives on the 15 states [phi dv dP eps_r nabla] (QdBlocks). Its (eps_r,
//   eps_r) and (nabla, nabla) blocks are scalar multiples of I, and its (phi, nabla) and (eps_r, nabla) blocks are
//   zero: no noise input reaches both ends of such a pair (eq 27), and Phi_k couples nabla into no row but dv, dP.
// F_k has ten non-zero 3x3 blocks. The dense form of the same scheme (18x18 products from system_matrix() and
// continuous_noise()) is the tests' oracle: tests/ins/dense_transition_reference.hpp.
//
// Per-step cost (README "Per-step cost"): configure() precomputes F's constant blocks and their products; the
// blocks of Phi_k(T), Phi_k(T/2) that depend on T alone are cached per step length (two entries: the regular step
// and the split steps around a measurement); the first step after a reset starts from Phi = I, Qd = 0; K =
// diag(0, 0, dg/dz) makes the (dv, dP) blocks zero and the (dP, dP) blocks I outside column 2; the rows dv and dP
// are formed two 3x3 products at a time in full SSE2 registers. Every sum keeps Eigen's order, so the results are
// those of the plain block code bit for bit (tests/ins/test_transition_oracle.cpp).
//
// Groups (linearization_interval > 0, ours): consecutive IMU steps are gathered until their total length reaches
// the interval (or the transition is taken: a group never spans a filter time update) and the scheme above runs
// once per group, with F at the dt-weighted mean of the steps' midpoint C_bw and f_w and the Magnus term from the
// group's first start to its last end. The mean keeps the integral of F, hence Phi's first-order terms, equal to
// the per-step scheme's; what changes is of second order in the group length, so a 200 Hz IMU grouped into 20 ms
// is linearised as accurately as a 50 Hz one (test InsTransition.GroupedStepsAreAsAccurateAsTheirOwnRate), at a
// quarter of the cost. The mechanization itself still runs at every IMU step.
//
// qd_method = paper: Phi is accumulated the same way; Qd is the paper's Gamma (q/T) Gamma^T over the whole
// interval with F at its end (eq 30, zero-order hold; docs/math.md §10.5 explains its bias) and no per-step Qd work.
#pragma once

#include <slvnav_ins/error_model.hpp>
#include <slvnav_ins/mechanization.hpp>

namespace slvnav::ins {

enum class QdMethod { kVanLoan, kPaper };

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
  /// The blocks of Phi(tau) that F's constant blocks alone determine (A = -[omega_ie x], K, the Markov decays):
  /// rows phi/phi, dv/dv, dv/dP, dP/dv, dP/dP and the bias diagonals, with the Taylor weights t_n = tau^n / n!.
  struct TauTerms {
    double tau = -1.0;  ///< s; -1: not filled
    double t1 = 0.0, t2 = 0.0, t3 = 0.0, t4 = 0.0;
    Mat3 aa, vv, vp, pv, pp;
    double dg = 1.0, da = 1.0;
  };
  /// What one step length T fixes (filled by step_terms(), cached per length): the terms of Phi(T) and of
  /// Simpson's Phi(T/2), and the products of the latter's constant blocks in the half-step Qd term.
  struct StepTerms {
    TauTerms X, H;
    Mat3 h_aa_aa, h_vv_vv, h_vv_pv, h_pv_pv;  ///< (wh q) H_i H_j^T for the constant noise blocks of H
  };

  TauTerms tau_terms(double tau) const;
  const StepTerms& step_terms(double T);
  void propagate_qd(const PhiBlocks& X, double T, const PhiBlocks& H, const StepTerms& c);
  /// Phi(tau) into X1 from its constant terms c1 and, when X2 is not null, Phi(tau2) into X2 from c2 (noise
  /// columns only: the eps_b column of X2 is not filled), sharing the block products of F.
  void taylor_phi_pair(const Mat3& C_bw, const Vec3& f_w, const TauTerms& c1, const TauTerms* c2, PhiBlocks& X1,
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
  int integrated_ = 0;  ///< steps or groups integrated since the last reset (0: Phi_ = I, Qd_ = 0)
  // Constants of the run (configure()): F's constant blocks and the products of them in F^2..F^4.
  Mat3 A_, A2_, A3_, A4_, A2x_, K_, P11_, P12_, R11_, R12_, F4vv_, F4vp_;
  double bg_ = 0.0, ba_ = 0.0;  ///< 1/T_g, 1/T_a
  /// Two step lengths: the run's regular one and the odd ones (a step that the engine splits at a measurement
  /// time gives two lengths seen once). A miss refills the entry that did not serve the last hit.
  StepTerms step_[2];
  int last_hit_ = 0;
  PhiBlocks Phi_ = PhiBlocks::identity();
  QdBlocks Qd_ = QdBlocks::zero();  ///< over [phi dv dP eps_r nabla]
  Mat3 C_last_ = Mat3::Identity();  ///< end-of-interval linearisation point (paper method)
  Vec3 f_last_ = Vec3::Zero();
};

}  // namespace slvnav::ins
