// The cost of the augmented (24-state, cloning) update against the plain 18-state update of the same 6-row
// measurement, and of one linearize() of each sensor-derived model (the pixel Jacobians through the solver).
#include <slvnav_slv_models/floor_pattern_pose.hpp>
#include <slvnav_slv_models/relative_pose_clone.hpp>
#include <slvnav_filters/error_state_filter.hpp>

#include "model_support.hpp"

#include <benchmark/benchmark.h>

namespace slvnav::slv_models {
namespace {

ErrorMatrix prior() {
  ErrorMatrix P = ErrorMatrix::Identity() * 1e-6;
  P.block<3, 3>(err::kPos, err::kPos) = Mat3::Identity() * 0.01;
  P.block<3, 3>(err::kAtt, err::kAtt) = Mat3::Identity() * 1e-4;
  return P;
}

Linearization measurement(bool clone) {
  Linearization lin;
  lin.dim = 6;
  for (int i = 0; i < 6; ++i) {
    lin.H(i, i < 3 ? i : i + 3) = 1.0;
    lin.R(i, i) = 1e-4;
    lin.z(i) = 1e-3 * (i + 1);
    if (clone) lin.H_clone(i, i) = -1.0;
  }
  lin.uses_clone = clone;
  return lin;
}

void run_update(benchmark::State& state, bool clone) {
  filters::ErrorStateFilter f;
  filters::FilterConfig cfg;
  cfg.gate_probability = 1.0;
  (void)f.configure(cfg);
  (void)f.initialize(prior());
  Linearization start;
  start.clone_after_update = true;
  ErrorVector dx;
  f.update(start, dx);
  const Linearization lin = measurement(clone);
  ErrorTransition tr;
  tr.Qd = ErrorMatrix::Identity() * 1e-8;
  for (auto _ : state) {
    f.predict(tr);  // keeps P from collapsing; identical in both variants
    benchmark::DoNotOptimize(f.update(lin, dx));
  }
}
void BM_Update18(benchmark::State& state) { run_update(state, false); }
void BM_UpdateCloned24(benchmark::State& state) { run_update(state, true); }
BENCHMARK(BM_Update18);
BENCHMARK(BM_UpdateCloned24);

void BM_LinearizeFloorPatternPose(benchmark::State& state) {
  FloorPatternPoseModel model;
  (void)model.configure(cross_light::test::defaults(kFloorPatternPoseParams.items));
  test::FrameRenderer r;
  std::mt19937 rng(1);
  NavState x;
  x.C_bw = dcm_from_euler(0.02, -0.03, 0.2);
  x.p_w = Vec3(0.3, 0.2, 2.5);
  SlvMeasurement m;
  if (!r.measure(x.C_bw, x.p_w, 0, 0.5, rng, m)) state.SkipWithError("no frame");
  const Sample s(m);
  Linearization lin;
  const char* reason = "";
  for (auto _ : state) benchmark::DoNotOptimize(model.linearize(s, x, lin, &reason));
}
BENCHMARK(BM_LinearizeFloorPatternPose);

}  // namespace
}  // namespace slvnav::slv_models
BENCHMARK_MAIN();
