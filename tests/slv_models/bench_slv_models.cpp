// The cost of the augmented (24-state, cloning) update against the plain 18-state update of the same measurement
// (6 rows: the paper's; 13 rows: relative_pose_clone's pair), and of one linearize() of each pixel-space model.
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

Linearization measurement(bool clone, int dim) {
  Linearization lin;
  lin.dim = dim;
  for (int i = 0; i < dim; ++i) {
    lin.H(i, (i < 3 ? i : i + 3) % 9) = 1.0;  // attitude and position columns, repeated
    lin.R(i, i) = 1e-4;
    lin.z(i) = 1e-3 * (i + 1);
    if (clone) lin.H_clone(i, i % kCloneDim) = -1.0;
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
  const Linearization lin = measurement(clone, static_cast<int>(state.range(0)));
  ErrorTransition tr;
  tr.Qd = ErrorMatrix::Identity() * 1e-8;
  for (auto _ : state) {
    f.predict(tr);  // keeps P from collapsing; identical in both variants
    benchmark::DoNotOptimize(f.update(lin, dx));
  }
}
void BM_Update18(benchmark::State& state) { run_update(state, false); }
void BM_UpdateCloned24(benchmark::State& state) { run_update(state, true); }
BENCHMARK(BM_Update18)->Arg(6)->Arg(13);
BENCHMARK(BM_UpdateCloned24)->Arg(6)->Arg(13);

void BM_LinearizeFloorPatternPose(benchmark::State& state) {
  FloorPatternPoseModel model;
  (void)model.configure(slvnav::testing::params_from_yaml(kFloorPatternPoseParams.items));
  test::FrameRenderer r;
  std::mt19937 rng(1);
  NavState x;
  x.C_bw = dcm_from_euler(0.02, -0.03, 0.2);
  x.p_w = Vec3(0.3, 0.2, 2.5);
  SlvMeasurement m;
  if (!r.measure(x.C_bw, x.p_w, 0, 0.5, rng, m)) state.SkipWithError("no frame");
  const Sample s(m);
  Linearization lin;
  for (auto _ : state) benchmark::DoNotOptimize(model.linearize(s, x, lin));
}
BENCHMARK(BM_LinearizeFloorPatternPose);

// The pair frame b of relative_pose_clone: 16 predicted pixels, their state and line Jacobians, the null space.
void BM_LinearizeRelativePoseClonePair(benchmark::State& state) {
  test::FrameRenderer r;
  std::mt19937 rng(1);
  NavState a, b;
  a.C_bw = dcm_from_euler(0.02, -0.03, 0.2);
  a.p_w = Vec3(0.3, 0.2, 2.5);
  b.C_bw = dcm_from_euler(0.021, -0.029, 0.205);
  b.p_w = a.p_w + Vec3(0.08, 0.02, -0.01);
  SlvMeasurement ma, mb;
  if (!r.measure(a.C_bw, a.p_w, 0, 0.5, rng, ma) || !r.measure(b.C_bw, b.p_w, 1, 0.5, rng, mb, nullptr, true) ||
      !mb.has_relative) {
    state.SkipWithError("no frame pair");
    return;
  }
  const Sample sa(ma), sb(mb);
  Linearization lin;
  RelativePoseCloneModel model;
  (void)model.configure(slvnav::testing::params_from_yaml(kRelativePoseCloneParams.items));
  for (auto _ : state) {
    state.PauseTiming();
    (void)model.start(RunContext{});
    (void)model.linearize(sa, a, lin);
    model.on_corrected(sa, a, UpdateResult{});
    state.ResumeTiming();
    benchmark::DoNotOptimize(model.linearize(sb, b, lin));
  }
}
BENCHMARK(BM_LinearizeRelativePoseClonePair);

}  // namespace
}  // namespace slvnav::slv_models
BENCHMARK_MAIN();
