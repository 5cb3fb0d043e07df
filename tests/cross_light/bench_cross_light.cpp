// Benchmarks of the cross-light hot paths: one simulated frame (segment selection over the 1 m grid + noise + the
// image track, with and without keep_segment) and one solver call (eqs 1-19 with the relative motion). Run with
// --benchmark_repetitions=10 for medians.
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav/random.hpp>
#include <slvnav_slv_geometry/solver.hpp>

#include <benchmark/benchmark.h>

#include <vector>

namespace slvnav::cross_light {
namespace {

SensorConfig sensor_a() {
  SensorConfig s;
  if (!build_sensor(sensor_a_settings(), s)) std::abort();
  return s;
}

std::vector<CameraPose> poses(const SensorConfig& sensor, double height) {
  Xoshiro256 rng(1);
  std::vector<CameraPose> out;
  for (int i = 0; i < 256; ++i) {
    const Mat3 C_bw = dcm_from_euler(rng.uniform_symmetric(0.17), rng.uniform_symmetric(0.17),
                                     rng.uniform_symmetric(kPi));
    out.push_back(camera_pose_from_body(sensor, C_bw, Vec3(rng.uniform01(), rng.uniform01(), height)));
  }
  return out;
}

/// One frame as cross_light_simulator makes it: selection (with keep_segment: preferring the image track), noise,
/// and the track from the noisy pixels (feature_track.hpp).
void simulate_frames(benchmark::State& state, bool keep) {
  const SensorConfig sensor = sensor_a();
  const ForwardModel model(sensor, FloorPattern::grid(1.0));
  const auto ps = poses(sensor, static_cast<double>(state.range(0)));
  Xoshiro256 rng(2);
  FeatureTracker tracker;
  std::size_t i = 0;
  for (auto _ : state) {
    FrameFeatures f;
    const FrameReason r = model.render(ps[i++ & 255], keep ? &tracker : nullptr, f);
    CrossLightObservation obs;
    obs.p0_px = f.p0 + Vec2(rng.uniform_symmetric(0.5), rng.uniform_symmetric(0.5));
    obs.p1_px = f.p1 + Vec2(rng.uniform_symmetric(0.5), rng.uniform_symmetric(0.5));
    obs.p2_px = f.p2 + Vec2(rng.uniform_symmetric(0.5), rng.uniform_symmetric(0.5));
    obs.origin_px = f.o + Vec2(rng.uniform_symmetric(0.5), rng.uniform_symmetric(0.5));
    if (r == FrameReason::kOk) {
      f.p1 = obs.p1_px;
      f.p2 = obs.p2_px;
      f.o = obs.origin_px;
      obs.track = tracker.accept(f.track_candidate());
    } else {
      tracker.miss();
    }
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(obs);
  }
}
void BM_SimulateFrame(benchmark::State& state) { simulate_frames(state, false); }
void BM_SimulateFrameKeepSegment(benchmark::State& state) { simulate_frames(state, true); }
BENCHMARK(BM_SimulateFrame)->Arg(1)->Arg(5)->Arg(10);
BENCHMARK(BM_SimulateFrameKeepSegment)->Arg(1)->Arg(5)->Arg(10);

void BM_SolveFrame(benchmark::State& state) {
  const SensorConfig sensor = sensor_a();
  CrossLightSolver solver(sensor);
  CrossLightObservation obs;  // TV-A (docs/math.md §8), one track every frame: absolute + relative part
  obs.p0_px = Vec2(363.988146054, 240.0);
  obs.p1_px = Vec2(581.856099467, 460.005663128);
  obs.p2_px = Vec2(302.173884266, 301.727966004);
  obs.origin_px = Vec2(93.232899249, 183.484130157);
  obs.track = 1;
  SlvMeasurement m;
  for (auto _ : state) {
    ++obs.t;
    benchmark::DoNotOptimize(solver.process(obs, m));
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_SolveFrame);

}  // namespace
}  // namespace slvnav::cross_light

BENCHMARK_MAIN();
