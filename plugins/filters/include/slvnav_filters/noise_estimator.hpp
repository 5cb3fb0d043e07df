// slvnav filters: the Sage-Husa measurement-noise estimators (paper eq 44; docs/math.md §6, §10.1, §10.7).
//
// Called by ErrorStateFilter::update() once per epoch that has a measurement, before the gain is formed (eq 43
// order). All matrices are the leading dim x dim block of kMaxMeasDim-square fixed-size storage, in the model's
// channel units (e.g. rad of half-angle and m for relative_pose_paper). Nothing here allocates.
#pragma once

#include <slvnav/nav_state.hpp>

#include <array>

namespace slvnav::filters {

using MeasVector = Linearization::Vector;  ///< kMaxMeasDim x 1, rows beyond dim unused
using MeasMatrix = Linearization::Matrix;  ///< kMaxMeasDim square, rows/cols beyond dim unused
using ChannelArray = std::array<double, kMaxMeasDim>;

/// How U is adapted (parameter `estimator`).
enum class EstimatorMode {
  kRobust,  ///< diagonal, per channel, clamped between floor and ceiling (docs/math.md §6.2 PSINS style, §6.3)
  kPaper,   ///< eq 44 exactly on the full matrix (the paper's method); only when its result is not positive
            ///< definite, the PD guard (eq44_pd_guard) raises its non-positive eigenvalues. No floor, ceiling or
            ///< warm-up: those are the robust mode's (ours).
};

/// The PD guard's eigenvalue margin, relative to the largest |eigenvalue| of eq 44's result: a numerical margin
/// (U's condition number stays <= 1e9, so its Cholesky succeeds in double precision), not a noise level.
inline constexpr double kEq44PdGuardRelativeFloor = 1e-9;

/// Settings of both modes (warmup_updates, the factors and the sigmas are used by the robust mode only).
/// beta_i = 0 means channel i is never adapted and stays at the nominal U0.
struct NoiseEstimatorConfig {
  EstimatorMode mode = EstimatorMode::kRobust;
  ChannelArray beta{};            ///< forgetting factors, each in [0, 1] (eq 45 with 6 entries, docs/math.md §5.1)
  int warmup_updates = 20;        ///< N_w: epochs per block during which a channel is held while HPH >> U
  double u_min_factor = 0.25;     ///< floor = u_min_factor * U0_ii (docs/math.md §6.3)
  double u_max_factor = 1.0e4;    ///< ceiling = u_max_factor * U0_ii ((100)^2, §6.3; see §10.7)
  ChannelArray floor_sigma{};     ///< absolute std floor per channel (0 = unused); floor = max(factor, sigma^2)
  ChannelArray ceiling_sigma{};   ///< absolute std ceiling per channel (0 = unused); ceiling = max(factor, sigma^2)

  bool adaptive() const {
    for (double b : beta) {
      if (b > 0.0) return true;
    }
    return false;
  }
};

/// What one estimator step did, for the filter's counters.
struct NoiseStepInfo {
  int clamped_floor = 0;     ///< channels whose estimate fell below the floor (robust mode)
  int clamped_ceiling = 0;   ///< channels whose estimate rose above the ceiling
  int held_warmup = 0;       ///< channels not adapted because of the warm-up rule
  bool pd_guard = false;     ///< paper mode: eq 44's result was not positive definite and the PD guard fired
  int pd_guard_eigenvalues = 0;  ///< eigenvalues the guard raised (0 when it did not fire)
};

/// Eq 44 elementwise with diagonal beta (docs/math.md §6):
///   U_ij = sqrt((1-b_i)(1-b_j)) U_prev_ij + sqrt(b_i b_j) (eps_i eps_j - HPH_ij), then symmetrised.
/// No safeguard: the result may be indefinite (docs/math.md §6.1, TV-F large-P case).
MeasMatrix sage_husa_eq44(const MeasMatrix& U_prev, const MeasVector& eps, const MeasMatrix& HPH,
                          const ChannelArray& beta, int dim);

/// The robust per-channel estimator (docs/math.md §6.3 robust_diag with the §10.1 warm-up rule):
///   r_i = (1-b_i) U_prev_ii + b_i (eps_i^2 - HPH_ii);  U_ii = clamp(r_i, floor_i, ceiling_i).
/// A channel is held (not adapted) while epochs < warmup_updates and HPH_ii > (1-b_i)/b_i U_prev_ii, the
/// §6.1 threshold beyond which eq 44 can go negative. Channels with b_i = 0 take U0_ii. Off-diagonals keep the
/// correlation structure of U0 (zero for the paper's diagonal R), so U stays positive definite.
/// `epochs` counts the block's epochs with a measurement so far (before this one).
MeasMatrix sage_husa_robust(const MeasMatrix& U_prev, const MeasMatrix& U0, const MeasVector& eps,
                            const MeasMatrix& HPH, const NoiseEstimatorConfig& config, int epochs, int dim,
                            NoiseStepInfo& info);

/// The PD guard, the one addition to the paper's eq 44 (docs/math.md §6.1: eq 44 can make U indefinite, and then S =
/// HPH + U need not be positive definite and the update is impossible). If the leading dim x dim block of U passes
/// the Cholesky test it is left untouched (bit for bit) and false is returned. Otherwise every eigenvalue below
/// f = kEq44PdGuardRelativeFloor * max|lambda| is raised to f, U <- U + sum_i (f - lambda_i) v_i v_i^T (the
/// Frobenius-nearest matrix with eigenvalues >= f, Higham 1988; the eigen-directions above f are not changed),
/// symmetrised; `raised` gets the number of eigenvalues raised, and true is returned.
bool eq44_pd_guard(MeasMatrix& U, int dim, int& raised);

/// The mode's estimate: robust, or eq 44 followed by the PD guard (paper).
MeasMatrix estimate_noise(const MeasMatrix& U_prev, const MeasMatrix& U0, const MeasVector& eps,
                          const MeasMatrix& HPH, const NoiseEstimatorConfig& config, int epochs, int dim,
                          NoiseStepInfo& info);

/// Floor and ceiling of channel i for nominal variance U0_ii.
double noise_floor(const NoiseEstimatorConfig& config, double U0_ii, int i);
double noise_ceiling(const NoiseEstimatorConfig& config, double U0_ii, int i);

/// Cholesky test of the leading dim x dim block.
bool is_positive_definite(const MeasMatrix& A, int dim);

}  // namespace slvnav::filters
