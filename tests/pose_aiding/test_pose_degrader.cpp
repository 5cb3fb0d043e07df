// pose_degrader: the noise in world axes with the configured sigmas, exact decimation, the nearest-sample rate on a
// jittered input, dropouts at their probability and in their windows, the latency added exactly, pose-only output,
// independent random streams and seeds, and the configuration errors.
#include "support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace slvnav::pose_aiding {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;
using test::degrade;
using test::degrader_params;
using test::pose_stream;
using test::yaml_list;

constexpr Timestamp kMs = 1'000'000;

TEST(PoseDegrader, NoiseIsAWorldFrameRotationVectorWithTheConfiguredSigmas) {
  // A constant attitude rolled 90 deg and turned 30 deg: body and world axes differ, so per-axis sigmas tell the
  // frames apart (noise applied in the body frame would put the E sigma on another axis).
  const int n = 20000;
  std::vector<PoseSample> in = pose_stream(n, 10 * kMs);
  for (auto& s : in) s.C_bw = dcm_from_euler(90 * kDegToRad, 0.0, 30 * kDegToRad);
  const Vec3 att_deg(0.05, 0.2, 0.5), pos_mm(1, 2, 5);
  const Params p =
      degrader_params("attitude_noise_deg: " + yaml_list(att_deg) + "\nposition_noise_mm: " + yaml_list(pos_mm));
  const std::vector<PoseSample> out = degrade(p, in);
  ASSERT_EQ(out.size(), in.size());
  Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> sq = Eigen::Matrix<double, 6, 6>::Zero();
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix<double, 6, 1> e;
    e << so3_log(out[i].C_bw * in[i].C_bw.transpose()), out[i].p_w - in[i].p_w;  // C_out = Exp(n) C_in, world n
    sum += e;
    sq += e * e.transpose();
  }
  const Eigen::Matrix<double, 6, 1> sigma = (Eigen::Matrix<double, 6, 1>() << att_deg * kDegToRad, pos_mm * 1e-3).finished();
  for (int k = 0; k < 6; ++k) {
    const double mean = sum(k) / n, sd = std::sqrt(sq(k, k) / n - mean * mean);
    // The sample sd of 20000 normals is within 0.5 % (1 sigma) of the truth: 3 % is 6 sigma.
    EXPECT_NEAR(sd / sigma(k), 1.0, 0.03) << "component " << k;
    EXPECT_LT(std::abs(mean), 5.0 * sigma(k) / std::sqrt(n)) << "component " << k;
    for (int j = 0; j < k; ++j) {
      const double corr = sq(k, j) / n / (sigma(k) * sigma(j));
      EXPECT_LT(std::abs(corr), 0.04) << k << ", " << j;  // independent components (1 sigma: 0.007)
    }
  }
}

TEST(PoseDegrader, DecimationKeepsEveryNthSampleAddsTheLatencyAndClearsWhatMocapDoesNotGive) {
  const std::vector<PoseSample> in = pose_stream(101, 50 * kMs);
  const Params p = degrader_params("decimation: 2\nlatency_s: 0.02");
  RecordingReporter rep;
  PoseDegraderCounters c;
  const std::vector<PoseSample> out = degrade(p, in, 1, &rep, &c);
  ASSERT_EQ(out.size(), 51u);
  for (std::size_t k = 0; k < out.size(); ++k) {
    EXPECT_EQ(out[k].t, in[2 * k].t + 20 * kMs);  // exact, in integer nanoseconds
    EXPECT_EQ(out[k].C_bw, in[2 * k].C_bw);       // no noise configured: the pose itself
    EXPECT_EQ(out[k].p_w, in[2 * k].p_w);
    EXPECT_EQ(out[k].flags, 0u);
    EXPECT_EQ(out[k].v_w, Vec3::Zero());
    EXPECT_EQ(out[k].bias_gyro, Vec3::Zero());
  }
  EXPECT_EQ(c.samples_in, 101);
  EXPECT_EQ(c.samples_decimated, 50);
  EXPECT_EQ(c.samples_out, 51);
  EXPECT_EQ(rep.counters.at("samples_decimated"), 50);
  EXPECT_EQ(rep.counters.at("samples_out"), 51);
}

TEST(PoseDegrader, RateTakesTheSampleNearestToEachTickOfAJitteredInput) {
  // 20 Hz input jittered by up to +-3 ms, 10 Hz out: each tick k * 100 ms has the sample 2k within 3 ms, and its
  // neighbours 2k +- 1 are 47-53 ms away, so the nearest sample is exactly every second one, whichever side of the
  // tick the jitter puts it (a "first sample at or after the tick" rule would take 2k + 1 whenever 2k falls early).
  const std::vector<Timestamp> jitter = {0, 2 * kMs, -3 * kMs, 1 * kMs, 3 * kMs, -2 * kMs, -1 * kMs};
  const std::vector<PoseSample> in = pose_stream(401, 50 * kMs, 1'000'000'000, jitter);
  Params p = degrader_params("rate_hz: 10");
  PoseDegraderCounters c;
  const std::vector<PoseSample> out = degrade(p, in, 1, nullptr, &c);
  ASSERT_EQ(out.size(), 201u);
  for (std::size_t k = 0; k < out.size(); ++k) EXPECT_EQ(out[k].t, in[2 * k].t) << k;
  EXPECT_EQ(c.samples_decimated + c.samples_out, c.samples_in);

  // 200 Hz to 30 Hz (no integer ratio): every output within half an input period of its tick, one per tick.
  const std::vector<PoseSample> fast = pose_stream(2001, 5 * kMs);
  p.set("rate", 30.0);
  const std::vector<PoseSample> thirty = degrade(p, fast);
  const Timestamp period = from_seconds(1.0 / 30.0);
  ASSERT_EQ(thirty.size(), static_cast<std::size_t>((fast.back().t - fast.front().t) / period + 1));
  for (std::size_t k = 0; k < thirty.size(); ++k) {
    const Timestamp tick = fast.front().t + static_cast<Timestamp>(k) * period;
    EXPECT_LE(std::abs(thirty[k].t - tick), 5 * kMs / 2) << k;
  }
}

TEST(PoseDegrader, RandomDropoutsHaveTheirProbabilityAndWindowsDropEverythingInside) {
  const int n = 20000;
  const std::vector<PoseSample> in = pose_stream(n, 10 * kMs);
  const Params p = degrader_params("dropout_probability: 0.1");
  PoseDegraderCounters c;
  (void)degrade(p, in, 3, nullptr, &c);
  // Binomial(20000, 0.1): mean 2000, sd 42; 5 sd either side.
  EXPECT_NEAR(static_cast<double>(c.dropouts_random), 2000.0, 5 * 42.4);
  EXPECT_EQ(c.samples_out + c.dropouts_random, n);
  EXPECT_EQ(c.dropouts_window, 0);

  // Windows [1, 2) s and [5.005, 5.035) s after the first sample: 100 and 3 samples at 10 ms spacing.
  Params w = degrader_params("dropout_windows_s: [1.0, 2.0, 5.005, 5.035]");
  RecordingReporter rep;
  const std::vector<PoseSample> out = degrade(w, in, 3, &rep, &c);
  EXPECT_EQ(c.dropouts_window, 103);
  EXPECT_EQ(c.dropouts_random, 0);
  EXPECT_EQ(static_cast<int>(out.size()), n - 103);
  for (const PoseSample& s : out) {
    const Timestamp since = s.t - in.front().t;
    EXPECT_FALSE(since >= 1000 * kMs && since < 2000 * kMs) << since;
  }
  EXPECT_TRUE(rep.warnings.empty());
  // A window after the stream's end drops nothing and is warned about.
  w.set("dropout_windows", std::vector<double>{500.0, 501.0});
  (void)degrade(w, in, 3, &rep, &c);
  EXPECT_EQ(c.dropouts_window, 0);
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_NE(rep.warnings[0].find("after the last input sample"), std::string::npos) << rep.warnings[0];
}

TEST(PoseDegrader, DropoutsDoNotChangeTheNoiseOfTheSamplesKept) {
  const std::vector<PoseSample> in = pose_stream(2000, 10 * kMs);
  Params p = degrader_params();
  p.set("attitude_noise", std::vector<double>{0.001, 0.001, 0.001});  // rad (SI)
  p.set("position_noise", std::vector<double>{0.001, 0.001, 0.001});  // m
  const std::vector<PoseSample> all = degrade(p, in, 5);
  p.set("dropout_probability", 0.3);
  p.set("dropout_windows", std::vector<double>{3.0, 4.0});
  const std::vector<PoseSample> some = degrade(p, in, 5);
  ASSERT_LT(some.size(), all.size() * 8 / 10);
  std::size_t j = 0;
  for (const PoseSample& s : some) {
    while (all[j].t != s.t) ++j;
    EXPECT_EQ(s.C_bw, all[j].C_bw);
    EXPECT_EQ(s.p_w, all[j].p_w);
  }
}

TEST(PoseDegrader, TheSameSeedGivesTheSameBytesAndAnotherSeedOthers) {
  const std::vector<PoseSample> in = pose_stream(500, 10 * kMs);
  const Params p = degrader_params("position_noise_mm: [1, 1, 1]\ndropout_probability: 0.2");
  const std::vector<PoseSample> a = degrade(p, in, 11), b = degrade(p, in, 11), c = degrade(p, in, 12);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].t, b[k].t);
    EXPECT_EQ(a[k].p_w, b[k].p_w);
  }
  bool differs = a.size() != c.size();
  for (std::size_t k = 0; !differs && k < a.size(); ++k) differs = a[k].t != c[k].t || a[k].p_w != c[k].p_w;
  EXPECT_TRUE(differs);
}

TEST(PoseDegrader, ConfigurationErrorsNameTheKey) {
  auto error_of = [](const Params& p) {
    PoseDegrader d;
    const Status s = d.configure(p);
    EXPECT_FALSE(s.is_ok());
    return s.message();
  };
  EXPECT_NE(error_of(degrader_params("decimation: 2\nrate_hz: 10"))
                .find("rate_hz = 10.000000 and decimation = 2 both select samples; give one of them"),
            std::string::npos);
  EXPECT_NE(error_of(degrader_params("dropout_windows_s: [1.0, 2.0, 3.0]"))
                .find("dropout_windows_s: expected pairs [start, end, ...], found 3 numbers"),
            std::string::npos);
  EXPECT_NE(error_of(degrader_params("dropout_windows_s: [1.0, 2.0, 4.0, 3.0]"))
                .find("dropout_windows_s: window 1 [4.000000, 3.000000) s does not end after it starts"),
            std::string::npos);
  // What the declaration bounds is the engine's to refuse, naming the key and the bound: a decimation of 0, and a
  // rate whose period would round to 0 ns.
  std::string errors = param_errors(kPoseDegraderParams, "decimation: 0");
  EXPECT_NE(errors.find("decimation = 0; violated constraint: 1 <= decimation <= 1000000000"), std::string::npos)
      << errors;
  errors = param_errors(kPoseDegraderParams, "rate_hz: 2e9");
  EXPECT_NE(errors.find("rate_hz = 2000000000; violated constraint: 0 <= rate_hz <= 1000000"), std::string::npos)
      << errors;
  EXPECT_EQ(param_errors(kPoseDegraderParams, "decimation: 2\nrate_hz: 1000000"), "");  // the plugin's to refuse
  // A non-pose sample on the input is an error naming what came.
  PoseDegrader d;
  ASSERT_TRUE(d.configure(degrader_params()).is_ok());
  RecordingEmitter e;
  const Status s = d.consume(0, ImuSample{}, e);
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("expected a pose sample on input port 'pose', got a imu sample"), std::string::npos);
}

}  // namespace
}  // namespace slvnav::pose_aiding
