// imu_faults and slv_faults (plugins/fault_injection) on hand-made streams: each fault kind does what the header
// says, to the sample, and is counted; the random ones are reproducible and independent of each other.
#include <slvnav_fault_injection/fault_injector.hpp>

#include <slvnav/testing.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace slvnav::fault_injection {
namespace {

/// `n` IMU samples at 50 Hz from t = 0, gyro x = the sample's index (so a test can tell which one it got).
std::vector<std::pair<int, Sample>> imu_stream(int n) {
  std::vector<std::pair<int, Sample>> in;
  for (int i = 0; i < n; ++i) {
    ImuSample s;
    s.t = static_cast<Timestamp>(i) * 20'000'000;
    s.gyro = Vec3(i, 0.0, 0.0);
    s.accel = Vec3(0.0, 0.0, 9.8);
    in.emplace_back(0, s);
  }
  return in;
}

std::vector<std::pair<int, Sample>> slv_stream(int n) {
  std::vector<std::pair<int, Sample>> in;
  for (int i = 0; i < n; ++i) {
    CrossLightObservation s;
    s.t = static_cast<Timestamp>(i) * 100'000'000;
    s.p0_px = Vec2(320, 240);
    s.p1_px = Vec2(400, 200);
    s.p2_px = Vec2(300, 200);  // the segment's image line is horizontal
    s.origin_px = Vec2(350 + i, 200);
    s.track = 7;
    in.emplace_back(0, s);
  }
  return in;
}

testing::SourceRun run_imu(const std::string& yaml, int n, std::uint64_t seed = 1) {
  ImuFaults node;
  RunContext ctx;
  ctx.seed = seed;
  return testing::run_source(node, testing::params_from_yaml(kImuFaultsParams, yaml), imu_stream(n), ctx);
}

TEST(FaultInjector, NoFaultsPassesEverySampleUnchanged) {
  const testing::SourceRun run = run_imu("", 100);
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<ImuSample> out = run.out.of<ImuSample>(0);
  ASSERT_EQ(out.size(), 100u);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(out[static_cast<std::size_t>(i)].t, static_cast<Timestamp>(i) * 20'000'000);
    EXPECT_EQ(out[static_cast<std::size_t>(i)].gyro.x(), i);
  }
  EXPECT_EQ(run.reporter.counter("samples_in"), 100);
  EXPECT_EQ(run.reporter.counter("samples_out"), 100);
  EXPECT_EQ(run.reporter.counters.count("faults_association_samples"), 0u) << "no such fault on an IMU";
  EXPECT_EQ(run.reporter.counters.count("faults_nan_samples"), 1u) << "every kind is reported, zeros included";
}

TEST(FaultInjector, GapWindowDropsExactlyItsSamples) {
  // [0.1, 0.5) s after the first sample: samples 5..24 of a 50 Hz stream.
  const testing::SourceRun run = run_imu("{gap_windows_s: [0.1, 0.5, 10, 11]}", 100);
  ASSERT_TRUE(run.status) << run.status.message();
  const std::vector<ImuSample> out = run.out.of<ImuSample>(0);
  ASSERT_EQ(out.size(), 80u);
  EXPECT_EQ(out[4].gyro.x(), 4);
  EXPECT_EQ(out[5].gyro.x(), 25);
  EXPECT_EQ(run.reporter.counter("faults_gap_samples"), 20);
  EXPECT_EQ(run.reporter.counter("faults_gap_windows_hit"), 1);
  ASSERT_EQ(run.reporter.warnings.size(), 1u) << "the window after the stream's end is warned";
  EXPECT_NE(run.reporter.warnings[0].find("gap window 1"), std::string::npos) << run.reporter.warnings[0];
}

TEST(FaultInjector, RandomFaultsAreCountedAndReproducible) {
  const std::string yaml =
      "{gap_rate_hz: 2, gap_length_s: [0.05, 0.2], nan_probability: 0.05, stuck_rate_hz: 2, stuck_length_s: [0.1, 0.3], "
      "time_jump_rate_hz: 2, time_jump_s: [-0.1, 0.05], latency_spike_rate_hz: 2, latency_spike_s: [0.05, 0.2]}";
  const testing::SourceRun a = run_imu(yaml, 1000, 5), b = run_imu(yaml, 1000, 5), c = run_imu(yaml, 1000, 6);
  ASSERT_TRUE(a.status) << a.status.message();
  EXPECT_EQ(a.reporter.counters, b.reporter.counters) << "the same seed gives the same faults";
  EXPECT_NE(a.reporter.counters, c.reporter.counters) << "another seed gives other faults";
  for (const char* k : {"faults_gaps", "faults_gap_samples", "faults_nan_samples", "faults_stuck_episodes",
                        "faults_stuck_samples", "faults_time_jumps", "faults_latency_spikes", "faults_latency_samples",
                        "faults_time_jump_out_of_order"})
    EXPECT_GT(a.reporter.counter(k), 0) << k;
  EXPECT_EQ(a.reporter.counter("samples_in"), a.reporter.counter("samples_out") + a.reporter.counter("faults_gap_samples"));
  // What the injector says it sent, recounted from what it emitted, judged as the engine judges (scenario.cpp).
  std::int64_t nan = 0, out_of_order = 0;
  bool have_last = false;
  Timestamp last = 0;
  for (const ImuSample& s : a.out.of<ImuSample>(0)) {
    if (!s.gyro.allFinite()) {
      ++nan;
      continue;
    }
    if (have_last && s.t <= last) {
      ++out_of_order;
      continue;
    }
    have_last = true;
    last = s.t;
  }
  EXPECT_EQ(nan, a.reporter.counter("faults_nan_samples"));
  EXPECT_EQ(out_of_order, a.reporter.counter("faults_time_jump_out_of_order"));
}

TEST(FaultInjector, KindsDrawIndependently) {
  // Switching stuck episodes on leaves the gaps (and so the samples emitted) unchanged.
  const testing::SourceRun gaps = run_imu("gap_rate_hz: 3", 500, 9);
  const testing::SourceRun both = run_imu("{gap_rate_hz: 3, stuck_rate_hz: 3}", 500, 9);
  ASSERT_GT(gaps.reporter.counter("faults_gap_samples"), 0);
  EXPECT_EQ(gaps.reporter.counter("faults_gap_samples"), both.reporter.counter("faults_gap_samples"));
  EXPECT_GT(both.reporter.counter("faults_stuck_samples"), 0);
}

TEST(FaultInjector, StuckSensorRepeatsTheSampleBeforeTheEpisode) {
  const testing::SourceRun run = run_imu("{stuck_rate_hz: 5, stuck_length_s: [0.1, 0.1]}", 200, 3);
  ASSERT_TRUE(run.status) << run.status.message();
  ASSERT_GT(run.reporter.counter("faults_stuck_episodes"), 0);
  const std::vector<ImuSample> out = run.out.of<ImuSample>(0);
  std::int64_t repeated = 0;
  for (std::size_t i = 1; i < out.size(); ++i) {
    EXPECT_EQ(out[i].t, static_cast<Timestamp>(i) * 20'000'000) << "a stuck sample keeps its own stamp";
    if (out[i].gyro.x() != static_cast<double>(i)) {
      ++repeated;
      EXPECT_LT(out[i].gyro.x(), static_cast<double>(i)) << "the values of an earlier sample";
    }
  }
  EXPECT_EQ(repeated, run.reporter.counter("faults_stuck_samples"));
}

TEST(FaultInjector, LatencySpikeKeepsStampsIncreasing) {
  const testing::SourceRun run = run_imu("{latency_spike_rate_hz: 3, latency_spike_s: [0.1, 0.3]}", 500, 4);
  ASSERT_TRUE(run.status) << run.status.message();
  ASSERT_GT(run.reporter.counter("faults_latency_spikes"), 0);
  const std::vector<ImuSample> out = run.out.of<ImuSample>(0);
  std::int64_t late = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (i > 0) {
      EXPECT_GT(out[i].t, out[i - 1].t) << "a stall delays, it does not reorder";
    }
    if (out[i].t != static_cast<Timestamp>(out[i].gyro.x()) * 20'000'000) ++late;
  }
  EXPECT_EQ(late, run.reporter.counter("faults_latency_samples"));
  EXPECT_EQ(run.reporter.counter("faults_time_jump_out_of_order"), 0);
}

TEST(FaultInjector, WrongAssociationMovesTheNodeAlongTheSegmentAndKeepsTheTrack) {
  SlvFaults node;
  RunContext ctx;
  ctx.seed = 2;
  const testing::SourceRun run = testing::run_source(
      node,
      testing::params_from_yaml(kSlvFaultsParams, "{association_burst_rate_hz: 1, association_burst_length_s: [0.5, 0.5], "
                                                  "association_shift_px: 40}"),
      slv_stream(300), ctx);
  ASSERT_TRUE(run.status) << run.status.message();
  ASSERT_GT(run.reporter.counter("faults_association_bursts"), 0);
  std::int64_t moved = 0;
  const std::vector<CrossLightObservation> out = run.out.of<CrossLightObservation>(0);
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].track, 7u);
    const double dx = out[i].origin_px.x() - (350.0 + static_cast<double>(i));
    EXPECT_EQ(out[i].origin_px.y(), 200.0) << "along the segment's image line only";
    if (dx != 0.0) {
      ++moved;
      EXPECT_NEAR(std::abs(dx), 40.0, 1e-9);
    }
  }
  EXPECT_EQ(moved, run.reporter.counter("faults_association_samples"));
}

TEST(FaultInjector, RefusesRangesThatEndBeforeTheyStart) {
  ImuFaults node;
  const Status s = node.configure(testing::params_from_yaml(kImuFaultsParams, "stuck_length_s: [0.5, 0.1]"));
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("stuck_length_s"), std::string::npos) << s.message();
  const Status w = node.configure(testing::params_from_yaml(kImuFaultsParams, "gap_windows_s: [1, 2, 3]"));
  ASSERT_FALSE(w);
  EXPECT_NE(w.message().find("gap_windows_s"), std::string::npos) << w.message();
}

}  // namespace
}  // namespace slvnav::fault_injection
