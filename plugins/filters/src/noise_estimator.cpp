// Sage-Husa noise estimators; see noise_estimator.hpp.
#include <slvnav_filters/noise_estimator.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace slvnav::filters {

MeasMatrix sage_husa_eq44(const MeasMatrix& U_prev, const MeasVector& eps, const MeasMatrix& HPH,
                          const ChannelArray& beta, int dim) {
  MeasMatrix U = MeasMatrix::Zero();
  for (int i = 0; i < dim; ++i) {
    for (int j = 0; j < dim; ++j) {
      // eq 44 with diagonal beta: sqrt(I-b) U sqrt(I-b) + sqrt(b) (eps eps^T - H P H^T) sqrt(b), elementwise.
      const double keep = std::sqrt((1.0 - beta[i]) * (1.0 - beta[j]));
      const double gain = std::sqrt(beta[i] * beta[j]);
      U(i, j) = keep * U_prev(i, j) + gain * (eps(i) * eps(j) - HPH(i, j));
    }
  }
  // HPH is symmetric only to rounding; the estimate must be exactly symmetric for the Cholesky check. Only the
  // dim x dim block is non-zero (the whole 16 x 16 transpose cost more than eq 44 itself).
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxMeasDim, kMaxMeasDim>;
  const Block Ut = U.topLeftCorner(dim, dim).transpose();
  U.topLeftCorner(dim, dim) = 0.5 * (U.topLeftCorner(dim, dim) + Ut);
  return U;
}

double noise_floor(const NoiseEstimatorConfig& config, double U0_ii, int i) {
  return std::max(config.u_min_factor * U0_ii, config.floor_sigma[i] * config.floor_sigma[i]);
}

double noise_ceiling(const NoiseEstimatorConfig& config, double U0_ii, int i) {
  return std::max(config.u_max_factor * U0_ii, config.ceiling_sigma[i] * config.ceiling_sigma[i]);
}

MeasMatrix sage_husa_robust(const MeasMatrix& U_prev, const MeasMatrix& U0, const MeasVector& eps,
                            const MeasMatrix& HPH, const NoiseEstimatorConfig& config, int epochs, int dim,
                            NoiseStepInfo& info) {
  MeasVector diag = MeasVector::Zero();
  for (int i = 0; i < dim; ++i) {
    const double b = config.beta[i];
    if (b <= 0.0) {
      diag(i) = U0(i, i);  // a channel with beta = 0 stays at the nominal U0 (docs/math.md §7, beta matrix)
      continue;
    }
    // §6.1: beyond HPH_ii > (1-b)/b U_ii eq 44 goes negative for small innovations; §10.1: hold the channel only
    // during the first N_w epochs while that holds, so that a U0 far below the true noise is still adapted.
    if (epochs < config.warmup_updates && HPH(i, i) > (1.0 - b) / b * U_prev(i, i)) {
      diag(i) = U_prev(i, i);
      ++info.held_warmup;
      continue;
    }
    const double r = (1.0 - b) * U_prev(i, i) + b * (eps(i) * eps(i) - HPH(i, i));
    const double lo = noise_floor(config, U0(i, i), i);
    const double hi = noise_ceiling(config, U0(i, i), i);
    if (r < lo) {
      diag(i) = lo;
      ++info.clamped_floor;
    } else if (r > hi) {
      diag(i) = hi;
      ++info.clamped_ceiling;
    } else {
      diag(i) = r;
    }
  }
  // Keep U0's correlation structure (none for a diagonal R): U = D^1/2 C0 D^1/2 stays positive definite.
  MeasMatrix U = MeasMatrix::Zero();
  for (int i = 0; i < dim; ++i) {
    U(i, i) = diag(i);
    for (int j = 0; j < i; ++j) {
      if (U0(i, j) == 0.0) continue;
      const double corr = U0(i, j) / std::sqrt(U0(i, i) * U0(j, j));
      U(i, j) = U(j, i) = corr * std::sqrt(diag(i) * diag(j));
    }
  }
  return U;
}

bool is_positive_definite(const MeasMatrix& A, int dim) {
  if (dim <= 0) return false;
  if (!A.topLeftCorner(dim, dim).allFinite()) return false;
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxMeasDim, kMaxMeasDim>;
  const Block a = A.topLeftCorner(dim, dim);
  Eigen::LLT<Block> llt(a);
  return llt.info() == Eigen::Success;
}

bool eq44_pd_guard(MeasMatrix& U, int dim, int& raised) {
  raised = 0;
  if (dim <= 0 || is_positive_definite(U, dim)) return false;  // eq 44's result stands as it is
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxMeasDim, kMaxMeasDim>;
  const Block a = U.topLeftCorner(dim, dim);
  if (!a.allFinite()) return false;  // nothing to project; the filter skips the update (S not definite)
  const Eigen::SelfAdjointEigenSolver<Block> es(a);
  const auto& lambda = es.eigenvalues();
  const double scale = lambda.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return false;  // U = 0: no scale to set a margin from (cannot happen with R0 > 0)
  const double f = kEq44PdGuardRelativeFloor * scale;
  Block correction = Block::Zero(dim, dim);
  for (int i = 0; i < dim; ++i) {
    if (lambda(i) >= f) continue;
    correction.noalias() += (f - lambda(i)) * es.eigenvectors().col(i) * es.eigenvectors().col(i).transpose();
    ++raised;
  }
  Block b = a + correction;
  U.topLeftCorner(dim, dim) = 0.5 * (b + b.transpose());
  return true;
}

MeasMatrix estimate_noise(const MeasMatrix& U_prev, const MeasMatrix& U0, const MeasVector& eps,
                          const MeasMatrix& HPH, const NoiseEstimatorConfig& config, int epochs, int dim,
                          NoiseStepInfo& info) {
  if (config.mode == EstimatorMode::kPaper) {
    // The paper's eq 44 and nothing else of ours: no floor, ceiling or warm-up; only the PD guard, when eq 44's
    // result is not positive definite (docs/math.md §6.1).
    MeasMatrix U = sage_husa_eq44(U_prev, eps, HPH, config.beta, dim);
    info.pd_guard = eq44_pd_guard(U, dim, info.pd_guard_eigenvalues);
    return U;
  }
  return sage_husa_robust(U_prev, U0, eps, HPH, config, epochs, dim, info);
}

}  // namespace slvnav::filters
