// The image pipeline end to end with the node classes: truth -> cross_light_renderer -> cross_light_detector ->
// cross_light_solver (plugins/cross_light). The solver's height and relative motion are compared with the truth of
// an analytic flight (constant velocity and yaw rate, so the renderer's interpolation of the 50 Hz truth is exact).
#include "image_test_support.hpp"

#include <slvnav/testing.hpp>
#include <slvnav_cross_light/nodes.hpp>
#include <slvnav_cross_light_image/nodes.hpp>

#include <gtest/gtest.h>

#include <cstdio>

namespace slvnav::cross_light_image::test {
namespace {

using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;

struct Flight {
  double height = 2.0;
  Vec3 v_w = Vec3(0.3, 0.1, 0.0);
  double yaw0 = 10.0 * kDegToRad, yaw_rate = 3.0 * kDegToRad;
  PoseSample at(Timestamp t) const {
    const double s = to_seconds(t);
    PoseSample p;
    p.t = t;
    p.C_bw = rot_z(yaw0 + yaw_rate * s) * rot_y(-2.0 * kDegToRad) * rot_x(3.0 * kDegToRad);
    p.p_w = Vec3(0.2, 0.3, height) + s * v_w;
    return p;
  }
};

struct PipelineRun {
  std::vector<SlvMeasurement> slv;
  RecordingReporter renderer_counts, detector_counts, solver_counts;
  std::size_t images = 0, observations = 0;
};

PipelineRun run(const Flight& flight, double seconds, double noise_sigma) {
  PipelineRun out;
  CrossLightRendererNode renderer;
  Params rp = params_from_yaml(kRendererParams.items);
  rp.set("timestamp_jitter", 0.0);
  rp.set("noise_sigma", noise_sigma);
  rp.set("blur_sigma", noise_sigma > 0.0 ? 0.8 : 0.0);
  EXPECT_TRUE(renderer.configure(rp).is_ok());
  CrossLightDetectorNode detector;
  EXPECT_TRUE(detector.configure(params_from_yaml(kDetectorParams.items)).is_ok());
  cross_light::CrossLightSolverNode solver;
  EXPECT_TRUE(solver.configure(params_from_yaml(cross_light::kSolverParams.items)).is_ok());
  RunContext ctx;
  ctx.seed = 11;
  ctx.reporter = &out.renderer_counts;
  EXPECT_TRUE(renderer.start(ctx).is_ok());
  ctx.reporter = &out.detector_counts;
  EXPECT_TRUE(detector.start(ctx).is_ok());
  ctx.reporter = &out.solver_counts;
  EXPECT_TRUE(solver.start(ctx).is_ok());
  RecordingEmitter images, observations, slv;
  const Timestamp dt = kNanosPerSecond / 50;
  for (Timestamp t = 0; t <= from_seconds(seconds); t += dt) {
    images.samples.clear();
    EXPECT_TRUE(renderer.consume(0, flight.at(t), images).is_ok());
    for (const auto& [port, img] : images.samples) {
      ++out.images;
      observations.samples.clear();
      EXPECT_TRUE(detector.consume(0, img, observations).is_ok());
      for (const auto& [obs_port, obs] : observations.samples) {
        ++out.observations;
        EXPECT_TRUE(solver.consume(0, obs, slv).is_ok());
      }
    }
  }
  EXPECT_TRUE(renderer.finish(images).is_ok());
  EXPECT_TRUE(detector.finish(observations).is_ok());
  EXPECT_TRUE(solver.finish(slv).is_ok());
  out.slv = slv.of<SlvMeasurement>();
  return out;
}

void check_against_truth(const Flight& flight, const PipelineRun& r, double height_tol, double rot_tol_deg,
                         double disp_tol) {
  int relative = 0;
  double worst_h = 0.0, worst_rot = 0.0, worst_d = 0.0;
  for (const SlvMeasurement& m : r.slv) {
    const PoseSample truth = flight.at(m.t);
    worst_h = std::max(worst_h, std::abs(m.height - truth.p_w.z()));
    if (!m.has_relative) continue;
    ++relative;
    const PoseSample prev = flight.at(m.t_prev);
    const Mat3 R_true = truth.C_bw.transpose() * prev.C_bw;           // C_wb(k) C_bw(k-1), docs/math.md §2.8
    const Vec3 d_true = prev.C_bw.transpose() * (truth.p_w - prev.p_w);  // C_wb(k-1) (P_k - P_k-1)
    worst_rot = std::max(worst_rot, so3_log(m.R_rel_b * R_true.transpose()).norm() * kRadToDeg);
    worst_d = std::max(worst_d, (m.d_b - d_true).norm());
  }
  std::printf("images %zu, observations %zu, slv %zu, relative %d; worst |dh| %.4f m, rel rot %.3f deg, rel d %.4f m; "
              "tracks %lld, frames tracked %lld\n",
              r.images, r.observations, r.slv.size(), relative, worst_h, worst_rot, worst_d,
              static_cast<long long>(r.detector_counts.counter("tracks_started")),
              static_cast<long long>(r.detector_counts.counter("frames_tracked")));
  EXPECT_LT(worst_h, height_tol);
  EXPECT_LT(worst_rot, rot_tol_deg);
  EXPECT_LT(worst_d, disp_tol);
  // The image track keeps the chain: most solved frames carry relative motion.
  EXPECT_GE(relative, static_cast<int>(0.7 * static_cast<double>(r.slv.size())));
  EXPECT_EQ(r.detector_counts.counter("frames_detected"), static_cast<std::int64_t>(r.observations));
  EXPECT_EQ(r.renderer_counts.counter("frames_rendered"), static_cast<std::int64_t>(r.images));
}

// Bounds: about 3 sigma of docs/math.md §2.9's noise model (and §10.2 for the relative translation) scaled to the
// detector's pixel error (~0.03 px RMS, Accuracy tests) instead of U(-0.5, 0.5) px (0.29 px): at 2 m sigma_Z ~1.5 mm
// and the relative tilt ~0.14 deg; at 3 m ~3.3 mm and ~0.2 deg, the relative translation ~1 cm.
TEST(Pipeline, CleanImagesThroughTheSolverMatchTheTruth) {
  const Flight flight;
  const PipelineRun r = run(flight, 12.0, 0.0);
  ASSERT_GT(r.images, 100u);
  ASSERT_GT(r.slv.size(), 40u);
  check_against_truth(flight, r, 0.005, 0.4, 0.005);
}

TEST(Pipeline, NoisyBlurredImagesThroughTheSolverMatchTheTruth) {
  Flight flight;
  flight.height = 3.0;
  const PipelineRun r = run(flight, 12.0, 4.0);
  ASSERT_GT(r.slv.size(), 40u);
  check_against_truth(flight, r, 0.01, 0.6, 0.03);
}

}  // namespace
}  // namespace slvnav::cross_light_image::test
