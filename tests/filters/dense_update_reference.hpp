// The test oracle of ErrorStateFilter::update()'s covariance algebra: eq 43 with the dense dynamic-size products
// and the Joseph form as A P A^T + K U K^T, A = I - K H, as the filter computed it before its fixed-size update
// (issue 11). Used by test_predict_structure.cpp and bench_filters.cpp; not on any product path.
#pragma once

#include <slvnav/nav_state.hpp>

#include <Eigen/Cholesky>

namespace slvnav::filters::test {

template <int N>
using DenseJacobian = Eigen::Matrix<double, Eigen::Dynamic, N, 0, kMaxMeasDim, N>;
using DenseMeasMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxMeasDim, kMaxMeasDim>;
using DenseMeasVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxMeasDim, 1>;

/// An accepted update on the N-state covariance P (N = 18, or 24 with the clone): H is m x N, U the m x m noise the
/// gain uses, z the m residuals. P <- sym((I - K H) P (I - K H)^T + K U K^T), x = K z, nis = z^T S^-1 z.
/// Returns false (P, x untouched) when S = H P H^T + U is not positive definite.
template <int N>
bool dense_update_reference(Eigen::Matrix<double, N, N>& P, const DenseJacobian<N>& H, const DenseMeasMatrix& U,
                            const DenseMeasVector& z, Eigen::Matrix<double, N, 1>& x, double& nis) {
  using KMatrix = Eigen::Matrix<double, N, Eigen::Dynamic, 0, N, kMaxMeasDim>;
  const KMatrix PHt = P * H.transpose();
  const DenseMeasMatrix S = H * PHt + U;
  const Eigen::LLT<DenseMeasMatrix> llt(S);
  if (llt.info() != Eigen::Success) return false;
  nis = z.dot(llt.solve(z));
  const KMatrix K = llt.solve(PHt.transpose()).transpose();
  x = K * z;
  Eigen::Matrix<double, N, N> A = -K * H;
  A.diagonal().array() += 1.0;
  const Eigen::Matrix<double, N, N> P_new = A * P * A.transpose() + K * U * K.transpose();
  P = 0.5 * (P_new + P_new.transpose());
  return true;
}

}  // namespace slvnav::filters::test
