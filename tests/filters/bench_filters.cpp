// Benchmarks of the filter's hot paths: the 18-state time update, the 6-dim measurement update with the robust
// Sage-Husa estimator, and the same update with stochastic cloning (24-state augmented covariance).
// BM_TimeUpdate18Structured / BM_TimeUpdate18DenseReference: predict() on a transition with diagonal bias rows
// (as ins_error_model produces) against the dense oracle (dense_predict_reference.hpp), both with a clone.
// BM_MeasurementUpdate6Kalman / BM_MeasurementUpdate6DenseReference: the paper's KF update (6 rows, fixed U, no
// gate, 18 states) against the dense oracle of its covariance algebra (dense_update_reference.hpp).
// Report medians: bench_filters --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include "dense_predict_reference.hpp"
#include "dense_update_reference.hpp"

#include <slvnav_filters/error_state_filter.hpp>

#include <benchmark/benchmark.h>

#include <random>

namespace slvnav::filters {
namespace {

struct Setup {
  ErrorTransition tr;
  Linearization lin;
  ErrorMatrix P0;
  Setup() {
    std::mt19937 gen(1);
    std::normal_distribution<double> n(0.0, 1.0);
    ErrorMatrix A;
    for (int i = 0; i < 18; ++i)
      for (int j = 0; j < 18; ++j) A(i, j) = n(gen);
    P0 = 0.01 * A * A.transpose() + 1e-3 * ErrorMatrix::Identity();
    tr.Phi = ErrorMatrix::Identity() + 0.01 * A;
    tr.Qd = 1e-6 * ErrorMatrix::Identity();
    lin.dim = 6;
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 18; ++j) lin.H(i, j) = n(gen);
      for (int j = 0; j < 6; ++j) lin.H_clone(i, j) = n(gen);
      lin.z(i) = 1e-3 * n(gen);
      lin.R(i, i) = 1e-2;
    }
  }
};

ErrorStateFilter make(double beta) {
  FilterConfig c;
  c.noise.beta.fill(beta);
  c.gate_probability = 1.0;  // every update takes the full path
  ErrorStateFilter f;
  (void)f.configure(c);
  return f;
}

void BM_TimeUpdate18(benchmark::State& state) {
  const Setup s;
  ErrorStateFilter f = make(0.0);
  (void)f.initialize(s.P0);
  ErrorTransition tr = s.tr;
  tr.Phi = ErrorMatrix::Identity() + 1e-4 * (s.tr.Phi - ErrorMatrix::Identity());  // keep P bounded
  for (auto _ : state) {
    f.predict(tr);
    benchmark::DoNotOptimize(f.covariance().data());
  }
}
BENCHMARK(BM_TimeUpdate18);  // dense random Phi: the general path

// A transition of the structured case: rows 9-17 diagonal (Markov decay), the rest as in Setup.
ErrorTransition structured(const Setup& s) {
  ErrorTransition tr = s.tr;
  tr.Phi = ErrorMatrix::Identity() + 1e-4 * (s.tr.Phi - ErrorMatrix::Identity());
  tr.Phi.bottomRows<9>().setZero();
  tr.Phi.bottomRightCorner<9, 9>().diagonal().setConstant(0.9999);
  return tr;
}

void BM_TimeUpdate18Structured(benchmark::State& state) {
  const Setup s;
  ErrorStateFilter f = make(0.0);
  (void)f.initialize(s.P0);
  Linearization first;
  first.clone_after_update = true;
  ErrorVector dx;
  f.update(first, dx);  // with a clone, P_xc is carried too
  const ErrorTransition tr = structured(s);
  for (auto _ : state) {
    f.predict(tr);
    benchmark::DoNotOptimize(f.covariance().data());
  }
}
BENCHMARK(BM_TimeUpdate18Structured);

void BM_TimeUpdate18DenseReference(benchmark::State& state) {
  const Setup s;
  const ErrorTransition tr = structured(s);
  ErrorMatrix P = s.P0;
  Eigen::Matrix<double, kErrorDim, kCloneDim> P_xc = s.P0.leftCols<kCloneDim>();
  for (auto _ : state) {
    test::dense_predict_reference(tr, P, &P_xc);
    benchmark::DoNotOptimize(P.data());
    benchmark::DoNotOptimize(P_xc.data());
  }
}
BENCHMARK(BM_TimeUpdate18DenseReference);

// Repeated 6-row updates of one filter made by make(beta): P and U evolve, the work per update (flops, branches)
// does not.
void measurement_updates(benchmark::State& state, double beta) {
  const Setup s;
  ErrorStateFilter f = make(beta);
  (void)f.initialize(s.P0);
  ErrorVector dx;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.update(s.lin, dx));
    benchmark::DoNotOptimize(dx.data());
  }
}

void BM_MeasurementUpdate6Robust(benchmark::State& state) { measurement_updates(state, 0.1); }
BENCHMARK(BM_MeasurementUpdate6Robust);

// The paper's KF (config/paper: kalman_filter, gate_probability 1): fixed U = R, every update applied.
void BM_MeasurementUpdate6Kalman(benchmark::State& state) { measurement_updates(state, 0.0); }
BENCHMARK(BM_MeasurementUpdate6Kalman);

void BM_MeasurementUpdate6DenseReference(benchmark::State& state) {
  const Setup s;
  ErrorMatrix P = s.P0;
  const test::DenseJacobian<kErrorDim> H = s.lin.H.topRows(6);
  const test::DenseMeasMatrix U = s.lin.R.topLeftCorner(6, 6);
  const test::DenseMeasVector z = s.lin.z.head(6);
  ErrorVector x;
  double nis = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(test::dense_update_reference<kErrorDim>(P, H, U, z, x, nis));
    benchmark::DoNotOptimize(P.data());
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(BM_MeasurementUpdate6DenseReference);

void BM_MeasurementUpdate6RobustCloned(benchmark::State& state) {
  const Setup s;
  ErrorStateFilter f = make(0.1);
  Linearization lin = s.lin;
  lin.uses_clone = true;
  lin.clone_after_update = true;
  Linearization first;
  first.clone_after_update = true;
  ErrorVector dx;
  (void)f.initialize(s.P0);
  f.update(first, dx);
  f.predict(s.tr);
  // Each update uses the clone and re-clones, as a relative model with cloning does at every epoch.
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.update(lin, dx));
    benchmark::DoNotOptimize(dx.data());
  }
}
BENCHMARK(BM_MeasurementUpdate6RobustCloned);

}  // namespace
}  // namespace slvnav::filters

BENCHMARK_MAIN();
