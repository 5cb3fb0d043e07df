// The test oracle of ErrorStateFilter::predict(): eq 42 with plain dense 18x18 products, as the filter computed it
// before its structured time update. Used by test_error_state_filter.cpp and bench_filters.cpp; not on any
// product path.
#pragma once

#include <slvnav/nav_state.hpp>

namespace slvnav::filters::test {

/// P <- sym(Phi P Phi^T + Qd) and, when P_xc is given, P_xc <- Phi P_xc (the clone block does not move).
inline void dense_predict_reference(const ErrorTransition& tr, ErrorMatrix& P,
                                    Eigen::Matrix<double, kErrorDim, kCloneDim>* P_xc = nullptr) {
  const ErrorMatrix P_new = tr.Phi * P * tr.Phi.transpose() + tr.Qd;
  P = 0.5 * (P_new + P_new.transpose());
  if (P_xc != nullptr) *P_xc = (tr.Phi * *P_xc).eval();
}

}  // namespace slvnav::filters::test
