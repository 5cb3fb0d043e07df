// Per-frame cost of the renderer and of the detector on 640x480 frames of sensor A over the 1 m grid at 1-4 m
// (targets: renderer < 1 ms; detector < 1 ms = 1000 frames/s on one core, issue 16 item 7; quote the CPU column's
// medians: on a shared machine the wall time includes the others' work).
//   build-<x>/benchmarks/bench_cross_light_image --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "image_test_support.hpp"

#include <benchmark/benchmark.h>

#include <vector>

namespace slvnav::cross_light_image::test {
namespace {

std::vector<cross_light::CameraPose> poses(const cross_light::SensorConfig& sensor, int n) {
  Xoshiro256 rng(7);
  std::vector<cross_light::CameraPose> out;
  for (int i = 0; i < n; ++i) {
    const BodyPose b = random_pose(rng, 1.0 + 3.0 * rng.uniform01(), 10.0);
    out.push_back(cross_light::camera_pose_from_body(sensor, b.C_bw, b.p_w));
  }
  return out;
}

// `sub_renders` > 1: motion blur, that many copies of the frame's pose (the cost does not depend on the motion).
void render_frames(benchmark::State& state, const RenderStyle& style, const RenderDefects& defects = RenderDefects(),
                   std::size_t sub_renders = 1) {
  const cross_light::SensorConfig sensor = sensor_a();
  Renderer renderer(sensor, cross_light::FloorPattern::grid(1.0), style, defects);
  renderer.set_floor_seeds(FloorSeeds::from_run_seed(1));
  const auto ps = poses(sensor, 64);
  NormalStream noise(3), speckle(4);
  GrayImage img;
  std::vector<cross_light::CameraPose> exposure;
  std::size_t i = 0;
  for (auto _ : state) {
    exposure.assign(sub_renders, ps[i++ % ps.size()]);
    renderer.render(exposure.data(), exposure.size(), &noise, &speckle, img);
    benchmark::DoNotOptimize(img.pixels.data());
  }
}

// The defects, each alone at the defect matrix's middle strength (README "Defect matrix").
void BM_RenderGaps(benchmark::State& state) {
  RenderDefects d;
  d.gap_length_m = 0.1;
  d.gaps_per_m = 2.0;
  render_frames(state, RenderStyle{}, d);
}
void BM_RenderTexture(benchmark::State& state) {
  RenderDefects d;
  d.texture_sigma = 10.0;
  d.texture_length_m = 0.05;
  render_frames(state, RenderStyle{}, d);
}
void BM_RenderStains(benchmark::State& state) {
  RenderDefects d;
  d.stains_per_m2 = 2.0;
  d.stain_depth = 0.6;
  render_frames(state, RenderStyle{}, d);
}
void BM_RenderIllumination(benchmark::State& state) {
  RenderDefects d;
  d.vignetting = 0.6;
  d.gradient = 0.3;
  render_frames(state, RenderStyle{}, d);
}
void BM_RenderMotionBlur8(benchmark::State& state) { render_frames(state, RenderStyle{}, RenderDefects(), 8); }
void BM_RenderSpeckle(benchmark::State& state) {
  RenderDefects d;
  d.speckle_contrast = 0.5;
  render_frames(state, RenderStyle{}, d);
}

void BM_RenderClean(benchmark::State& state) { render_frames(state, RenderStyle{}); }
void BM_RenderNoisyBlurred(benchmark::State& state) {
  RenderStyle style;
  style.blur_sigma_px = 0.8;
  style.noise_sigma = 4.0;
  render_frames(state, style);
}

void detect_frames(benchmark::State& state, const RenderStyle& style) {
  const cross_light::SensorConfig sensor = sensor_a();
  Renderer renderer(sensor, cross_light::FloorPattern::grid(1.0), style);
  const auto ps = poses(sensor, 64);
  NormalStream noise(3);
  std::vector<GrayImage> images(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) renderer.render(ps[i], &noise, images[i]);
  CrossDetector detector(sensor, DetectorSettings{});
  std::size_t i = 0;
  std::int64_t ok = 0;
  for (auto _ : state) {
    Detection d;
    if (detector.detect(images[i++ % images.size()], d) == DetectReason::kOk) ++ok;
    benchmark::DoNotOptimize(d);
  }
  state.counters["detected_fraction"] = static_cast<double>(ok) / static_cast<double>(state.iterations());
}

void BM_DetectClean(benchmark::State& state) { detect_frames(state, RenderStyle{}); }
void BM_DetectNoisyBlurred(benchmark::State& state) {
  RenderStyle style;
  style.blur_sigma_px = 0.8;
  style.noise_sigma = 4.0;
  detect_frames(state, style);
}

BENCHMARK(BM_RenderClean)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RenderNoisyBlurred)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RenderGaps)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RenderTexture)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RenderStains)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RenderIllumination)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RenderMotionBlur8)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RenderSpeckle)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DetectClean)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DetectNoisyBlurred)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace slvnav::cross_light_image::test

BENCHMARK_MAIN();
