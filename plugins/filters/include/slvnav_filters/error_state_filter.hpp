// slvnav filters: the one error-state Kalman filter behind kalman_filter, sage_husa_filter and
// adaptive_sage_husa_filter (paper eqs 42-45; docs/math.md §4, §5.4 a, §6, §10.1, §10.7).
//
// Who calls what: the engine calls initialize(P0) with the propagator's P0, predict() with the propagator's
// ErrorTransition before each update, and update() with a measurement model's Linearization; it feeds the returned
// dx back through Propagator::correct(). The filter is closed-loop: its own error estimate is zero before every
// update (x = 0, so the innovation is eps = z), and zero again after the feedback.
//
// Error state: the SDK's 18 states [phi dv dP eps_b eps_r nabla] (rad, m/s, m, rad/s, rad/s, m/s^2).
// Measurements: up to 6 channels in the model's units; U (the measurement noise the gain uses) is the model's
// nominal R times r_scale, adapted by the Sage-Husa estimator when any beta > 0.
//
// Stochastic cloning (docs/math.md §5.4 a): when a Linearization sets clone_after_update, the filter copies the rows and
// columns of [phi, dP] (indices 0-2, 6-8) into a 6-state clone after that update; predict() then carries the
// cross-covariance P_xc <- Phi P_xc while the clone block stays static, and a later update with uses_clone uses the
// augmented [H H_clone] on the 24-state covariance. Without clones only the 18-state path runs.
#pragma once

#include <slvnav_filters/noise_estimator.hpp>

#include <slvnav/chi_square.hpp>
#include <slvnav/nav_state.hpp>
#include <slvnav/status.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace slvnav::filters {

inline constexpr int kAugDim = kErrorDim + kCloneDim;
using AugMatrix = Eigen::Matrix<double, kAugDim, kAugDim>;
/// Error-state indices of the cloned [phi, dP] in clone order.
inline constexpr int kCloneIndex[kCloneDim] = {err::kAtt, err::kAtt + 1, err::kAtt + 2,
                                               err::kPos, err::kPos + 1, err::kPos + 2};

/// Order of the innovation gate and the noise adaptation (parameter `gate_order`).
enum class GateOrder {
  kAfterAdapt,   ///< docs/math.md §10.1: adapt U first, gate with the adapted U; cannot lock itself out
  kBeforeAdapt,  ///< docs/math.md §6.3 as first written: gate with the previous U, adapt only accepted epochs
};

struct FilterConfig {
  NoiseEstimatorConfig noise;     ///< beta all zero = fixed U (kalman_filter)
  /// Chi-square gate probability; 1 disables the gate. The gate is OUR safeguard, not the paper's (its KF and
  /// Sage-Husa filters have none; config/paper sets 1); the default keeps it on for every other use.
  double gate_probability = 0.999;
  GateOrder gate_order = GateOrder::kAfterAdapt;
  double r_scale = 1.0;           ///< U0 = r_scale * Linearization::R
};

/// Counters over a run (also summed into summary.json by the plugin in stop()).
struct FilterStats {
  std::int64_t updates = 0;           ///< update() calls with dim > 0
  std::int64_t accepted = 0;
  std::int64_t rejected_gate = 0;     ///< innovation gate
  std::int64_t skipped_not_pd = 0;    ///< S not positive definite
  std::int64_t noise_not_pd = 0;      ///< the adapted U not positive definite (epoch skipped, U not kept)
  std::int64_t skipped_non_finite = 0;
  std::int64_t skipped_no_clone = 0;  ///< uses_clone without a clone
  std::int64_t eq44_pd_guard = 0;     ///< paper mode: epochs whose eq 44 result was not PD (the guard fired)
  std::int64_t eq44_pd_guard_eigenvalues = 0;  ///< eigenvalues the PD guard raised, over those epochs
  std::int64_t clamped_floor = 0;     ///< channel-epochs clamped at the floor
  std::int64_t clamped_ceiling = 0;   ///< channel-epochs clamped at the ceiling
  std::int64_t held_warmup = 0;       ///< channel-epochs held by the warm-up rule
  std::int64_t consecutive_rejections = 0;  ///< current run of gate rejections (lock-out indicator)
};

/// The chi-square quantile (slvnav/chi_square.hpp), also as filters::chi_square_quantile.
using slvnav::chi_square_quantile;

class ErrorStateFilter {
 public:
  /// Takes a configuration within kKalmanFilterParams' declaration (read_filter_config() reads one from checked
  /// parameters); computes the gate thresholds.
  Status configure(const FilterConfig& config);
  /// P0 must be finite, symmetric and positive definite. Clears clones and adapted noise.
  Status initialize(const ErrorMatrix& P0);
  /// Eq 42: P = Phi P Phi^T + Qd (Qd already contains Gamma Q Gamma^T, docs/math.md §4); clone cross-covariance
  /// P_xc = Phi P_xc. When rows 9-17 of Phi are diagonal (eqs 22-25: the biases evolve on their own, as in every
  /// ins_error_model transition) the products run on the 9x9 blocks with a diagonal bias block; any other Phi
  /// takes the dense products. P is exactly symmetric afterwards, Qd is symmetrised.
  void predict(const ErrorTransition& transition);
  /// Eqs 43-44 with the estimator of FilterConfig and the chi-square gate (ours; none when gate_probability = 1).
  /// dx gets the 18-state correction on acceptance, zero otherwise (the covariance is then unchanged). A
  /// Linearization with dim = 0 only serves clone_after_update (a model's first epoch).
  UpdateResult update(const Linearization& measurement, ErrorVector& dx);

  const ErrorMatrix& covariance() const { return P_; }
  bool has_clone() const { return clone_valid_; }
  /// [[P, P_xc], [P_xc^T, P_cc]]; the clone part is zero when there is no clone.
  AugMatrix augmented_covariance() const;
  const FilterStats& stats() const { return stats_; }
  const FilterConfig& config() const { return config_; }
  /// Gate threshold for dim channels (infinity when the gate is off).
  double gate_threshold(int dim) const { return gate_threshold_[dim]; }
  /// The adapted U last used for `dim`-channel measurements of this source (Linearization::source, the method's
  /// aiding entry), or nullptr if none is kept (no adaptive update of that shape yet, or fixed U).
  const MeasMatrix* adapted_noise(int source, int dim) const;

 private:
  /// Adapted U of one aiding source (Linearization::source, set by the engine) and measurement dimension: each
  /// aiding entry of a method has its own channels, whatever its nominal R does from epoch to epoch; a model that
  /// emits measurements of two shapes (e.g. relative_pose_clone: 3 rows at a pair's first frame, 6 at its second)
  /// has one block per shape, because channel i means something else in each.
  struct NoiseBlock {
    bool used = false;
    MeasMatrix U = MeasMatrix::Zero();
    int epochs = 0;  ///< epochs with a measurement so far
  };

  /// The rows of H a measurement of M channels reads (M = Eigen::Dynamic: any dim up to kMaxMeasDim; Eigen stores
  /// a single row row-major).
  template <int N, int M>
  using Jacobian = Eigen::Matrix<double, M, N, M == 1 ? Eigen::RowMajor : Eigen::ColMajor,
                                 M == Eigen::Dynamic ? kMaxMeasDim : M, N>;
  /// Dispatches on lin.dim: 1..6 channels (every shipped model; the paper's relative pose has 6) run update_impl
  /// with a compile-time M, every product fixed-size (no GEMM packing); 7..kMaxMeasDim run it with Dynamic M.
  template <int N>
  UpdateResult update_dispatch(Eigen::Matrix<double, N, N>& P,
                               const Eigen::Matrix<double, Eigen::Dynamic, N, 0, kMaxMeasDim, N>& H,
                               const Linearization& lin, Eigen::Matrix<double, N, 1>& x);
  /// One update on an N-state covariance P (18, or 24 with the clone), exactly symmetric on entry and on return.
  template <int N, int M>
  UpdateResult update_impl(Eigen::Matrix<double, N, N>& P, const Jacobian<N, M>& H, const Linearization& lin,
                           Eigen::Matrix<double, N, 1>& x);
  NoiseBlock* find_block(const Linearization& m);
  void clone_now();

  FilterConfig config_;
  double gate_threshold_[kMaxMeasDim + 1] = {};
  ErrorMatrix P_ = ErrorMatrix::Identity();
  bool clone_valid_ = false;
  Eigen::Matrix<double, kErrorDim, kCloneDim> P_xc_ = Eigen::Matrix<double, kErrorDim, kCloneDim>::Zero();
  Eigen::Matrix<double, kCloneDim, kCloneDim> P_cc_ = Eigen::Matrix<double, kCloneDim, kCloneDim>::Zero();
  using SourceBlocks = std::array<NoiseBlock, kMaxMeasDim + 1>;  ///< indexed by dim
  std::vector<SourceBlocks> blocks_;  ///< indexed by source; grows only when a new source first appears
  FilterStats stats_;
};

}  // namespace slvnav::filters
