// Initialisation and IMU noise from a rest segment (engine/include/slvnav/engine/rest_init.hpp): synthetic segments
// with known biases, attitude and noise; streams without a rest; the initial_state keys' validation; and the
// shipped EuRoC V1_01 segment against vicon2gt, with the INS-only replay started from it.
//
// Tolerances are 4 standard deviations of the quantity tested, the deviation derived from the simulated noise
// (two-sided, 6e-5 per comparison); the draws are seeded, so a pass does not depend on luck from run to run.
#include "test_support.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/rest_init.hpp>
#include <slvnav/earth_model.hpp>
#include <slvnav/random.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;
constexpr Timestamp kDt = 5'000'000;  // 200 Hz, as the EuRoC IMU
constexpr double kDtS = 0.005;

struct Truth {
  Mat3 C_bw = Mat3::Identity();
  Vec3 bias_gyro = Vec3::Zero();
  Vec3 bias_accel = Vec3::Zero();
  double sigma_gyro = 0.0;   // rad/s per sample
  double sigma_accel = 0.0;  // m/s^2 per sample
  double gravity = 9.80665;
  Vec3 up_w = Vec3::UnitZ();
  Vec3 earth_rate_w = Vec3::Zero();
};

Vec3 noise(NormalStream& rng, double sigma) { return sigma * Vec3(rng.next(), rng.next(), rng.next()); }

/// n samples at rest (f = C^T g up + b_a, omega = C^T omega_ie + b_g, plus white noise), continuing `out`'s clock.
void append_rest(std::vector<ImuSample>& out, const Truth& tr, std::size_t n, NormalStream& rng) {
  for (std::size_t i = 0; i < n; ++i) {
    ImuSample s;
    s.t = out.empty() ? 0 : out.back().t + kDt;
    s.gyro = tr.C_bw.transpose() * tr.earth_rate_w + tr.bias_gyro + noise(rng, tr.sigma_gyro);
    s.accel = tr.C_bw.transpose() * (tr.gravity * tr.up_w) + tr.bias_accel + noise(rng, tr.sigma_accel);
    out.push_back(s);
  }
}

/// n samples of motion: the rest readings plus a 10 deg/s yaw rate and 1 m/s^2 forward.
void append_motion(std::vector<ImuSample>& out, const Truth& tr, std::size_t n, NormalStream& rng) {
  const std::size_t first = out.size();
  append_rest(out, tr, n, rng);
  for (std::size_t i = first; i < out.size(); ++i) {
    out[i].gyro += Vec3(0, 0, 10.0 * kDegToRad);
    out[i].accel += Vec3(1.0, 0, 0);
  }
}

Truth known_truth() {
  Truth tr;
  tr.C_bw = dcm_from_euler(3.0 * kDegToRad, -5.0 * kDegToRad, 40.0 * kDegToRad);
  tr.bias_gyro = Vec3(0.01, -0.02, 0.005);
  tr.bias_accel = Vec3(0.05, -0.03, 0.08);
  tr.sigma_gyro = 0.02;   // 1.1 deg/s: the EuRoC IMU's vibration at rest
  tr.sigma_accel = 0.4;
  tr.gravity = 9.8;
  tr.earth_rate_w = earth::rotation_rate_enu(47.0 * kDegToRad);
  return tr;
}

/// The detection's defaults are tuned for the EuRoC IMU, whose vibration averages out faster than white noise; the
/// synthetic white noise (0.4 m/s^2) leaves each 0.25 s window's mean with sqrt(3) * 0.4 / sqrt(50) = 0.1 m/s^2 of
/// scatter, so these tests put the specific-force threshold at 0.5 m/s^2 (5 of those; the motion is 1 m/s^2).
RestDetectionConfig synthetic_config() {
  RestDetectionConfig c;
  c.accel_threshold = 0.5;
  return c;
}

TEST(RestInit, DetectsTheRestAndEndsItBeforeTheMotion) {
  // 10 s at rest, then motion. With 0.25 s windows (50 samples) the window starting at 10.0 s fails both tests; the
  // window before it is dropped as well, so the rest is the first 39 windows: samples [0, 1950).
  NormalStream rng(1);
  const Truth tr = known_truth();
  std::vector<ImuSample> imu;
  append_rest(imu, tr, 2000, rng);
  append_motion(imu, tr, 400, rng);
  const RestSegment seg = detect_rest(imu, synthetic_config());
  ASSERT_TRUE(seg.found) << seg.why;
  EXPECT_EQ(seg.ended_by, "motion");
  EXPECT_EQ(seg.t_motion, 10 * kNanosPerSecond);
  EXPECT_NEAR(seg.gyro_change * kRadToDeg, 10.0, 0.5);
  EXPECT_NEAR(seg.accel_change, 1.0, 0.2);
  EXPECT_EQ(seg.begin, 0u);
  EXPECT_EQ(seg.end, 1950u);
  EXPECT_EQ(seg.windows, 39u);
  EXPECT_EQ(seg.t_end, imu[1949].t);
  // The window means scatter by sigma / sqrt(50): 0.16 deg/s and 0.057 m/s^2, well inside the thresholds.
  EXPECT_LT(seg.gyro_change_max_rest, 4.0 * tr.sigma_gyro * std::sqrt(2.0 / 50.0) * std::sqrt(3.0));
  EXPECT_LT(seg.accel_change_max_rest, synthetic_config().accel_threshold);

  RestDetectionConfig capped = synthetic_config();
  capped.max_duration_s = 3.0;
  const RestSegment c = detect_rest(imu, capped);
  ASSERT_TRUE(c.found);
  EXPECT_EQ(c.ended_by, "max_duration");
  EXPECT_EQ(c.windows, 12u);
  EXPECT_EQ(c.end, 600u);
}

TEST(RestInit, RecoversBiasesAndNoiseWithThePosesAttitude) {
  NormalStream rng(2);
  const Truth tr = known_truth();
  std::vector<ImuSample> imu;
  append_rest(imu, tr, 2000, rng);
  append_motion(imu, tr, 200, rng);
  const RestSegment seg = detect_rest(imu, synthetic_config());
  ASSERT_TRUE(seg.found) << seg.why;
  const RestStatistics st = rest_statistics(imu, seg, 0.25);
  const double n = static_cast<double>(st.samples);
  ASSERT_EQ(st.samples, 1950u);
  EXPECT_NEAR(st.dt_s, kDtS, 1e-12);
  // A sample standard deviation from m degrees of freedom has a relative standard error of 1 / sqrt(2 m).
  const double rel = 4.0 / std::sqrt(2.0 * (n - static_cast<double>(st.windows)));
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(st.sigma_gyro[k] / tr.sigma_gyro, 1.0, rel) << k;
    EXPECT_NEAR(st.sigma_accel[k] / tr.sigma_accel, 1.0, rel) << k;
    EXPECT_NEAR(st.gyro_density[k] / (tr.sigma_gyro * std::sqrt(kDtS)), 1.0, rel) << k;
    EXPECT_NEAR(st.accel_density[k] / (tr.sigma_accel * std::sqrt(kDtS)), 1.0, rel) << k;
    // White noise: the standard error of the mean is sigma / sqrt(N); the batch-means value (39 windows) can only
    // raise it, by its own scatter of 1 / sqrt(2 * 38).
    EXPECT_GE(st.sem_gyro[k], st.sigma_gyro[k] / std::sqrt(n));
    EXPECT_LE(st.sem_gyro[k], st.sigma_gyro[k] / std::sqrt(n) * (1.0 + 4.0 / std::sqrt(2.0 * 38.0)));
  }
  EXPECT_NEAR(isotropic_density(Vec3(1, 2, 2)), std::sqrt(3.0), 1e-15);

  RestInitInputs in;
  in.estimate_bias = true;
  in.C_bw_pose = tr.C_bw;
  in.earth_rate_w = tr.earth_rate_w;
  in.gravity = tr.gravity;
  const RestInitResult r = rest_initialise(st, in);
  EXPECT_TRUE(r.C_bw.isApprox(tr.C_bw, 1e-15));
  for (int k = 0; k < 3; ++k) {
    // With the true attitude the biases are the means less the known rest readings: the means' noise only.
    EXPECT_NEAR(r.bias_gyro[k], tr.bias_gyro[k], 4.0 * tr.sigma_gyro / std::sqrt(n)) << k;
    EXPECT_NEAR(r.bias_accel[k], tr.bias_accel[k], 4.0 * tr.sigma_accel / std::sqrt(n)) << k;
    EXPECT_NEAR(r.P_gyro_bias(k, k), st.sem_gyro[k] * st.sem_gyro[k], 1e-18);
  }
  // Earth rate (47 deg N, 11 deg/h vertical) was taken out: without it the bias would carry it.
  in.earth_rate_w = Vec3::Zero();
  const RestInitResult no_earth = rest_initialise(st, in);
  EXPECT_NEAR((no_earth.bias_gyro - r.bias_gyro - tr.C_bw.transpose() * tr.earth_rate_w).norm(), 0.0, 1e-15);
}

TEST(RestInit, LevellingFindsRollAndPitchAndKeepsThePosesHeading) {
  NormalStream rng(3);
  const Truth tr = known_truth();
  std::vector<ImuSample> imu;
  append_rest(imu, tr, 2000, rng);
  const RestSegment seg = detect_rest(imu, synthetic_config());
  ASSERT_TRUE(seg.found) << seg.why;
  EXPECT_EQ(seg.ended_by, "end_of_data");
  const RestStatistics st = rest_statistics(imu, seg, 0.25);
  const double n = static_cast<double>(st.samples);
  // The pose source is off by 2 deg, -1.5 deg (tilt) and 0.7 deg (heading).
  const Vec3 phi_ref = Vec3(2.0, -1.5, 0.7) * kDegToRad;
  RestInitInputs in;
  in.level = true;
  in.C_bw_pose = so3_exp(phi_ref) * tr.C_bw;
  in.gravity = tr.gravity;
  in.earth_rate_w = tr.earth_rate_w;

  // With the accelerometer bias known (bias: reference), the tilt error is the mean force's noise over g.
  in.bias_accel = tr.bias_accel;
  in.P_accel_bias = Mat3::Zero();
  const RestInitResult known = rest_initialise(st, in);
  const Vec3 phi = so3_log(known.C_bw * tr.C_bw.transpose());
  const double sigma_tilt = tr.sigma_accel / std::sqrt(n) / tr.gravity;  // 0.053 deg
  EXPECT_NEAR(phi.x(), 0.0, 4.0 * sigma_tilt);
  EXPECT_NEAR(phi.y(), 0.0, 4.0 * sigma_tilt);
  // Heading: the pose's, up to second order in its error (|phi_ref|^2 = 1.3e-3 rad).
  EXPECT_NEAR(phi.z(), phi_ref.z(), phi_ref.squaredNorm());
  // Its covariance: the mean force's standard errors through the levelling, -(1/g) up x (C n_f), linearised at the
  // estimate.
  const Mat3 M = -skew(Vec3::UnitZ()) / tr.gravity;
  const Mat3 C = known.C_bw;
  const Mat3 P_tilt = M * C * Mat3(st.sem_accel.cwiseAbs2().asDiagonal()) * C.transpose() * M.transpose();
  EXPECT_LT((known.P_att_accel.block<2, 2>(0, 0) - P_tilt.block<2, 2>(0, 0)).norm(), 1e-12 * P_tilt.norm());
  EXPECT_NEAR(known.P_att_accel(2, 2), in.P_att(2, 2), 1e-18);
  EXPECT_TRUE(known.bias_accel.isApprox(tr.bias_accel));

  // With the bias from the rest too (bias: rest), the horizontal bias becomes a tilt of -(1/g) up x (C b_a) and only
  // the bias along gravity is found.
  in.estimate_bias = true;
  in.bias_accel = Vec3::Zero();
  const RestInitResult raw = rest_initialise(st, in);
  const Vec3 phi_raw = so3_log(raw.C_bw * tr.C_bw.transpose());
  const Vec3 b_w = tr.C_bw * tr.bias_accel;
  const Vec3 expected_tilt = -Vec3::UnitZ().cross(b_w) / tr.gravity;
  EXPECT_NEAR(phi_raw.x(), expected_tilt.x(), 4.0 * sigma_tilt);
  EXPECT_NEAR(phi_raw.y(), expected_tilt.y(), 4.0 * sigma_tilt);
  const Mat3 P_v = Vec3::UnitZ() * Vec3::UnitZ().transpose();
  const Vec3 along_gravity = tr.C_bw.transpose() * P_v * b_w;
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(raw.bias_accel[k], along_gravity[k], 4.0 * tr.sigma_accel / std::sqrt(n)) << k;
  // The compensated mean force is exactly the estimated gravity: the INS starts at rest.
  EXPECT_LT((raw.C_bw * (st.mean_accel - raw.bias_accel) - tr.gravity * Vec3::UnitZ()).norm(), 1e-12);

  // An up direction off z_w (a motion-capture room's gravity tilt) is levelled to, not z_w.
  Truth tilted = tr;
  tilted.up_w = Vec3(std::tan(0.3 * kDegToRad), 0.0, 1.0).normalized();
  std::vector<ImuSample> imu2;
  append_rest(imu2, tilted, 2000, rng);
  const RestStatistics st2 = rest_statistics(imu2, detect_rest(imu2, synthetic_config()), 0.25);
  in.estimate_bias = false;
  in.bias_accel = tr.bias_accel;
  in.up_w = tilted.up_w;
  const Vec3 phi2 = so3_log(rest_initialise(st2, in).C_bw * tr.C_bw.transpose());
  EXPECT_NEAR(phi2.x(), 0.0, 4.0 * sigma_tilt);
  EXPECT_NEAR(phi2.y(), 0.0, 4.0 * sigma_tilt);
}

/// Mean NEES of [phi, nabla] (6 dof) and of the gyro bias (3 dof) over `trials` simulated rest segments in which
/// the pose error and the prior accelerometer bias are drawn from the covariances rest_initialise() is given.
std::pair<double, double> mean_nees(bool level, bool estimate_bias, int trials, std::uint64_t seed) {
  NormalStream rng(seed);
  const Truth base = known_truth();
  Mat3 P_att = Vec3(std::pow(0.5 * kDegToRad, 2), std::pow(0.5 * kDegToRad, 2), std::pow(2.0 * kDegToRad, 2)).asDiagonal();
  const Mat3 P_ba = Mat3::Identity() * 0.05 * 0.05;
  RestDetectionConfig cfg;
  cfg.window_s = 0.05;  // 200 windows: the batch-means standard error is itself within 5 % (see the header)
  cfg.accel_threshold = 10.0;  // no motion here: the detection is not under test, and a 10-sample window is noisy
  cfg.gyro_threshold = 20.0 * kDegToRad;
  double nees = 0.0, nees_gyro = 0.0;
  for (int k = 0; k < trials; ++k) {
    Truth tr = base;
    const Vec3 nabla0 = P_ba.diagonal().cwiseSqrt().cwiseProduct(Vec3(rng.next(), rng.next(), rng.next()));
    const Vec3 phi_ref = P_att.diagonal().cwiseSqrt().cwiseProduct(Vec3(rng.next(), rng.next(), rng.next()));
    // bias: rest starts from no bias (the prior is zero with covariance P_ba); bias: reference from a given one.
    const Vec3 b_prior = estimate_bias ? Vec3::Zero() : base.bias_accel;
    tr.bias_accel = b_prior + nabla0;
    tr.sigma_accel = 0.3;
    std::vector<ImuSample> imu;
    append_rest(imu, tr, 2000, rng);
    const RestSegment seg = detect_rest(imu, cfg);
    if (!seg.found) {
      ADD_FAILURE() << seg.why;
      return {0, 0};
    }
    const RestStatistics st = rest_statistics(imu, seg, cfg.window_s);
    RestInitInputs in;
    in.level = level;
    in.estimate_bias = estimate_bias;
    in.C_bw_pose = so3_exp(phi_ref) * tr.C_bw;
    in.bias_accel = estimate_bias ? Vec3::Zero() : b_prior;
    in.earth_rate_w = tr.earth_rate_w;
    in.gravity = tr.gravity;
    in.P_att = P_att;
    in.P_accel_bias = P_ba;
    const RestInitResult r = rest_initialise(st, in);
    Eigen::Matrix<double, 6, 1> x;
    x << so3_log(r.C_bw * tr.C_bw.transpose()), tr.bias_accel - r.bias_accel;
    nees += x.dot(r.P_att_accel.ldlt().solve(x));
    if (estimate_bias) {
      const Vec3 e = tr.bias_gyro - r.bias_gyro;
      nees_gyro += e.dot(r.P_gyro_bias.ldlt().solve(e));
    }
  }
  return {nees / trials, nees_gyro / trials};
}

TEST(RestInit, CovarianceMatchesTheScatterOfTheEstimates) {
  // 300 trials: the mean of a chi-square with d dof has a standard deviation of sqrt(2 d / 300); bounds at 4 of them.
  const int trials = 300;
  const double half6 = 4.0 * std::sqrt(12.0 / trials), half3 = 4.0 * std::sqrt(6.0 / trials);
  struct Case {
    bool level, bias;
    const char* what;
  };
  const Case cases[] = {{false, true, "roll_pitch: pose, bias: rest"},
                        {true, true, "roll_pitch: rest, bias: rest"},
                        {true, false, "roll_pitch: rest, bias: reference"}};
  std::uint64_t seed = 10;
  for (const Case& c : cases) {
    const auto [nees, nees_gyro] = mean_nees(c.level, c.bias, trials, ++seed);
    std::printf("%s: mean NEES [phi, nabla] %.2f (6 dof), gyro bias %.2f (3 dof)\n", c.what, nees, nees_gyro);
    EXPECT_NEAR(nees, 6.0, half6) << c.what;
    if (c.bias) {
      EXPECT_NEAR(nees_gyro, 3.0, half3) << c.what;
    }
  }
}

TEST(RestInit, RefusesAStreamWithoutARest) {
  NormalStream rng(4);
  const Truth tr = known_truth();
  // Motion from the first sample: a yaw rate swinging by +-30 deg/s at 0.5 Hz.
  std::vector<ImuSample> moving;
  append_rest(moving, tr, 2000, rng);
  for (std::size_t i = 0; i < moving.size(); ++i)
    moving[i].gyro.z() += 30.0 * kDegToRad * std::sin(2.0 * kPi * 0.5 * static_cast<double>(i) * kDtS);
  const RestSegment m = detect_rest(moving, synthetic_config());
  EXPECT_FALSE(m.found);
  EXPECT_EQ(m.ended_by, "motion");
  EXPECT_NE(m.why.find("motion from 0.25 s"), std::string::npos) << m.why;
  EXPECT_NE(m.why.find("gyro_threshold_deg_s = 2"), std::string::npos) << m.why;

  // A rest shorter than min_duration_s (0.6 s, of which two whole windows are kept) is refused as well.
  std::vector<ImuSample> short_rest;
  append_rest(short_rest, tr, 120, rng);
  append_motion(short_rest, tr, 400, rng);
  const RestSegment s = detect_rest(short_rest, synthetic_config());
  EXPECT_FALSE(s.found);
  EXPECT_NE(s.why.find("lasts 0.25 s"), std::string::npos) << s.why;
  EXPECT_NE(s.why.find("min_duration_s = 1"), std::string::npos) << s.why;

  // A gap in the IMU ends the rest: at 2 s it leaves a usable 2 s rest; at 0.5 s a refusal that names it.
  for (const double gap_at : {2.0, 0.5}) {
    std::vector<ImuSample> gap;
    append_rest(gap, tr, static_cast<std::size_t>(gap_at / kDtS), rng);
    std::vector<ImuSample> after;
    append_rest(after, tr, 1000, rng);
    for (ImuSample& x : after) x.t += gap.back().t + kNanosPerSecond;  // 1 s without samples
    gap.insert(gap.end(), after.begin(), after.end());
    const RestSegment g = detect_rest(gap, synthetic_config());
    EXPECT_EQ(g.ended_by, "imu_gap") << gap_at;
    EXPECT_EQ(g.found, gap_at > 1.0) << g.why;
    if (!g.found) {
      EXPECT_NE(g.why.find("a gap in the IMU at"), std::string::npos) << g.why;
    }
  }
  EXPECT_FALSE(detect_rest({}, RestDetectionConfig{}).found);
}

// ---- initial_state keys -------------------------------------------------------------------------------------

/// The refusal of a graph with the engine's test plugins (test_propagator declares no parameters at all).
std::string refusal(const std::string& init) {
  const std::string text = "schema_version: 1\nscenario:\n  truth: {type: test_truth}\n"
                           "  imu: {type: test_imu, inputs: {truth: truth}}\nreference: truth\nmethods:\n"
                           "  m:\n    propagator: {type: test_propagator}\n    imu: imu\n    initial_state: " + init + "\n";
  PluginRegistry r = testing::test_registry();
  Diagnostics d;
  const ConfigNode root = parse_config_text(text, "rest.yaml", d);
  try {
    build_plan_from_tree(root, "rest.yaml", r);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(RestInit, InitialStateKeysAreCheckedWithTheirPlaceInTheFile) {
  std::string msg = refusal("{bias: rets, roll_pitch: level, imu_nosie: rest}");
  EXPECT_NE(msg.find("rest.yaml:10:27: error: bias: 'rets' is not one of zero, reference, rest, given; did you mean 'rest'?"),
            std::string::npos) << msg;
  EXPECT_NE(msg.find("rest.yaml:10:45: error: roll_pitch: 'level' is not one of pose, rest"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rest.yaml:10:52: error: unknown parameter 'imu_nosie'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean 'imu_noise'?"), std::string::npos) << msg;

  msg = refusal("{bias: reference, rest: {window_s: 0.5}}");
  EXPECT_NE(msg.find("rest.yaml:10:38: error: method 'm': initial_state.rest is given, but nothing uses it"),
            std::string::npos) << msg;

  msg = refusal("{bias: rest, rest: {window_s: 0.5, min_duration_s: 0.6, gyro_threshold_deg: 3, noise_inflation: 0}}");
  EXPECT_NE(msg.find("rest.yaml:10:76: error: unknown parameter 'gyro_threshold_deg' for type 'method 'm' "
                     "initial_state.rest'; 'gyro_threshold' is given in deg_s: write gyro_threshold_deg_s"),
            std::string::npos) << msg;
  EXPECT_NE(msg.find("noise_inflation = 0; violated constraint: 0.01 <= noise_inflation <= 1000"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rest.yaml:10:39: error: method 'm': initial_state.rest: min_duration_s = 0.6 is shorter than "
                     "two windows (window_s = 0.5)"),
            std::string::npos) << msg;
  // test_propagator declares no gravity model: the bias along gravity cannot be separated without one.
  EXPECT_NE(msg.find("rest.yaml:10:27: error: method 'm': initial_state.bias 'rest' needs the magnitude of gravity"),
            std::string::npos) << msg;

  msg = refusal("{imu_noise: rest}");
  EXPECT_NE(msg.find("rest.yaml:10:32: error: method 'm': initial_state.imu_noise 'rest' replaces the propagator's "
                     "white-noise densities 'gyro_arw' and 'accel_white', but propagator type 'test_propagator' "
                     "declares no real parameter 'gyro_arw'"),
            std::string::npos) << msg;

  msg = refusal("{imu_noise: rest, rest: 3}");
  EXPECT_NE(msg.find("initial_state.rest must be a map of rest-segment parameters (a scalar given)"), std::string::npos)
      << msg;
  msg = refusal("{roll_pitch: rest, rest: {gravity: rest}}");
  EXPECT_NE(msg.find("initial_state.rest.gravity 'rest' takes g = |mean f|, which only means something with bias: rest"),
            std::string::npos) << msg;
  // Levelling alone needs nothing from the propagator.
  EXPECT_EQ(refusal("{roll_pitch: rest, rest: {window_s: 0.1, min_duration_s: 0.5}}"), "");
}

/// A file in the temporary folder with `text`; removed with the object.
struct TempFile {
  explicit TempFile(const std::string& text)
      : path((fs::temp_directory_path() / fs::unique_path("slvnav-imu-%%%%%%%%.yaml")).string()) {
    std::ofstream(path) << text;
  }
  ~TempFile() { fs::remove(path); }
  std::string path;
};

TEST(InitialInputs, GivenBiasesAndTheNoiseFileAreCheckedWithTheirPlaceInTheFile) {
  std::string msg = refusal("{gyro_bias_rad_s: [0, 0, 0]}");
  EXPECT_NE(msg.find("rest.yaml:10:21: error: method 'm': initial_state.gyro_bias_rad_s is given, but "
                     "initial_state.bias is 'zero'; set bias: given"),
            std::string::npos) << msg;
  msg = refusal("{bias: given, gyro_bias_rad_s: [0, 0, 0]}");
  EXPECT_NE(msg.find("rest.yaml:10:27: error: method 'm': initial_state.bias 'given' needs gyro_bias_rad_s and "
                     "accel_bias_m_s2"),
            std::string::npos) << msg;
  msg = refusal("{bias: given, gyro_bias_rad_s: [0, 0], accel_bias_m_s2: [0, 0, 0]}");
  EXPECT_NE(msg.find("gyro_bias_rad_s: expected 3 numbers"), std::string::npos) << msg;
  msg = refusal("{imu_noise: file}");
  EXPECT_NE(msg.find("rest.yaml:10:32: error: method 'm': initial_state.imu_noise 'file' needs imu_noise_file"),
            std::string::npos) << msg;
  msg = refusal("{imu_noise_inflation: 8}");
  EXPECT_NE(msg.find("initial_state.imu_noise_inflation is given, but initial_state.imu_noise is not 'file'"),
            std::string::npos) << msg;

  // A file without one of the four figures is refused at its map (line 2: the %YAML line became a comment); one
  // with a bad value at that value.
  const TempFile partial("%YAML:1.0\ngyroscope_noise_density: 1.6968e-04\ngyroscope_random_walk: 1.9393e-05\n"
                         "accelerometer_noise_density: 2.0e-3\n");
  msg = refusal("{imu_noise: file, imu_noise_file: " + partial.path + "}");
  EXPECT_NE(msg.find(partial.path + ":2:1: error: IMU noise file: no 'accelerometer_random_walk'"), std::string::npos)
      << msg;
  const TempFile negative("gyroscope_noise_density: 1.6968e-04\ngyroscope_random_walk: -1\n"
                          "accelerometer_noise_density: 2.0e-3\naccelerometer_random_walk: fast\n");
  msg = refusal("{imu_noise: file, imu_noise_file: " + negative.path + "}");
  EXPECT_NE(msg.find(negative.path + ":2:24: error: gyroscope_random_walk: expected a number >= 0 (SI)"),
            std::string::npos) << msg;
  EXPECT_NE(msg.find(negative.path + ":4:28: error: accelerometer_random_walk: expected a number >= 0"),
            std::string::npos) << msg;
  // A good file needs a propagator that declares what it sets (test_propagator declares nothing).
  const TempFile good("gyroscope_noise_density: 1e-4\ngyroscope_random_walk: 1e-5\n"
                      "accelerometer_noise_density: 2e-3\naccelerometer_random_walk: 3e-3\n");
  msg = refusal("{imu_noise: file, imu_noise_file: " + good.path + "}");
  EXPECT_NE(msg.find("initial_state.imu_noise 'file' sets the propagator's 'gyro_arw', but propagator type "
                     "'test_propagator' declares no real parameter of that name"),
            std::string::npos) << msg;
}

// ---- EuRoC V1_01 --------------------------------------------------------------------------------------------

using testing::real_plugins;

std::string euroc_config() { return std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/v1_01_ins_only.yaml"; }

TEST(RestInitEuroc, V1_01RestSegmentAgreesWithVicon2gt) {
  PluginRegistry r = real_plugins();
  ASSERT_NE(r.find("imu_csv"), nullptr) << "the csv_io plugin is not built in " SLVNAV_BINARY_DIR "/plugins";
  const RunPlan plan = build_plan(euroc_config(), r);
  const ScenarioData data = run_scenario(plan, r);
  const std::vector<ImuSample>& imu = data.stream(plan.methods[0].imu).imu();
  const std::vector<PoseSample>& gt = data.stream(plan.reference).poses();
  ASSERT_FALSE(gt.empty());
  const PoseSample& v2g = gt.front();  // vicon2gt at the first IMU sample (one clock)
  ASSERT_EQ(v2g.t, imu.front().t);
  ASSERT_TRUE(v2g.has(PoseSample::kHasBias));

  // The rotors run at rest; the motion starts at about 4.9 s (issue 10). The default thresholds end the rest at
  // the 5.0 s window (3.1 deg/s, 0.42 m/s^2 off the rest's mean; inside the rest at most 1.0 deg/s, 0.09 m/s^2).
  const RestSegment seg = detect_rest(imu, RestDetectionConfig{});
  ASSERT_TRUE(seg.found) << seg.why;
  EXPECT_EQ(seg.ended_by, "motion");
  const double t_end = to_seconds(seg.t_end - imu.front().t), t_motion = to_seconds(seg.t_motion - imu.front().t);
  EXPECT_GE(t_motion, 4.75);
  EXPECT_LE(t_motion, 5.0);
  EXPECT_LT(t_end, 4.9);
  EXPECT_GT(t_end, 4.5);
  const RestStatistics st = rest_statistics(imu, seg, RestDetectionConfig{}.window_s);

  // Gyro bias (the replay has no Earth rate: its Vicon frame's heading is unknown) against vicon2gt's, which the
  // reader rotated from the IMU frame S into the body frame like the readings: within 4 standard errors of the
  // rest's mean (vicon2gt's own error not counted).
  RestInitInputs in;
  in.estimate_bias = true;
  in.C_bw_pose = v2g.C_bw;
  in.gravity = earth::normal_gravity(47.3769 * kDegToRad, 450.0 + v2g.p_w.z());
  const RestInitResult pose = rest_initialise(st, in);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(pose.bias_gyro[k], v2g.bias_gyro[k], 4.0 * st.sem_gyro[k]) << k;

  // Levelling with vicon2gt's accelerometer bias taken out: body up agrees with vicon2gt's to the tilt of its
  // world frame from gravity (0.24 deg, issue 10) plus 4 sigma of the levelling noise.
  auto tilt_deg = [](const Mat3& a, const Mat3& b) {
    const Vec3 ua = a.transpose() * Vec3::UnitZ(), ub = b.transpose() * Vec3::UnitZ();
    return std::atan2(ua.cross(ub).norm(), ua.dot(ub)) * kRadToDeg;
  };
  constexpr double kFrameTilt = 0.24;
  in.estimate_bias = false;
  in.level = true;
  in.bias_accel = v2g.bias_accel;
  in.P_accel_bias = Mat3::Zero();
  const RestInitResult level_ref = rest_initialise(st, in);
  const double sigma_level = std::sqrt(level_ref.P_att_accel(0, 0) + level_ref.P_att_accel(1, 1)) * kRadToDeg;
  const double tilt_ref = tilt_deg(level_ref.C_bw, v2g.C_bw);
  EXPECT_LT(tilt_ref, kFrameTilt + 4.0 * sigma_level);
  const Vec3 e_v2g = euler_from_dcm(v2g.C_bw) * kRadToDeg, e_ref = euler_from_dcm(level_ref.C_bw) * kRadToDeg;
  EXPECT_NEAR(e_ref.x(), e_v2g.x(), kFrameTilt + 4.0 * sigma_level);
  EXPECT_NEAR(e_ref.y(), e_v2g.y(), kFrameTilt + 4.0 * sigma_level);
  // The heading is vicon2gt's: the rotation-vector difference has no vertical part, to second order in the tilt
  // (the Euler yaw itself moves by sin(pitch) times the roll change, 0.045 deg here).
  EXPECT_LT(std::abs(so3_log(level_ref.C_bw * v2g.C_bw.transpose()).z()), std::pow(tilt_ref * kDegToRad, 2));

  // Levelling on the raw force (bias: rest): vicon2gt's horizontal accelerometer bias goes into the tilt on top.
  in.estimate_bias = true;
  in.bias_accel = Vec3::Zero();
  const RestInitResult level_raw = rest_initialise(st, in);
  const Vec3 b_w = v2g.C_bw * v2g.bias_accel;
  const double bias_tilt = std::hypot(b_w.x(), b_w.y()) / in.gravity * kRadToDeg;
  const double tilt_raw = tilt_deg(level_raw.C_bw, v2g.C_bw);
  EXPECT_LT(tilt_raw, kFrameTilt + bias_tilt + 4.0 * sigma_level);
  const Vec3 e_raw = euler_from_dcm(level_raw.C_bw) * kRadToDeg;

  // The scatter with the rotors running: far above the datasheet's white noise (config/euroc/V1_01_easy/
  // imu0_sensor.yaml: 1.6968e-4 rad/s/sqrt(Hz), 2.0e-3 m/s^2/sqrt(Hz)); issue 10 found 4x the datasheet too low
  // for a consistent filter and 8x about right.
  const double gyro_d = isotropic_density(st.gyro_density), accel_d = isotropic_density(st.accel_density);
  EXPECT_GT(gyro_d, 4.0 * 1.6968e-4);
  EXPECT_GT(accel_d, 4.0 * 2.0e-3);

  std::printf("V1_01 rest: %.3f .. %.3f s, %zu samples (%zu windows), motion from %.2f s\n",
              to_seconds(seg.t_begin - imu.front().t), t_end, st.samples, st.windows, t_motion);
  for (int k = 0; k < 3; ++k)
    std::printf("  gyro bias body %c: rest %+.6f  vicon2gt %+.6f rad/s  (diff %+.2e, sem %.2e)\n", "xyz"[k],
                pose.bias_gyro[k], v2g.bias_gyro[k], pose.bias_gyro[k] - v2g.bias_gyro[k], st.sem_gyro[k]);
  std::printf("  accel bias body (pose attitude): %+.4f %+.4f %+.4f  vicon2gt %+.4f %+.4f %+.4f m/s^2\n",
              pose.bias_accel.x(), pose.bias_accel.y(), pose.bias_accel.z(), v2g.bias_accel.x(), v2g.bias_accel.y(),
              v2g.bias_accel.z());
  std::printf("  roll/pitch vicon2gt %.3f/%.3f, levelled less vicon2gt's bias %.3f/%.3f (tilt %.3f), raw %.3f/%.3f "
              "(tilt %.3f) deg; levelling sigma %.3f deg, vicon2gt horizontal bias / g %.3f deg\n",
              e_v2g.x(), e_v2g.y(), e_ref.x(), e_ref.y(), tilt_ref, e_raw.x(), e_raw.y(), tilt_raw, sigma_level,
              bias_tilt);
  std::printf("  |f| %.4f m/s^2, normal gravity %.4f m/s^2; scatter gyro %.2f %.2f %.2f deg/s, accel %.3f %.3f %.3f "
              "m/s^2\n", st.mean_accel.norm(), in.gravity, st.sigma_gyro.x() * kRadToDeg,
              st.sigma_gyro.y() * kRadToDeg, st.sigma_gyro.z() * kRadToDeg, st.sigma_accel.x(), st.sigma_accel.y(),
              st.sigma_accel.z());
  std::printf("  densities: gyro %.2f deg/sqrt(h) (datasheet 0.583, x%.1f), accel %.0f ug/sqrt(Hz) (datasheet 204, "
              "x%.1f)\n", gyro_d * kRadToDeg * 60.0, gyro_d / 1.6968e-4, accel_d / (1e-6 * earth::kStandardGravity),
              accel_d / 2.0e-3);
}

TEST(RestInitEuroc, InsOnlyStartedFromTheRestIsWithinAnOrderOfMagnitudeOfTheReferenceStart) {
  PluginRegistry r = real_plugins();
  ASSERT_NE(r.find("ins_error_model"), nullptr) << "the ins plugin is not built in " SLVNAV_BINARY_DIR "/plugins";
  const RunPlan plan = build_plan(testing::data_file("rest_init/v1_01_rest.yaml"), r);
  ASSERT_EQ(plan.methods.size(), 3u);
  ASSERT_EQ(plan.methods[0].name, "ins_only");
  ASSERT_TRUE(plan.methods[0].initial.bias_from_reference);
  ASSERT_TRUE(plan.methods[1].initial.bias_from_rest);
  const ComparisonResult res = run_comparison(plan, r, {}, 1);
  // INS only over 145 s drifts by kilometres whatever the start; the rest's start must stay within a factor of 10
  // of vicon2gt's biases (a wrong sign or axis of a bias is off by far more: bias: zero gives 98 deg heading RMSE).
  for (std::size_t m = 1; m < plan.methods.size(); ++m)
    for (int c = 0; c < kNumErrorChannels; ++c) {
      const double ref = res.evaluations[0].stats[static_cast<std::size_t>(c)].rmse;
      const double rest = res.evaluations[m].stats[static_cast<std::size_t>(c)].rmse;
      EXPECT_LT(rest, 10.0 * ref) << plan.methods[m].name << " " << kErrorChannelNames[c];
    }
  std::printf("%s", format_table(plan, res, {}, "rmse").c_str());

  // summary.json carries the rest block for the rest methods only.
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-rest-%%%%%%%%");
  write_outputs(out.string(), plan, r, res, {});
  std::ifstream in((out / "summary.json").string());
  const nlohmann::json s = nlohmann::json::parse(in);
  fs::remove_all(out);
  EXPECT_FALSE(s["methods"]["ins_only"].contains("initial_state_rest"));
  const nlohmann::json& b = s["methods"]["ins_rest_level"]["initial_state_rest"];
  EXPECT_EQ(b["ended_by"], "motion");
  EXPECT_EQ(b["samples"], 950);
  EXPECT_NEAR(b["t_end_s"].get<double>(), 4.745, 1e-3);
  EXPECT_EQ(b["uses"]["roll_pitch"], "rest");
  EXPECT_EQ(b["gyro_bias_rad_s"].size(), 3u);
  // imu_noise: rest handed the isotropic densities (times noise_inflation = 1) to the propagator.
  EXPECT_DOUBLE_EQ(b["propagator_gyro_arw_deg_sqrt_h"].get<double>(), b["gyro_arw_isotropic_deg_sqrt_h"].get<double>());
  EXPECT_FALSE(s["methods"]["ins_rest"]["initial_state_rest"].contains("propagator_gyro_arw_deg_sqrt_h"));
}

/// Builds `methods_yaml` on top of the shipped INS-only replay (its `ins_only` method can be inherited).
RunPlan euroc_plan_with(PluginRegistry& r, const std::string& methods_yaml, const std::string& name) {
  const fs::path file = fs::temp_directory_path() / fs::unique_path(name + "-%%%%%%%%.yaml");
  std::ofstream(file.string()) << "include: " << euroc_config() << "\nmethods:\n" << methods_yaml;
  struct Remove {
    fs::path p;
    ~Remove() { fs::remove(p); }
  } remove{file};
  return build_plan(file.string(), r);
}

std::string vec_text(const Vec3& v) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g, %.17g]", v.x(), v.y(), v.z());
  return buf;
}

TEST(InitialInputsEuroc, GivenBiasesEqualTheReferencesAndTheNoiseFileReachesThePropagator) {
  PluginRegistry r = real_plugins();
  ASSERT_NE(r.find("ins_error_model"), nullptr) << "the ins plugin is not built in " SLVNAV_BINARY_DIR "/plugins";
  // vicon2gt's biases at the first IMU sample, written into the YAML as bias: given (%.17g: the same doubles),
  // must start the INS exactly where bias: reference does.
  const RunPlan base = build_plan(euroc_config(), r);
  const ScenarioData data = run_scenario(base, r);
  const Stream& imu = data.stream(base.methods[0].imu);
  ASSERT_FALSE(imu.imu().empty());
  PoseSample ref;
  ASSERT_TRUE(interpolate_pose(data.stream(base.reference).poses(), imu.imu().front().t, ref));
  ASSERT_TRUE(ref.has(PoseSample::kHasBias));
  ASSERT_GT(ref.bias_gyro.norm(), 0.0);
  const std::string given = "  ins_given:\n    inherits: ins_only\n    initial_state: {bias: given, gyro_bias_rad_s: " +
                            vec_text(ref.bias_gyro) + ", accel_bias_m_s2: " + vec_text(ref.bias_accel) + "}\n";
  const RunPlan plan = euroc_plan_with(r, given, "slvnav-given");
  ASSERT_EQ(plan.methods.size(), 2u);
  ASSERT_TRUE(plan.methods[1].initial.bias_given);
  const ComparisonResult res = run_comparison(plan, r, {}, 1);
  const auto& a = res.methods[0].trajectory;
  const auto& b = res.methods[1].trajectory;
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 1000u);
  for (std::size_t i = 0; i < a.size(); i += 97) ASSERT_EQ(a[i].p_w, b[i].p_w) << "sample " << i;
  EXPECT_EQ(a.back().p_w, b.back().p_w);

  // The shipped imu0_sensor.yaml (EuRoC's, with OpenCV's %YAML:1.0 line): densities times 8 into gyro_arw and
  // accel_white, random walks into the Markov sigmas through the propagator's taus (300 s by default):
  // sigma = rw sqrt(tau / 2).
  const std::string file = std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/V1_01_easy/imu0_sensor.yaml";
  const RunPlan noisy = euroc_plan_with(r, "  ins_file:\n    inherits: ins_only\n    initial_state: {bias: reference, "
                                           "imu_noise: file, imu_noise_file: " + file + ", imu_noise_inflation: 8}\n",
                                        "slvnav-noise-file");
  const Params& p = noisy.methods[1].propagator_params;
  EXPECT_NEAR(p.real("gyro_arw"), 8 * 1.6968e-04, 1e-15);
  EXPECT_NEAR(p.real("accel_white"), 8 * 2.0e-3, 1e-15);
  EXPECT_NEAR(p.real("gyro_markov_sigma"), 1.9393e-05 * std::sqrt(150.0), 1e-15);
  EXPECT_NEAR(p.real("accel_markov_sigma"), 3.0e-3 * std::sqrt(150.0), 1e-15);
  ASSERT_TRUE(noisy.methods[1].initial.imu_noise_file.has_value());
  EXPECT_EQ(noisy.methods[1].initial.imu_noise_file->inflation, 8.0);
  // ins_only keeps its own (default) densities.
  EXPECT_NE(noisy.methods[0].propagator_params.real("gyro_arw"), p.real("gyro_arw"));
  // summary.json records what was given, for the methods that were given something only.
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-given-%%%%%%%%");
  write_outputs(out.string(), noisy, r, run_comparison(noisy, r, {}, 1), {});
  std::ifstream in((out / "summary.json").string());
  const nlohmann::json s = nlohmann::json::parse(in);
  fs::remove_all(out);
  EXPECT_FALSE(s["methods"]["ins_only"].contains("initial_state_given"));
  const nlohmann::json& nf = s["methods"]["ins_file"]["initial_state_given"]["imu_noise_file"];
  EXPECT_EQ(nf["path"], file);
  EXPECT_EQ(nf["inflation"], 8.0);
  EXPECT_EQ(nf["gyroscope_random_walk_rad_s2_sqrt_hz"], 1.9393e-05);

  // Two sources for one value are refused, naming the key the method sets itself.
  try {
    euroc_plan_with(r, "  ins_file:\n    inherits: ins_only\n    propagator: {params: {gyro_arw_deg_sqrt_h: 1}}\n"
                       "    initial_state: {bias: reference, imu_noise: file, imu_noise_file: " + file + "}\n",
                    "slvnav-noise-twice");
    ADD_FAILURE() << "a gyro_arw set twice was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("propagator gyro_arw_deg_sqrt_h is set here and by initial_state.imu_noise "
                                         "'file'"),
              std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace slvnav::engine
