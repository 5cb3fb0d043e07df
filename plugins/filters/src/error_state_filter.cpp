// The shared error-state filter; see error_state_filter.hpp.
#include <slvnav_filters/error_state_filter.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <limits>
#include <string>

namespace slvnav::filters {
namespace {

void fill_sigmas(const MeasMatrix& HPH, const MeasMatrix& U, int dim, UpdateResult& r) {
  for (int i = 0; i < dim; ++i) {
    r.innovation_sigma(i) = std::sqrt(std::max(0.0, HPH(i, i) + U(i, i)));
    r.noise_sigma(i) = std::sqrt(std::max(0.0, U(i, i)));
  }
}

// C = A B column by column as sums of A's columns, C.col(j) = sum_k A.col(k) B(k, j), k in order. The packets of
// one column of C stay in registers while k runs: one broadcast of B(k, j) and rows/2 multiply-adds a step. Eigen's
// lazyProduct runs the k loop once per packet of C, reloading and broadcasting B(k, j) each time (predict took 1.3x
// the instructions with it, callgrind), and its default product picks the blocked GEMM, whose packing costs more
// than products of these sizes. A's row count is fixed (9, 18 or 24); its columns and B's may be dynamic (updates of
// more than 6 rows).
//
// kSkipZeros, for a B with zero entries (a Jacobian's or a transition's transpose: the paper's relative pose
// touches 6 of the 18 states, a transition's attitude rows 9 of 18): the terms of a zero B(k, j) are left out,
// which changes no coefficient (x + 0 = x; only the sign of a sum that is exactly zero could differ, and, with a
// non-finite A, a NaN that 0 * inf would have made); a column of B without a nonzero entry gives a zero column.
// Not for dense operands: the test of each entry costs more than it saves there.
template <bool kSkipZeros = false, typename DA, typename DB>
Eigen::Matrix<double, DA::RowsAtCompileTime, DB::ColsAtCompileTime, 0, DA::MaxRowsAtCompileTime,
              DB::MaxColsAtCompileTime>
column_product(const Eigen::MatrixBase<DA>& a, const Eigen::MatrixBase<DB>& b) {
  using Column = Eigen::Matrix<double, DA::RowsAtCompileTime, 1, 0, DA::MaxRowsAtCompileTime, 1>;
  Eigen::Matrix<double, DA::RowsAtCompileTime, DB::ColsAtCompileTime, 0, DA::MaxRowsAtCompileTime,
                DB::MaxColsAtCompileTime>
      c(a.rows(), b.cols());
  for (Eigen::Index j = 0; j < b.cols(); ++j) {
    Eigen::Index k = 0;
    if (kSkipZeros) {
      while (k < a.cols() && b(k, j) == 0.0) ++k;
      if (k == a.cols()) {
        c.col(j).setZero();
        continue;
      }
    }
    Column acc = a.col(k) * b(k, j);
    for (++k; k < a.cols(); ++k)
      if (!kSkipZeros || b(k, j) != 0.0) acc += a.col(k) * b(k, j);
    c.col(j) = acc;
  }
  return c;
}

bool has_diagonal_bias_rows(const ErrorMatrix& Phi) {
  // Rows 9-17 (eps_b, eps_r, nabla) of a transition from eqs 22-25 are diagonal: the biases evolve on their own.
  // Checked on every transition (162 comparisons, a few percent of the dense product it saves) so that a
  // propagator with another error model still gets the exact dense update.
  constexpr int kB = err::kGyroBias;
  constexpr int kNb = kErrorDim - kB;
  if (!Phi.bottomLeftCorner<kNb, kB>().isZero(0.0)) return false;
  for (int j = 0; j < kNb; ++j)
    for (int i = 0; i < kNb; ++i)
      if (i != j && Phi(kB + i, kB + j) != 0.0) return false;
  return true;
}

// Eq 42 for any Phi (a propagator whose bias rows are not diagonal): the plain dense products.
void predict_general(const ErrorMatrix& Phi, const ErrorMatrix& Qd, ErrorMatrix& P,
                     Eigen::Matrix<double, kErrorDim, kCloneDim>* P_xc) {
  const ErrorMatrix P_new = Phi * P * Phi.transpose() + Qd;
  P = 0.5 * (P_new + P_new.transpose());
  if (P_xc != nullptr) *P_xc = (Phi * *P_xc).eval();
}

}  // namespace

Status ErrorStateFilter::configure(const FilterConfig& config) {
  config_ = config;
  gate_threshold_[0] = std::numeric_limits<double>::infinity();
  for (int m = 1; m <= kMaxMeasDim; ++m) {
    gate_threshold_[m] = chi_square_quantile(m, config.gate_probability);  // infinity at 1: no gate
  }
  return Status::ok();
}

Status ErrorStateFilter::initialize(const ErrorMatrix& P0) {
  if (!P0.allFinite()) return Status::error("initial covariance P0 is not finite");
  if ((P0 - P0.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, P0.cwiseAbs().maxCoeff())) {
    return Status::error("initial covariance P0 is not symmetric");
  }
  Eigen::LLT<ErrorMatrix> llt(P0);
  if (llt.info() != Eigen::Success) return Status::error("initial covariance P0 is not positive definite");
  P_ = 0.5 * (P0 + P0.transpose());
  clone_valid_ = false;
  P_xc_.setZero();
  P_cc_.setZero();
  blocks_.clear();
  stats_ = FilterStats{};
  return Status::ok();
}

void ErrorStateFilter::predict(const ErrorTransition& tr) {
  // eq 42 (with docs/math.md §4: Qd = Gamma (q/T) Gamma^T or Van Loan, supplied by the propagator).
  // The clone is a copy of past states: it does not move, only its correlation with the present does (P_xc).
  if (!has_diagonal_bias_rows(tr.Phi)) {
    predict_general(tr.Phi, tr.Qd, P_, clone_valid_ ? &P_xc_ : nullptr);
    return;
  }
  // Phi = [[A, B], [0, D]] on [nav (phi dv dP) | biases], D diagonal; with P = [[P11, P12], [P12^T, P22]] and
  // F = [A, B] (rows 0-8 of Phi):
  //   Phi P Phi^T = [[F G, M2 D], [., D P22 D]],  G = P F^T = [M1^T; M2^T] (P symmetric),
  //   M1 = A P11 + B P12^T,  M2 = A P12 + B P22:
  // an 18 x 18 x 9 and a 9 x 18 x 9 product instead of two 18x18x18 (G's 18 rows fill SSE2 packets, the 9x9x9
  // products of M1 and M2 did not). Only the upper triangle is formed; the lower is its transpose, so P stays
  // exactly symmetric.
  constexpr int kN = err::kGyroBias;  // 9 navigation states
  constexpr int kB = kErrorDim - kN;  // 9 bias states
  using NavMatrix = Eigen::Matrix<double, kN, kN>;
  const auto F = tr.Phi.topRows<kN>();
  const Eigen::Matrix<double, kB, 1> d = tr.Phi.bottomRightCorner<kB, kB>().diagonal();
  const Eigen::Matrix<double, kErrorDim, kN> G = column_product<true>(P_, F.transpose());
  const NavMatrix P22 = P_.bottomRightCorner<kB, kB>();
  const NavMatrix T11 = column_product(F, G);
  const NavMatrix T12 = G.bottomRows<kB>().transpose() * d.asDiagonal();
  const NavMatrix T22 = d.asDiagonal() * P22 * d.asDiagonal();
  const auto Q = tr.Qd;
  P_.topLeftCorner<kN, kN>() = 0.5 * (T11 + T11.transpose()) + 0.5 * (Q.topLeftCorner<kN, kN>() +
                                                                     Q.topLeftCorner<kN, kN>().transpose());
  P_.topRightCorner<kN, kB>() = T12 + 0.5 * (Q.topRightCorner<kN, kB>() + Q.bottomLeftCorner<kB, kN>().transpose());
  P_.bottomRightCorner<kB, kB>() = 0.5 * (T22 + T22.transpose()) + 0.5 * (Q.bottomRightCorner<kB, kB>() +
                                                                         Q.bottomRightCorner<kB, kB>().transpose());
  P_.bottomLeftCorner<kB, kN>() = P_.topRightCorner<kN, kB>().transpose();
  if (clone_valid_) {
    const Eigen::Matrix<double, kN, kCloneDim> X1 = column_product(F, P_xc_);  // A P_xc,nav + B P_xc,bias
    P_xc_.bottomRows<kB>() = d.asDiagonal() * P_xc_.bottomRows<kB>();
    P_xc_.topRows<kN>() = X1;
  }
}

AugMatrix ErrorStateFilter::augmented_covariance() const {
  AugMatrix Pa = AugMatrix::Zero();
  Pa.topLeftCorner<kErrorDim, kErrorDim>() = P_;
  if (clone_valid_) {
    Pa.topRightCorner<kErrorDim, kCloneDim>() = P_xc_;
    Pa.bottomLeftCorner<kCloneDim, kErrorDim>() = P_xc_.transpose();
    Pa.bottomRightCorner<kCloneDim, kCloneDim>() = P_cc_;
  }
  return Pa;
}

void ErrorStateFilter::clone_now() {
  // docs/math.md §5.4 a: the clone is [phi, dP] of the corrected estimate at this epoch; its error equals the current
  // states 0-2 and 6-8, hence the copied rows and columns.
  for (int j = 0; j < kCloneDim; ++j) {
    P_xc_.col(j) = P_.col(kCloneIndex[j]);
    for (int i = 0; i < kCloneDim; ++i) P_cc_(i, j) = P_(kCloneIndex[i], kCloneIndex[j]);
  }
  clone_valid_ = true;
}

ErrorStateFilter::NoiseBlock* ErrorStateFilter::find_block(const Linearization& m) {
  // update() has checked source >= 0 and 1 <= dim <= 6; the engine numbers a method's aiding entries from 0.
  const std::size_t index = static_cast<std::size_t>(m.source);
  if (index >= blocks_.size()) blocks_.resize(index + 1);
  NoiseBlock& block = blocks_[index][static_cast<std::size_t>(m.dim)];
  if (!block.used) {
    block.used = true;
    block.U.setZero();
    block.U.topLeftCorner(m.dim, m.dim) = config_.r_scale * m.R.topLeftCorner(m.dim, m.dim);
  }
  return &block;
}

const MeasMatrix* ErrorStateFilter::adapted_noise(int source, int dim) const {
  if (source < 0 || static_cast<std::size_t>(source) >= blocks_.size() || dim < 1 || dim > kMaxMeasDim) return nullptr;
  const NoiseBlock& b = blocks_[static_cast<std::size_t>(source)][static_cast<std::size_t>(dim)];
  return b.used ? &b.U : nullptr;
}

template <int N>
UpdateResult ErrorStateFilter::update_dispatch(Eigen::Matrix<double, N, N>& P,
                                               const Eigen::Matrix<double, Eigen::Dynamic, N, 0, kMaxMeasDim, N>& H,
                                               const Linearization& lin, Eigen::Matrix<double, N, 1>& x) {
  // Eigen picks its blocked GEMM for the dynamic-size products of 18 x 18 x m (packing both operands); with m known
  // at compile time every product and solve is fixed-size, on registers.
  switch (lin.dim) {
    case 1: return update_impl<N, 1>(P, H, lin, x);
    case 2: return update_impl<N, 2>(P, H, lin, x);
    case 3: return update_impl<N, 3>(P, H, lin, x);
    case 4: return update_impl<N, 4>(P, H, lin, x);
    case 5: return update_impl<N, 5>(P, H, lin, x);
    case 6: return update_impl<N, 6>(P, H, lin, x);
    default: return update_impl<N, Eigen::Dynamic>(P, H, lin, x);
  }
}

template <int N, int M>
UpdateResult ErrorStateFilter::update_impl(Eigen::Matrix<double, N, N>& P, const Jacobian<N, M>& H,
                                           const Linearization& lin, Eigen::Matrix<double, N, 1>& x) {
  constexpr int kMaxM = M == Eigen::Dynamic ? kMaxMeasDim : M;
  using SMatrix = Eigen::Matrix<double, M, M, 0, kMaxM, kMaxM>;
  using SVector = Eigen::Matrix<double, M, 1, 0, kMaxM, 1>;
  using KMatrix = Eigen::Matrix<double, N, M, 0, N, kMaxM>;
  const int m = lin.dim;
  UpdateResult res;
  res.dim = m;
  x.setZero();

  const KMatrix PHt = column_product<true>(P, H.transpose());
  const SMatrix HPHm = H.lazyProduct(PHt);
  MeasMatrix HPH = MeasMatrix::Zero();
  HPH.template topLeftCorner<M, M>(m, m) = HPHm;
  // Closed-loop filter: the prior error estimate is zero, so the innovation is the residual itself (eq 43).
  MeasVector eps = MeasVector::Zero();
  eps.head(m) = lin.z.head(m);
  res.innovation = eps;
  const SVector eps_m = eps.template head<M>(m);
  MeasMatrix U0 = MeasMatrix::Zero();
  U0.topLeftCorner(m, m) = config_.r_scale * lin.R.topLeftCorner(m, m);

  NoiseBlock* block = config_.noise.adaptive() ? find_block(lin) : nullptr;
  const MeasMatrix& U_prev = block != nullptr ? block->U : U0;  // read only before block->U is replaced
  const double threshold = gate_threshold_[m];

  SMatrix S;
  Eigen::LLT<SMatrix> llt;
  SVector Sinv_eps;
  bool pre_gated = false;

  if (config_.gate_order == GateOrder::kBeforeAdapt && block != nullptr) {
    // docs/math.md §6.3 as first written: the pre-gate uses the previous U; a rejected epoch does not adapt.
    S = HPHm + U_prev.template topLeftCorner<M, M>(m, m);
    llt.compute(S);
    if (llt.info() != Eigen::Success) {
      fill_sigmas(HPH, U_prev, m, res);
      ++stats_.skipped_not_pd;
      res.outcome = Outcome::kNotPositiveDefinite;
      return res;
    }
    Sinv_eps = llt.solve(eps_m);
    res.nis = eps_m.dot(Sinv_eps);
    if (res.nis > threshold) {
      fill_sigmas(HPH, U_prev, m, res);
      ++block->epochs;
      ++stats_.rejected_gate;
      ++stats_.consecutive_rejections;
      res.outcome = Outcome::kGate;
      return res;
    }
    pre_gated = true;
  }

  MeasMatrix U = U0;
  if (block != nullptr) {
    NoiseStepInfo info;
    U = estimate_noise(U_prev, U0, eps, HPH, config_.noise, block->epochs, m, info);
    ++block->epochs;
    stats_.clamped_floor += info.clamped_floor;
    stats_.clamped_ceiling += info.clamped_ceiling;
    stats_.held_warmup += info.held_warmup;
    stats_.eq44_pd_guard += info.pd_guard ? 1 : 0;
    stats_.eq44_pd_guard_eigenvalues += info.pd_guard_eigenvalues;
    // Ours, an invariant check: both estimators return a positive definite U (the paper's through the PD guard,
    // the robust one by construction); one that does not is a bug, counted, and the epoch is skipped with the last
    // definite U kept, as for an S that is not definite. The fault soak asserts the count stays zero.
    if (!is_positive_definite(U, m)) {
      fill_sigmas(HPH, U_prev, m, res);  // the U kept: the new one may have negative variances
      ++stats_.noise_not_pd;
      res.outcome = Outcome::kNotPositiveDefinite;
      return res;
    }
  }

  const SMatrix U_m = U.template topLeftCorner<M, M>(m, m);
  S = HPHm + U_m;
  llt.compute(S);
  fill_sigmas(HPH, U, m, res);
  if (llt.info() != Eigen::Success) {
    ++stats_.skipped_not_pd;
    res.outcome = Outcome::kNotPositiveDefinite;
    return res;  // U not committed: keep the last definite estimate
  }
  Sinv_eps = llt.solve(eps_m);
  res.nis = eps_m.dot(Sinv_eps);
  // docs/math.md §10.1: the adapted U is kept even when the gate rejects this epoch; otherwise a U0 far below the real
  // noise would never grow and the filter would silently become INS-only.
  if (block != nullptr) block->U = U;
  if (!pre_gated && res.nis > threshold) {
    ++stats_.rejected_gate;
    ++stats_.consecutive_rejections;
    res.outcome = Outcome::kGate;
    return res;
  }

  // eq 43: K = P H^T S^-1, x = K eps, Joseph form P = (I - K H) P (I - K H)^T + K U K^T, then symmetrised.
  // K row by row: each is a solve of one m-vector, which Eigen unrolls at a fixed m (the m x N right-hand side
  // would take its blocked triangular solver, a sixth of the update's instructions).
  KMatrix K(N, m);
  for (int i = 0; i < N; ++i) K.row(i) = llt.solve(PHt.row(i).transpose()).transpose();
  x = K.lazyProduct(eps_m);
  // The Joseph form is regrouped, not replaced. With L = (I - K H) P = P - K (P H^T)^T (P is symmetric):
  //   (I - K H) P (I - K H)^T + K U K^T = L - L H^T K^T + K U K^T = L + (K U - L H^T) K^T,
  // an identity for any K, so the form keeps its tolerance of gain errors; every product has inner dimension m:
  // 3 N^2 m + N m^2 multiplications instead of 2 N^3 + 2 N^2 m + N m^2 (2.5x fewer at 18 x 6). Not further to
  // L + (K S - P H^T) K^T (with L H^T = P H^T - K H P H^T): that cancels K S against P H^T, and the 10^4 updates
  // of JosephFormKeepsCovarianceSymmetricPositiveDefinite (P over twelve decades) then lose definiteness.
  const Eigen::Matrix<double, N, N> L = P - column_product(K, PHt.transpose());
  const KMatrix W = K.lazyProduct(U_m) - column_product<true>(L, H.transpose());
  const Eigen::Matrix<double, N, N> P_new = L + column_product(W, K.transpose());
  P = 0.5 * (P_new + P_new.transpose());
  ++stats_.accepted;
  stats_.consecutive_rejections = 0;
  res.accepted = true;
  return res;
}

UpdateResult ErrorStateFilter::update(const Linearization& lin, ErrorVector& dx) {
  dx.setZero();
  UpdateResult res;
  res.dim = lin.dim;
  const int m = lin.dim;
  if (m < 0 || m > kMaxMeasDim) {
    res.outcome = Outcome::kBadDimension;
    return res;
  }
  if (lin.source < 0) {
    res.outcome = Outcome::kBadSource;
    return res;
  }
  if (m == 0) {
    if (lin.clone_after_update) clone_now();
    res.outcome = Outcome::kEmpty;
    return res;
  }
  ++stats_.updates;
  const bool finite = lin.z.head(m).allFinite() && lin.R.topLeftCorner(m, m).allFinite() &&
                      lin.H.topRows(m).allFinite() && (!lin.uses_clone || lin.H_clone.topRows(m).allFinite());
  if (!finite) {
    ++stats_.skipped_non_finite;
    res.outcome = Outcome::kNonFinite;
  } else if (lin.uses_clone && !clone_valid_) {
    ++stats_.skipped_no_clone;
    res.outcome = Outcome::kNoClone;
  } else if (!clone_valid_) {
    using HMatrix = Eigen::Matrix<double, Eigen::Dynamic, kErrorDim, 0, kMaxMeasDim, kErrorDim>;
    const HMatrix H = lin.H.topRows(m);
    ErrorVector x;
    res = update_dispatch<kErrorDim>(P_, H, lin, x);
    if (res.accepted) dx = x;
  } else {
    using HMatrix = Eigen::Matrix<double, Eigen::Dynamic, kAugDim, 0, kMaxMeasDim, kAugDim>;
    HMatrix Ha(m, kAugDim);
    Ha.leftCols<kErrorDim>() = lin.H.topRows(m);
    // With a clone held every update is the 24-state one, also when its rows do not read the clone (H_clone = 0):
    // correcting the present moves its correlation with the clone to (I - K_x H) P_xc, which the 18-state form
    // would leave stale for the next clone-using update to weigh.
    if (lin.uses_clone) Ha.rightCols<kCloneDim>() = lin.H_clone.topRows(m);
    else Ha.rightCols<kCloneDim>().setZero();
    AugMatrix Pa = augmented_covariance();
    Eigen::Matrix<double, kAugDim, 1> x;
    res = update_dispatch<kAugDim>(Pa, Ha, lin, x);
    if (res.accepted) {
      P_ = Pa.topLeftCorner<kErrorDim, kErrorDim>();
      P_xc_ = Pa.topRightCorner<kErrorDim, kCloneDim>();
      // The clone's own correction x.tail<6>() is discarded: the models that use a clone re-clone at this epoch
      // (clone_after_update), which replaces the clone by the corrected present state. An update that does not
      // read the clone is followed by no re-clone: the clone stays the estimate it was, so its error, and P_cc,
      // are unchanged (the 24-state P_cc would be that of a corrected clone).
      if (lin.uses_clone) P_cc_ = Pa.bottomRightCorner<kCloneDim, kCloneDim>();
      dx = x.head<kErrorDim>();
    }
  }
  if (lin.clone_after_update) clone_now();
  return res;
}

}  // namespace slvnav::filters
