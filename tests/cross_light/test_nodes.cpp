// The three nodes driven the way the engine drives them (configure, start, consume, finish), with a recording
// Emitter and Reporter: timing, interpolation, latency, determinism, counters, degenerate frames, bad
// configuration, and the SLV-only chain.
#include <slvnav_cross_light/nodes.hpp>
#include <slvnav_paper_sim/paper_trajectory.hpp>

#include "test_support.hpp"

#include <slvnav/testing.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <variant>

namespace slvnav::cross_light {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;

/// The nodes' Params as the engine hands them for the YAML lines `yaml` (keys with units), defaults elsewhere.
Params simulator_params(const std::string& yaml = "") { return params_from_yaml(kSimulatorParams.items, yaml); }
Params solver_params(const std::string& yaml = "") { return params_from_yaml(kSolverParams.items, yaml); }
Params chain_params() { return params_from_yaml(kChainParams); }

using PoseFn = std::function<PoseSample(double)>;

std::vector<PoseSample> truth(const PoseFn& f, double duration, double rate = 50.0) {
  std::vector<PoseSample> out;
  const int n = static_cast<int>(std::llround(duration * rate));
  for (int i = 0; i <= n; ++i) {
    PoseSample s = f(i / rate);
    s.t = from_seconds(i / rate);
    out.push_back(s);
  }
  return out;
}

PoseSample slow_flight(double t) {
  // 3 m up, drifting 4 cm/s east and 2 cm/s north with gentle attitude motion: stays on one node for ~10 s.
  PoseSample s;
  s.C_bw = dcm_from_euler(0.03 * std::sin(0.5 * t), -0.02 * std::cos(0.4 * t), 0.2 + 0.01 * t);
  s.p_w = Vec3(0.3 + 0.04 * t, 0.45 + 0.02 * t, 3.0 + 0.05 * t);
  return s;
}

struct SimRun {
  std::vector<CrossLightObservation> obs;  ///< port 0, `observations`
  std::vector<FeatureTruth> truth;         ///< port 1, `feature_truth` (evaluation only)
  std::vector<FloorFeatures> features;     ///< port 2, `floor_features`
  std::vector<int> ports;                  ///< the port of every emitted sample, in emission order
  RecordingReporter reporter;
};

SimRun run_simulator(const Params& p, const std::vector<PoseSample>& poses, std::uint64_t seed) {
  SimRun run;
  CrossLightSimulatorNode sim;
  const Status st = sim.configure(p);
  EXPECT_TRUE(st.is_ok()) << st.message();
  RunContext ctx;
  ctx.seed = seed;
  ctx.reporter = &run.reporter;
  EXPECT_TRUE(sim.start(ctx).is_ok());
  RecordingEmitter em;
  for (const PoseSample& s : poses) EXPECT_TRUE(sim.consume(0, s, em).is_ok());
  EXPECT_TRUE(sim.finish(em).is_ok());
  sim.stop();
  // Observations on port 0, their truth on port 1, floor features on port 2, nothing else.
  for (std::size_t i = 0; i < em.samples.size(); ++i) {
    const auto& [port, sample] = em.samples[i];
    const int expect = std::holds_alternative<CrossLightObservation>(sample) ? 0
                       : std::holds_alternative<FeatureTruth>(sample)        ? 1
                                                                             : 2;
    EXPECT_TRUE(std::holds_alternative<CrossLightObservation>(sample) ||
                std::holds_alternative<FeatureTruth>(sample) || std::holds_alternative<FloorFeatures>(sample))
        << i;
    EXPECT_EQ(port, expect) << i;
    run.ports.push_back(port);
  }
  run.features = em.of<FloorFeatures>();
  run.obs = em.of<CrossLightObservation>();
  run.truth = em.of<FeatureTruth>();
  return run;
}

std::vector<unsigned char> bytes_of(const std::vector<CrossLightObservation>& obs) {
  std::vector<unsigned char> b;
  for (const auto& o : obs) {
    test::append_bytes(b, o.t);
    for (const Vec2* v : {&o.p0_px, &o.p1_px, &o.p2_px, &o.origin_px}) {
      test::append_bytes(b, v->x());
      test::append_bytes(b, v->y());
    }
    test::append_bytes(b, o.track);
  }
  return b;
}

std::int64_t total_frames(const RecordingReporter& r) {
  return r.counter("frames_emitted") + r.counter("frames_camera_not_down") + r.counter("frames_cross_not_visible") +
         r.counter("frames_no_segment") + r.counter("frames_degenerate") + r.counter("frames_outside_truth");
}

TEST(SimulatorNode, SameSeedSameBytesOtherSeedOtherBytes) {
  const auto poses = truth(slow_flight, 20.0);
  const Params p = simulator_params();
  const SimRun a = run_simulator(p, poses, 7), b = run_simulator(p, poses, 7), c = run_simulator(p, poses, 8);
  ASSERT_GT(a.obs.size(), 150u);
  EXPECT_EQ(bytes_of(a.obs), bytes_of(b.obs));
  EXPECT_NE(bytes_of(a.obs), bytes_of(c.obs));
  EXPECT_EQ(a.reporter.counters, b.reporter.counters);
}

TEST(SimulatorNode, TimingJitterLatencyAndCounters) {
  const auto poses = truth(slow_flight, 20.0);
  Params p = simulator_params();
  const SimRun base = run_simulator(p, poses, 3);
  // 20 s of truth from t = 0: frames n = 0..200 at n / 10 Hz, jitter up to 5 ms; every frame is counted once
  // (frame 200 exists only when its jitter does not push it past the last truth sample).
  EXPECT_GE(total_frames(base.reporter), 200);
  EXPECT_LE(total_frames(base.reporter), 201);
  EXPECT_EQ(base.reporter.counter("frames_emitted"), static_cast<std::int64_t>(base.obs.size()));
  bool jittered = false;
  for (std::size_t i = 0; i < base.obs.size(); ++i) {
    const Timestamp t = base.obs[i].t;
    const std::int64_t n = (t + 50'000'000) / 100'000'000;
    EXPECT_LE(std::abs(t - n * 100'000'000), 5'000'000);
    jittered |= t % 100'000'000 != 0;
    if (i > 0) {
      EXPECT_GT(t, base.obs[i - 1].t);
    }
  }
  EXPECT_TRUE(jittered);
  p.set("latency", 0.03);
  const SimRun late = run_simulator(p, poses, 3);
  ASSERT_EQ(late.obs.size(), base.obs.size());
  for (std::size_t i = 0; i < base.obs.size(); ++i) {
    EXPECT_EQ(late.obs[i].t - base.obs[i].t, 30'000'000);  // stamped at exposure + latency
    EXPECT_EQ(late.obs[i].p1_px, base.obs[i].p1_px);      // same exposure, same pose, same noise
  }
}

TEST(SimulatorNode, FramesUseTheTruthInterpolatedAtTheExposureTime) {
  // Height grows linearly (5 cm/s), so the interpolated pose gives the exact height at the jittered time; the
  // nearest truth sample would be up to 10 ms (0.5 mm) off.
  const auto poses = truth(slow_flight, 10.0);
  Params p = simulator_params();
  p.set("pixel_noise", 0.0);
  const SimRun run = run_simulator(p, poses, 11);
  ASSERT_GT(run.obs.size(), 50u);
  SensorConfig sensor;
  ASSERT_TRUE(build_sensor(sensor_a_settings(), sensor).is_ok());
  int off_grid = 0;
  for (const auto& o : run.obs) {
    SegmentPose s;
    ASSERT_EQ(solve_frame(sensor, o.p0_px, o.p1_px, o.p2_px, o.origin_px, 0, s), SolveReason::kOk);
    const double t = to_seconds(o.t);
    EXPECT_NEAR(s.height, 3.0 + 0.05 * t, 1e-9);
    off_grid += std::abs(std::fmod(t, 0.02)) > 1e-3 && std::abs(std::fmod(t, 0.02) - 0.02) > 1e-3;
  }
  EXPECT_GT(off_grid, 10);  // the test exercises times between truth samples
}

TEST(SimulatorNode, FramesAtSamplesSitExactlyOnEveryDecimatedPoseSample) {
  // A 20 Hz pose stream with irregular times (a measured reference): frames = samples, decimation 2 puts a frame
  // on the 1st, 3rd, 5th, ... sample, at its own time and pose, whatever rate_hz and the jitter say.
  std::vector<PoseSample> poses;
  for (int i = 0; i < 400; ++i) {
    const double t = i * 0.05 + 0.0003 * std::sin(1.7 * i);
    PoseSample s = slow_flight(t);
    s.t = from_seconds(t);
    poses.push_back(s);
  }
  const Params p = simulator_params("pixel_noise_px: 0\nframes: samples\ndecimation: 2\nrate_hz: 3\n"
                                    "timestamp_jitter_s: 0.1");
  const SimRun run = run_simulator(p, poses, 5);
  ASSERT_GT(run.obs.size(), 100u);
  SensorConfig sensor;
  ASSERT_TRUE(build_sensor(sensor_a_settings(), sensor).is_ok());
  for (const auto& o : run.obs) {
    std::size_t i = 0;
    while (i < poses.size() && poses[i].t != o.t) ++i;
    ASSERT_LT(i, poses.size()) << "frame at " << o.t << " is on no pose sample";
    EXPECT_EQ(i % 2, 0u) << i;
    SegmentPose sp;
    ASSERT_EQ(solve_frame(sensor, o.p0_px, o.p1_px, o.p2_px, o.origin_px, 0, sp), SolveReason::kOk);
    EXPECT_NEAR(sp.height, poses[i].p_w.z(), 1e-9);  // the sample's own pose, not an interpolation
  }
  // Every decimated sample is a frame attempt: emitted plus counted reasons.
  EXPECT_EQ(total_frames(run.reporter), 200);
}

TEST(SimulatorNode, AMountingErrorPassesIntoTheSolvedAttitudeAndNothingElseKnowsIt) {
  // The solver is configured with the nominal C_cb; the simulated head is turned by 0.3 deg about body x. The
  // solved camera attitude then differs from the nominal one by that rotation (noise-free frames).
  const auto poses = truth(slow_flight, 4.0);
  Params p = simulator_params();
  p.set("pixel_noise", 0.0);
  Params q = p;
  q.set("mounting_error", std::vector<double>{0.3 * kDegToRad, 0.0, 0.0});
  const SimRun nominal = run_simulator(p, poses, 3);
  const SimRun turned = run_simulator(q, poses, 3);
  ASSERT_EQ(nominal.obs.size(), turned.obs.size());
  ASSERT_GT(nominal.obs.size(), 20u);
  SensorConfig sensor;
  ASSERT_TRUE(build_sensor(sensor_a_settings(), sensor).is_ok());
  for (std::size_t k = 0; k < nominal.obs.size(); ++k) {
    const auto& a = nominal.obs[k];
    const auto& b = turned.obs[k];
    SegmentPose sa, sb;
    ASSERT_EQ(solve_frame(sensor, a.p0_px, a.p1_px, a.p2_px, a.origin_px, 0, sa), SolveReason::kOk);
    ASSERT_EQ(solve_frame(sensor, b.p0_px, b.p1_px, b.p2_px, b.origin_px, 0, sb), SolveReason::kOk);
    // Camera attitude in the segment frame: R_oc; the two differ by the camera's rotation, 0.3 deg.
    const double angle = so3_log(sa.R_oc.transpose() * sb.R_oc).norm();
    EXPECT_NEAR(angle * kRadToDeg, 0.3, 1e-6) << k;
  }
  // A rotation vector of two numbers is refused by the declaration, naming the key.
  const std::string errors = param_errors(kSimulatorParams.items, "mounting_error_deg: [0, 0]");
  EXPECT_NE(errors.find("mounting_error_deg: expected 3 numbers, found 2"), std::string::npos) << errors;
}

TEST(SimulatorNode, DegenerateGeometryIsCountedNeverEmitted) {
  // Level camera 2 m over (0, 0), yaw 0: the cross centre lands at (0, -0.2); laser lines run along (1, 1) and (1, -1).
  auto hover = [](const Mat3& C_bw) {
    return [C_bw](double) {
      PoseSample s;
      s.C_bw = C_bw;
      s.p_w = Vec3(0, 0, 2);
      return s;
    };
  };
  struct Case {
    const char* what;
    const char* segments;
    Mat3 C_bw;
    const char* counter;
  };
  const Case cases[] = {
      {"segment through the cross centre", "[-0.5, -0.2, 1.0, -0.2]", Mat3::Identity(), "frames_degenerate"},
      {"segment parallel to the s1 laser line", "[0.3, -0.2, 0.8, 0.3]", Mat3::Identity(), "frames_no_segment"},
      {"camera looking up", "[-0.5, 0.3, 1.0, 0.3]", rot_x(kPi), "frames_camera_not_down"},
  };
  for (const Case& c : cases) {
    const Params p = simulator_params(std::string("pattern: segments\nsegments_m: ") + c.segments);
    const SimRun run = run_simulator(p, truth(hover(c.C_bw), 1.0), 1);
    EXPECT_TRUE(run.obs.empty()) << c.what;
    EXPECT_EQ(run.reporter.counter(c.counter), total_frames(run.reporter)) << c.what;
    EXPECT_GT(run.reporter.counter(c.counter), 5) << c.what;
  }
  // Control: a segment off the cross centre, crossing both laser lines, is seen.
  const Params p = simulator_params("pattern: segments\nsegments_m: [-0.5, 0.3, 1.0, 0.3]");
  const SimRun run = run_simulator(p, truth(hover(Mat3::Identity()), 1.0), 1);
  EXPECT_EQ(static_cast<std::int64_t>(run.obs.size()), total_frames(run.reporter));
  ASSERT_FALSE(run.obs.empty());
  ASSERT_EQ(run.truth.size(), run.obs.size());
  EXPECT_NE(run.obs[0].track, 0u);
  EXPECT_EQ(run.truth[0].segment, (SegmentId{kFamilySegments, 0, 0}));  // the evaluation port knows which
  EXPECT_EQ(run.truth[0].x_sign, 1);  // P2 -> P1 runs along +x_w here
  EXPECT_DOUBLE_EQ(run.truth[0].direction, 0.0);
  EXPECT_EQ(run.truth[0].node_w, Vec2(-0.5, 0.3));
}

std::string configure_error(CrossLightSimulatorNode& node, const Params& p) {
  const Status st = node.configure(p);
  return st.is_ok() ? std::string("<ok>") : st.message();
}

TEST(Configuration, BadSimulatorParametersNameTheirKey) {
  // What no declaration can say, the node checks: planes, segments, the rotation, the jitter against the rate, the
  // projector exit on the planes.
  struct Case {
    const char* key;
    const char* yaml;
  };
  const Case cases[] = {
      {"plane_1", "plane_1: [0.70710678, -0.70710678, 0.0, 0.0]"},
      {"plane_2", "plane_2: [0.70710678, 0.70710678, 0.0, 1e-9]"},
      {"segments_m", "pattern: segments\nsegments_m: [0, 0, 1]"},
      {"segments_m", "pattern: segments\nsegments_m: [1, 1, 1, 1]"},
      {"C_cb", "C_cb: [1, 0, 0, 0, 1, 0, 0, 0, 0.5]"},
      {"C_cb", "C_cb: [1, 0, 0, 0, 1, 0, 0, 0, -1]"},  // det -1
      {"timestamp_jitter_s", "timestamp_jitter_s: 0.05"},
      {"projector_exit_m", "projector_exit_m: [0.25, 0, 0]"},
  };
  for (const Case& c : cases) {
    CrossLightSimulatorNode node;
    const std::string msg = configure_error(node, simulator_params(c.yaml));
    EXPECT_NE(msg.find(c.key), std::string::npos) << c.key << ": " << msg;
  }
  CrossLightSimulatorNode ok;
  EXPECT_EQ(configure_error(ok, simulator_params()), "<ok>");
  // What the declaration bounds, the engine refuses before the node sees it, naming the key and the bound.
  const Case declared[] = {
      {"hfov_deg = 0; violated constraint: 0 < hfov_deg < 180", "hfov_deg: 0"},
      {"hfov_deg = 180; violated constraint: 0 < hfov_deg < 180", "hfov_deg: 180"},
      {"segments_m: expected at least one number", "pattern: segments\nsegments_m: []"},
      {"grid_spacing_m = 0; violated constraint: grid_spacing_m >= 0.001", "grid_spacing_m: 0"},
      {"pixel_noise_px = -0.1; violated constraint: pixel_noise_px >= 0", "pixel_noise_px: -0.1"},
      {"C_cb[8] = 2; violated constraint: -1 <= C_cb[8] <= 1", "C_cb: [1, 0, 0, 0, 1, 0, 0, 0, 2]"},
  };
  for (const Case& c : declared) {
    const std::string errors = param_errors(kSimulatorParams.items, c.yaml);
    EXPECT_NE(errors.find(c.key), std::string::npos) << c.yaml << ": " << errors;
  }
}

TEST(Configuration, SolverAndChainShareTheChecks) {
  const Params p = solver_params("plane_2: [0.0, 1.0, 0.0, 0.0]");
  CrossLightSolverNode solver;
  const Status st = solver.configure(p);
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(st.message().find("plane_2"), std::string::npos) << st.message();
  CrossLightSolverNode good;
  EXPECT_TRUE(good.configure(solver_params()).is_ok());
  SlvChainNode chain;
  EXPECT_TRUE(chain.configure(chain_params()).is_ok());
}

TEST(SolverNode, DropsBadFramesWithACountedReasonAndNeverEmitsNaN) {
  CrossLightSolverNode node;
  ASSERT_TRUE(node.configure(solver_params()).is_ok());
  RecordingReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(node.start(ctx).is_ok());
  RecordingEmitter em;
  CrossLightObservation o;
  o.track = 1;  // one track throughout: every frame after a valid one can pair
  o.p0_px = o.p1_px = o.p2_px = Vec2(300, 200);  // segment through the cross centre: b = h = 0
  o.origin_px = Vec2(100, 100);
  ASSERT_TRUE(node.consume(0, o, em).is_ok());
  o.t = 1;
  o.p1_px = Vec2(std::nan(""), 10);
  ASSERT_TRUE(node.consume(0, o, em).is_ok());
  // Random garbage in the image: whatever passes the gates must be finite.
  Xoshiro256 rng(5);
  for (int i = 0; i < 20000; ++i) {
    o.t = 2 + i;
    auto px = [&](const Vec2& centre, double spread) -> Vec2 {
      return centre + Vec2(rng.uniform_symmetric(spread), rng.uniform_symmetric(spread));
    };
    if (i % 2 == 0) {  // anywhere in the image
      o.p0_px = px(Vec2(320, 240), 330);
      o.p1_px = px(Vec2(320, 240), 330);
      o.p2_px = px(Vec2(320, 240), 330);
      o.origin_px = px(Vec2(320, 240), 330);
    } else {  // TV-A's frame shaken by up to 40 px per coordinate
      o.p0_px = px(Vec2(363.988146054, 240.0), 40);
      o.p1_px = px(Vec2(581.856099467, 460.005663128), 40);
      o.p2_px = px(Vec2(302.173884266, 301.727966004), 40);
      o.origin_px = px(Vec2(93.232899249, 183.484130157), 40);
    }
    ASSERT_TRUE(node.consume(0, o, em).is_ok());
  }
  ASSERT_TRUE(node.finish(em).is_ok());
  EXPECT_GE(rep.counter("dropped_small_baseline"), 1);  // the first frame, at least
  EXPECT_EQ(rep.counter("dropped_non_finite"), 1);
  std::int64_t total = 0;
  for (const auto& [name, n] : rep.counters) {
    if (name.rfind("dropped_", 0) == 0 || name == "frames_solved") total += n;
  }
  EXPECT_EQ(total, 20002);
  const auto out = em.of<SlvMeasurement>();
  EXPECT_EQ(static_cast<std::int64_t>(out.size()), rep.counter("frames_solved"));
  EXPECT_EQ(rep.counter("frames_solved"), rep.counter("frames_relative") + rep.counter("frames_absolute_only"));
  EXPECT_GT(rep.counter("frames_solved"), 300) << "the finiteness check below must see real outputs";
  EXPECT_GT(rep.counter("frames_relative"), 300);
  for (const char* gate : {"dropped_outside_image", "dropped_small_height", "dropped_line_angle", "dropped_tilt"}) {
    EXPECT_GT(rep.counter(gate), 0) << gate;
  }
  for (const auto& m : out) {
    ASSERT_TRUE(m.R_oc.allFinite() && m.T_oc.allFinite() && std::isfinite(m.height) && m.R_rel_b.allFinite() &&
                m.d_b.allFinite());
  }
}

// ---- slv_chain ----

SlvMeasurement relative_from_truth(const PoseSample& a, const PoseSample& b) {
  SlvMeasurement m;
  m.t = b.t;
  m.has_relative = true;
  m.t_prev = a.t;
  m.R_rel_b = b.C_bw.transpose() * a.C_bw;
  m.d_b = a.C_bw.transpose() * (b.p_w - a.p_w);
  m.height = b.p_w.z();
  m.height_prev = a.p_w.z();
  return m;
}

PoseSample spiral(double t) {
  PoseSample s;
  s.C_bw = dcm_from_euler(0.1 * std::sin(0.3 * t), 0.08 * std::cos(0.2 * t), 0.4 * t);
  s.p_w = Vec3(3.0 * std::cos(0.2 * t), 3.0 * std::sin(0.2 * t), 2.0 + 0.02 * t);
  return s;
}

struct ChainRun {
  std::vector<PoseSample> poses;
  RecordingReporter reporter;
};

ChainRun run_chain(const Params& p, const PoseSample& initial, const std::vector<SlvMeasurement>& slv) {
  ChainRun run;
  SlvChainNode node;
  EXPECT_TRUE(node.configure(p).is_ok());
  RunContext ctx;
  ctx.reporter = &run.reporter;
  EXPECT_TRUE(node.start(ctx).is_ok());
  RecordingEmitter em;
  EXPECT_TRUE(node.consume(1, initial, em).is_ok());
  for (const auto& m : slv) EXPECT_TRUE(node.consume(0, m, em).is_ok());
  EXPECT_TRUE(node.finish(em).is_ok());
  run.poses = em.of<PoseSample>();
  return run;
}

TEST(SlvChainNode, NoiseFreeRelativeMeasurementsReproduceTheTruthPath) {
  const auto path = truth(spiral, 60.0, 10.0);
  std::vector<SlvMeasurement> slv;
  for (std::size_t k = 1; k < path.size(); ++k) slv.push_back(relative_from_truth(path[k - 1], path[k]));
  const ChainRun run = run_chain(chain_params(), path[0], slv);
  ASSERT_EQ(run.poses.size(), slv.size());
  for (std::size_t k = 0; k < run.poses.size(); ++k) {
    EXPECT_EQ(run.poses[k].t, path[k + 1].t);
    EXPECT_LT((run.poses[k].p_w - path[k + 1].p_w).norm(), 1e-9) << k;
    EXPECT_LT(so3_log(run.poses[k].C_bw * path[k + 1].C_bw.transpose()).norm(), 1e-9) << k;
  }
  EXPECT_EQ(run.reporter.counter("epochs_relative"), static_cast<std::int64_t>(slv.size()));
  EXPECT_EQ(run.reporter.counter("holds"), 0);
}

TEST(SlvChainNode, HoldsOnInvalidEpochsAndAppliesInitialErrors) {
  const auto path = truth(spiral, 2.0, 10.0);
  std::vector<SlvMeasurement> slv;
  for (std::size_t k = 1; k < path.size(); ++k) slv.push_back(relative_from_truth(path[k - 1], path[k]));
  slv[5].has_relative = false;  // track changed at epoch 6
  Params p = chain_params();
  const Vec3 phi0 = Vec3(1.0, -2.0, 3.0) * kDegToRad, dp0(0.1, -0.2, 0.3);
  p.set("initial_attitude_error", std::vector<double>{phi0.x(), phi0.y(), phi0.z()});
  p.set("initial_position_error", std::vector<double>{dp0.x(), dp0.y(), dp0.z()});
  const ChainRun run = run_chain(p, path[0], slv);
  ASSERT_EQ(run.poses.size(), slv.size());
  EXPECT_EQ(run.reporter.counter("holds"), 1);
  EXPECT_EQ(run.reporter.counter("epochs_relative"), static_cast<std::int64_t>(slv.size()) - 1);
  EXPECT_EQ(run.poses[5].t, slv[5].t);
  EXPECT_EQ(run.poses[5].p_w, run.poses[4].p_w);  // held
  EXPECT_EQ(run.poses[5].C_bw, run.poses[4].C_bw);
  // From the start the chain carries the initial error: C_bw = Exp(phi0) C_bw_true, p = p_true + dp0 (with the
  // attitude error rotating the later displacements). Epoch 0: one step from the erroneous start.
  const Mat3 C0 = so3_exp(phi0) * path[0].C_bw;
  const Vec3 p0 = path[0].p_w + dp0;
  EXPECT_LT((run.poses[0].C_bw - C0 * slv[0].R_rel_b.transpose()).norm(), 1e-12);
  Vec3 p1 = p0 + C0 * slv[0].d_b;
  p1.z() = slv[0].height;
  EXPECT_LT((run.poses[0].p_w - p1).norm(), 1e-12);
  // The attitude error stays constant along the chain (it rotates with it): Exp(phi0) C_true at every epoch
  // before the hold.
  for (int k = 0; k < 5; ++k) {
    EXPECT_LT((run.poses[k].C_bw - so3_exp(phi0) * path[k + 1].C_bw).norm(), 1e-12) << k;
  }
  // SLV before the initial pose: counted, nothing emitted.
  SlvChainNode node;
  ASSERT_TRUE(node.configure(chain_params()).is_ok());
  RecordingReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(node.start(ctx).is_ok());
  RecordingEmitter em;
  ASSERT_TRUE(node.consume(0, slv[0], em).is_ok());
  ASSERT_TRUE(node.finish(em).is_ok());
  EXPECT_TRUE(em.samples.empty());
  EXPECT_EQ(rep.counter("slv_before_initial"), 1);
}

TEST(Pipeline, SimulatorSolverChainNoiseFreeFollowsTheTruth) {
  // Simulator (no noise, no jitter, keep_segment) -> solver -> chain on a flight that stays on one node: the
  // chain reproduces the truth at every epoch. Without jitter the frames fall on truth samples, so the analytic
  // truth applies (with jitter the simulator's geodesic interpolation differs from it by ~1e-7 rad).
  const auto poses = truth(slow_flight, 10.0);
  const Params sp = simulator_params("pixel_noise_px: 0\ntimestamp_jitter_s: 0\nkeep_segment: true");
  const SimRun sim = run_simulator(sp, poses, 1);
  ASSERT_GT(sim.obs.size(), 90u);
  CrossLightSolverNode solver;
  ASSERT_TRUE(solver.configure(solver_params()).is_ok());
  RecordingReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(solver.start(ctx).is_ok());
  RecordingEmitter em;
  for (const auto& o : sim.obs) ASSERT_TRUE(solver.consume(0, o, em).is_ok());
  ASSERT_TRUE(solver.finish(em).is_ok());
  const auto slv = em.of<SlvMeasurement>();
  ASSERT_EQ(slv.size(), sim.obs.size());
  EXPECT_EQ(rep.counter("frames_absolute_only"), 1);  // only the first frame: one segment and node throughout
  PoseSample first = slow_flight(to_seconds(slv[0].t));
  first.t = slv[0].t;
  const ChainRun run = run_chain(chain_params(), first, slv);
  ASSERT_EQ(run.poses.size(), slv.size());
  for (const PoseSample& est : run.poses) {
    const PoseSample tru = slow_flight(to_seconds(est.t));
    EXPECT_LT((est.p_w - tru.p_w).norm(), 1e-8);
    EXPECT_LT(so3_log(est.C_bw * tru.C_bw.transpose()).norm(), 1e-8);
  }
}

}  // namespace
}  // namespace slvnav::cross_light

namespace slvnav::cross_light {
namespace {

PoseSample pass_flight(double t) {
  // A 1 m/s pass over the grid at 2 m with a slow yaw turn: crosses a grid line or changes node every second or so.
  PoseSample s;
  s.C_bw = dcm_from_euler(0.0, 0.0, 0.1 + 0.02 * t);
  s.p_w = Vec3(0.2 + 1.0 * t, 0.3 + 0.3 * t, 2.0);
  return s;
}

std::int64_t track_changes(bool keep) {
  Params p = simulator_params();
  p.set("keep_segment", keep);
  const SimRun sim = run_simulator(p, truth(pass_flight, 20.0), 4);
  std::int64_t changes = 0;
  for (std::size_t i = 1; i < sim.obs.size(); ++i) changes += sim.obs[i].track != sim.obs[i - 1].track;
  EXPECT_GT(sim.obs.size(), 100u);
  return changes;
}

TEST(SimulatorNode, KeepSegmentLengthensRelativeChains) {
  const std::int64_t free_choice = track_changes(false), kept = track_changes(true);
  std::printf("track changes over 20 s: %lld with the pure largest-triangle rule, %lld with keep_segment\n",
              static_cast<long long>(free_choice), static_cast<long long>(kept));
  EXPECT_LT(kept, free_choice);
}

// ---- what the observations carry, and the evaluation-only truth beside them ----

/// Consecutive observations of a run, sorted by whether their image tracks and their truth (feature_truth's
/// family, line and node) agree.
struct TrackAgreement {
  std::int64_t pairs = 0;            ///< consecutive observations
  std::int64_t kept = 0;             ///< same track, same pattern element
  std::int64_t changed = 0;          ///< new track, another pattern element
  std::int64_t wrong = 0;            ///< same track, another pattern element: a wrong association
  std::int64_t split_after_gap = 0;  ///< new track, same element, more than max_missed frames without features between
  std::int64_t split = 0;            ///< new track, same element, no such gap: image continuity lost the node
  std::int64_t kept_across_gap = 0;  ///< same track across such a gap (the track must have ended)
  std::int64_t disagreements() const { return wrong + split_after_gap + split; }
};

TrackAgreement compare_tracks(const SimRun& run, double rate_hz = 10.0, int max_missed = TrackGates{}.max_missed) {
  TrackAgreement a;
  EXPECT_EQ(run.truth.size(), run.obs.size());
  const std::size_t n = std::min(run.truth.size(), run.obs.size());
  // A gap of more than max_missed frames (frame times jitter by less than half a period).
  const Timestamp gap = from_seconds((max_missed + 1.5) / rate_hz);
  for (std::size_t i = 1; i < n; ++i) {
    ++a.pairs;
    const bool same_track = run.obs[i].track == run.obs[i - 1].track;
    const bool same_truth = run.truth[i].segment == run.truth[i - 1].segment;
    const bool after_gap = run.obs[i].t - run.obs[i - 1].t > gap;
    a.kept_across_gap += same_track && after_gap;
    if (same_track && same_truth) {
      ++a.kept;
    } else if (!same_track && !same_truth) {
      ++a.changed;
    } else if (same_track) {
      ++a.wrong;
    } else if (after_gap) {
      ++a.split_after_gap;
    } else {
      ++a.split;
    }
  }
  return a;
}

void print_agreement(const char* what, const TrackAgreement& a) {
  std::printf("%s: %lld consecutive pairs, %lld kept, %lld changed with the truth; %lld wrong associations, %lld "
              "splits after a gap of more than track_max_missed frames, %lld splits without one\n",
              what, static_cast<long long>(a.pairs), static_cast<long long>(a.kept), static_cast<long long>(a.changed),
              static_cast<long long>(a.wrong), static_cast<long long>(a.split_after_gap),
              static_cast<long long>(a.split));
}

TEST(SimulatorNode, ObservationsCarryATrackAndTheTruthGoesOnlyToTheEvaluationPort) {
  // The outputs as declared: observations (cross_light) on port 0, feature_truth (evaluation only) on port 1,
  // floor_features (every grid feature, pixels only) on port 2.
  ASSERT_EQ(std::size(kSimulatorOutputs), 3u);
  EXPECT_STREQ(kSimulatorOutputs[2].name, "floor_features");
  EXPECT_EQ(kSimulatorOutputs[2].kind, SampleKind::kFloorFeatures);
  EXPECT_FALSE(evaluation_only(kSimulatorOutputs[2].kind));
  EXPECT_STREQ(kSimulatorOutputs[0].name, "observations");
  EXPECT_EQ(kSimulatorOutputs[0].kind, SampleKind::kCrossLight);
  EXPECT_FALSE(evaluation_only(kSimulatorOutputs[0].kind));
  EXPECT_STREQ(kSimulatorOutputs[1].name, "feature_truth");
  EXPECT_EQ(kSimulatorOutputs[1].kind, SampleKind::kFeatureTruth);
  EXPECT_TRUE(evaluation_only(kSimulatorOutputs[1].kind));
  struct Flight {
    const char* name;
    PoseFn f;
  };
  for (const Flight& flight : {Flight{"slow", slow_flight}, Flight{"pass", pass_flight}}) {
    for (bool keep : {false, true}) {
      Params p = simulator_params();
      p.set("keep_segment", keep);
      const SimRun run = run_simulator(p, truth(flight.f, 20.0), 5);
      const std::string what = std::string(flight.name) + (keep ? " keep_segment" : "");
      ASSERT_GT(run.obs.size(), 120u) << what;  // of 200 frames (the pass has degenerate ones)
      // One truth per observation, emitted right after it, at the same timestamp and with the same track.
      ASSERT_EQ(run.truth.size(), run.obs.size()) << what;
      ASSERT_EQ(run.ports.size(), 2 * run.obs.size()) << what;
      for (std::size_t i = 0; i < run.ports.size(); ++i) ASSERT_EQ(run.ports[i], static_cast<int>(i % 2)) << what << " " << i;
      for (std::size_t i = 0; i < run.obs.size(); ++i) {
        EXPECT_NE(run.obs[i].track, 0u) << what << " " << i;
        EXPECT_EQ(run.truth[i].t, run.obs[i].t) << what << " " << i;
        EXPECT_EQ(run.truth[i].track, run.obs[i].track) << what << " " << i;
        EXPECT_TRUE(run.truth[i].segment.valid()) << what << " " << i;
        EXPECT_TRUE(run.truth[i].x_sign == 1 || run.truth[i].x_sign == -1) << what << " " << i;
      }
      // Consecutive observations share a track exactly when they show the same line and node, except across more
      // than track_max_missed frames without features, after which the track has ended (by design: continuity
      // cannot span the gap), whatever the truth.
      const TrackAgreement a = compare_tracks(run);
      print_agreement(what.c_str(), a);
      EXPECT_EQ(a.wrong, 0) << what;
      EXPECT_EQ(a.split, 0) << what;
      EXPECT_EQ(a.kept_across_gap, 0) << what;
      if (std::string(flight.name) == "pass") {
        EXPECT_GT(a.changed, 5) << what << ": the pass must change segment or node";
      }
      EXPECT_GT(a.kept, 60) << what;
    }
  }
}

TEST(SimulatorNode, FeatureTruthIsTheSegmentFrameTheObservationShows) {
  // Noise-free, jitter-free frames: the observation's pixels solved with the truth's X_o sign give the truth's
  // element direction and node on the floor (what an evaluation compares a model's association with).
  Params p = simulator_params();
  p.set("pixel_noise", 0.0);
  p.set("timestamp_jitter", 0.0);
  const SimRun run = run_simulator(p, truth(pass_flight, 10.0), 2);
  ASSERT_GT(run.obs.size(), 60u);
  ASSERT_EQ(run.truth.size(), run.obs.size());
  SensorConfig sensor;
  ASSERT_TRUE(build_sensor(sensor_a_settings(), sensor).is_ok());
  int families[2] = {0, 0};
  for (std::size_t i = 0; i < run.obs.size(); ++i) {
    const CrossLightObservation& o = run.obs[i];
    const FeatureTruth& tr = run.truth[i];
    const PoseSample body = pass_flight(to_seconds(o.t));
    const CameraPose cam = camera_pose_from_body(sensor, body.C_bw, body.p_w);
    SegmentPose s;
    ASSERT_EQ(solve_frame(sensor, o.p0_px, o.p1_px, o.p2_px, o.origin_px, tr.x_sign, s), SolveReason::kOk) << i;
    const Vec3 x_o = cam.C_cw * s.R_oc.col(0);
    EXPECT_LT((x_o - Vec3(std::cos(tr.direction), std::sin(tr.direction), 0.0)).norm(), 1e-9) << i;
    const Vec3 node = cam.p_w + cam.C_cw * s.T_oc;
    EXPECT_LT((node - Vec3(tr.node_w.x(), tr.node_w.y(), 0.0)).norm(), 1e-9) << i;
    // The grid's numbering (samples.hpp): family 0 = line x_w = line, direction +y_w, node at y_w = node.
    ASSERT_TRUE(tr.segment.family == kFamilyGridX || tr.segment.family == kFamilyGridY) << i;
    ++families[tr.segment.family];
    const double line = tr.segment.line, node_index = tr.segment.node;  // grid spacing 1 m
    const Vec2 expect_node = tr.segment.family == kFamilyGridX ? Vec2(line, node_index) : Vec2(node_index, line);
    EXPECT_LT((tr.node_w - expect_node).norm(), 1e-12) << i;
    EXPECT_NEAR(tr.direction, tr.segment.family == kFamilyGridX ? kPi / 2 : 0.0, 1e-12) << i;
  }
  EXPECT_GT(families[0], 5);  // both families are seen
  EXPECT_GT(families[1], 5);
}

TEST(SimulatorNode, ImageTracksAgreeWithTheTruthOnThePaperFlight) {
  // The paper's 300 s flight (plugins/paper_sim defaults, 50 Hz truth) through the simulator as
  // config/paper/compare.yaml sets it up (sensor A, 10 Hz, 5 ms jitter, 0.5 px noise: the defaults), with the
  // default gates: the tracks, made from the noisy pixels alone, split and join exactly where the true line or node
  // changes. Also with keep_segment, and over a few seeds.
  paper_sim::PaperTrajectory trajectory;
  ASSERT_TRUE(trajectory.configure(params_from_yaml(paper_sim::PaperTrajectory::kParams)).is_ok());
  RunContext ctx;
  ctx.t_end = std::numeric_limits<Timestamp>::max();
  ASSERT_TRUE(trajectory.start(ctx).is_ok());
  RecordingEmitter em;
  ASSERT_TRUE(trajectory.generate(em).is_ok());
  const std::vector<PoseSample> poses = em.of<PoseSample>();
  ASSERT_GT(poses.size(), 14000u);
  TrackAgreement total;
  for (bool keep : {false, true}) {
    for (std::uint64_t seed : {2019u, 1u, 2u}) {
      Params p = simulator_params();
      p.set("keep_segment", keep);
      const SimRun run = run_simulator(p, poses, seed);
      ASSERT_GT(run.obs.size(), 2000u);
      ASSERT_EQ(run.truth.size(), run.obs.size());
      for (const auto& o : run.obs) ASSERT_NE(o.track, 0u);
      const TrackAgreement a = compare_tracks(run);
      const std::string what = "paper flight, seed " + std::to_string(seed) + (keep ? ", keep_segment" : "");
      print_agreement(what.c_str(), a);
      EXPECT_EQ(a.wrong, 0) << what;
      EXPECT_EQ(a.split, 0) << what;
      EXPECT_EQ(a.split_after_gap, 0) << what;  // no gap of more than track_max_missed frames on one node
      EXPECT_EQ(a.kept_across_gap, 0) << what;
      EXPECT_GT(a.changed, 50) << what;
      total.pairs += a.pairs;
      total.wrong += a.wrong;
      total.split += a.split;
      total.split_after_gap += a.split_after_gap;
    }
  }
  std::printf("paper flight, 6 runs: %lld of %lld consecutive pairs disagree with the truth\n",
              static_cast<long long>(total.disagreements()), static_cast<long long>(total.pairs));
}

}  // namespace
}  // namespace slvnav::cross_light
