// The time-offset estimator (engine/src/time_offset.cpp) on synthetic signals with a known offset: exact
// recovery without noise, calibrated uncertainty with noise (Monte Carlo), a rotated body frame, and refusals.
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/time_offset.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace slvnav::engine {
namespace {

/// A smooth 3-axis body rate: a few sinusoids per axis, about 0.3-0.6 rad/s RMS (a MAV flying gently).
Vec3 body_rate(double t) {
  return Vec3(0.4 * std::sin(2.0 * kPi * 0.31 * t + 0.3) + 0.25 * std::sin(2.0 * kPi * 1.13 * t + 1.0),
              0.35 * std::sin(2.0 * kPi * 0.47 * t + 2.0) + 0.2 * std::sin(2.0 * kPi * 0.83 * t),
              0.5 * std::sin(2.0 * kPi * 0.19 * t + 0.7) + 0.3 * std::sin(2.0 * kPi * 1.41 * t + 2.5));
}

struct Streams {
  std::vector<PoseSample> poses;
  std::vector<ImuSample> imu;
};

struct Synthetic {
  double duration_s = 60.0;
  double pose_rate_hz = 20.0;
  double imu_rate_hz = 200.0;
  double offset_s = 0.0;        ///< pose timestamps = true time + offset
  Vec3 bias = Vec3(0.077, -0.021, 0.003);
  double gyro_noise = 0.0;      ///< rad/s per sample, AR(1) over samples with coefficient gyro_rho
  double gyro_rho = 0.0;
  double attitude_noise = 0.0;  ///< rad per axis per pose, AR(1) over poses with coefficient attitude_rho
  double attitude_rho = 0.0;
  Mat3 C_pose_imu = Mat3::Identity();  ///< the pose's body frame relative to the IMU's: C_bw(pose) = C_bw C^T
  unsigned seed = 1;
};

/// Integrates the attitude on a 1 ms grid (midpoint exponential: its error is far below the pose spacing's),
/// samples the IMU and the poses on their own clocks.
Streams make_streams(const Synthetic& s) {
  Streams out;
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double h = 1e-3;
  const int steps = static_cast<int>(std::lround(s.duration_s / h));
  const int pose_every = static_cast<int>(std::lround(1.0 / (s.pose_rate_hz * h)));
  const int imu_every = static_cast<int>(std::lround(1.0 / (s.imu_rate_hz * h)));
  const Timestamp t0 = 1'403'715'273'262'142'976LL;
  Mat3 C = Mat3::Identity();
  Vec3 ar = Vec3::Zero();
  Vec3 gyro_error = Vec3::Zero();
  for (int k = 0; k <= steps; ++k) {
    const double t = k * h;
    if (k % imu_every == 0) {
      ImuSample x;
      x.t = t0 + from_seconds(t);
      const Vec3 w(normal(rng), normal(rng), normal(rng));
      gyro_error = s.gyro_rho * gyro_error + std::sqrt(1.0 - s.gyro_rho * s.gyro_rho) * s.gyro_noise * w;
      x.gyro = body_rate(t) + s.bias + gyro_error;
      out.imu.push_back(x);
    }
    if (k % pose_every == 0) {
      const Vec3 w(normal(rng), normal(rng), normal(rng));
      ar = s.attitude_rho * ar + std::sqrt(1.0 - s.attitude_rho * s.attitude_rho) * s.attitude_noise * w;
      PoseSample p;
      p.t = t0 + from_seconds(t + s.offset_s);
      p.C_bw = C * so3_exp(ar) * s.C_pose_imu.transpose();
      out.poses.push_back(p);
    }
    C = C * so3_exp(body_rate(t + 0.5 * h) * h);
  }
  return out;
}

TimeOffsetOptions options(double range = 0.5) {
  TimeOffsetOptions o;
  o.range_s = range;
  o.segments = 0;
  return o;
}

TEST(TimeOffset, RecoversAKnownOffsetWithoutNoise) {
  for (const double d : {0.0, 0.037, -0.080, 0.0012, 0.2}) {
    Synthetic s;
    s.offset_s = d;
    const Streams x = make_streams(s);
    const TimeOffsetResult r = estimate_time_offset(x.poses, x.imu, options());
    // The method's own error (first-order rotation increments, a linearly interpolated gyro) is what is left:
    // measured 0.005-0.015 us.
    EXPECT_NEAR(r.all.offset_s, d, 1e-6) << d;
    EXPECT_FALSE(r.all.at_edge);
    EXPECT_EQ(r.all.outliers, 0u);
    EXPECT_LT((r.all.gyro_bias_rad_s - s.bias).norm(), 1e-3) << d;
    EXPECT_LT(r.all.rotation_deg, 0.01) << d;
    EXPECT_NEAR(r.interval_s, 0.05, 1e-12);
  }
}

TEST(TimeOffset, RotatedBodyFrameIsFittedAndReported) {
  Synthetic s;
  s.offset_s = -0.031;
  s.C_pose_imu = so3_exp(Vec3(0.1, -0.05, 0.15));
  const Streams x = make_streams(s);
  const TimeOffsetResult r = estimate_time_offset(x.poses, x.imu, options());
  EXPECT_NEAR(r.all.offset_s, -0.031, 20e-6);
  EXPECT_NEAR(r.all.rotation_deg, Vec3(0.1, -0.05, 0.15).norm() * kRadToDeg, 0.01);
  // With the frames assumed equal the same data fit much worse (and d suffers).
  TimeOffsetOptions fixed = options();
  fixed.fit_rotation = false;
  const TimeOffsetResult f = estimate_time_offset(x.poses, x.imu, fixed);
  EXPECT_GT(f.all.residual_rms_rad_s, 20.0 * r.all.residual_rms_rad_s);
}

TEST(TimeOffset, UncertaintyIsCalibratedWithWhiteAndCorrelatedNoise) {
  // Monte Carlo: the z-scores (d_hat - d) / sigma must have an RMS near 1. Gyro noise of 2 deg/s per 200 Hz
  // sample and motion-capture attitude noise of 0.1 deg per pose; the gyro error first white, then correlated
  // over 0.5 s (rho 0.99 per sample: vibration wander), then over 2.5 s (rho 0.998: close to a drifting bias).
  // White attitude noise makes neighbouring interval rates anti-correlated (each pose ends one interval and
  // starts the next): the white-residual sigma is then too large, the Newey-West one right. With the slowest
  // gyro error both are conservative (measured: RMS z 0.62): the score's autocorrelation oscillates with the
  // motion and the Bartlett window does not see its negative lags. Never overconfident is the requirement.
  struct Case {
    double rho;
    double min_rms_z;
  };
  // 40 runs: the RMS of 40 standard normals lies in [0.72, 1.29] with 99 % probability.
  for (const Case c : {Case{0.0, 0.72}, Case{0.99, 0.72}, Case{0.998, 0.0}}) {
    const int runs = 40;
    double sum_z2 = 0.0, sum_z2_white = 0.0;
    for (int k = 0; k < runs; ++k) {
      Synthetic s;
      s.duration_s = 40.0;
      s.offset_s = 0.037;
      s.gyro_noise = 2.0 * kDegToRad;
      s.gyro_rho = c.rho;
      s.attitude_noise = 0.1 * kDegToRad;
      s.seed = 1000 + static_cast<unsigned>(k);
      const Streams x = make_streams(s);
      const TimeOffsetResult r = estimate_time_offset(x.poses, x.imu, options(0.2));
      const double error = r.all.offset_s - s.offset_s;
      sum_z2 += std::pow(error / r.all.sigma_s, 2);
      sum_z2_white += std::pow(error / r.all.sigma_white_s, 2);
      ASSERT_LT(std::abs(error), 3e-3) << "rho " << c.rho << " run " << k;
    }
    const double rms_z = std::sqrt(sum_z2 / runs);
    EXPECT_GT(rms_z, c.min_rms_z) << "rho " << c.rho;
    EXPECT_LT(rms_z, 1.29) << "rho " << c.rho;
    if (c.rho == 0.0) {
      EXPECT_LT(std::sqrt(sum_z2_white / runs), 0.9) << "white attitude noise: the white sigma is too large";
    }
  }
}

TEST(TimeOffset, SegmentsAgreeOnAConstantOffset) {
  Synthetic s;
  s.duration_s = 80.0;
  s.offset_s = 0.012;
  s.gyro_noise = 2.0 * kDegToRad;
  s.attitude_noise = 0.05 * kDegToRad;
  const Streams x = make_streams(s);
  TimeOffsetOptions o = options();
  o.segments = 4;
  const TimeOffsetResult r = estimate_time_offset(x.poses, x.imu, o);
  ASSERT_EQ(r.segments.size(), 4u);
  for (const TimeOffsetEstimate& e : r.segments) EXPECT_NEAR(e.offset_s, 0.012, 5.0 * e.sigma_s);
  EXPECT_LT(r.segments_chi2, 16.3);  // chi-square 99.9 % on 3 dof
}

TEST(TimeOffset, GlitchesAreDroppedAsOutliers) {
  Synthetic s;
  s.offset_s = 0.02;
  s.gyro_noise = 1.0 * kDegToRad;
  Streams x = make_streams(s);
  for (std::size_t k = 100; k < x.poses.size(); k += 150) x.poses[k].C_bw = x.poses[k].C_bw * rot_z(0.2);
  const TimeOffsetResult r = estimate_time_offset(x.poses, x.imu, options());
  EXPECT_GE(r.all.outliers, 7u);  // each glitch spoils the two intervals that share its pose
  EXPECT_NEAR(r.all.offset_s, 0.02, 0.5e-3);
}

TEST(TimeOffset, OptimumBeyondTheRangeIsFlagged) {
  Synthetic s;
  s.offset_s = 0.3;
  const Streams x = make_streams(s);
  const TimeOffsetResult r = estimate_time_offset(x.poses, x.imu, options(0.1));
  EXPECT_TRUE(r.all.at_edge);
}

TEST(TimeOffset, StreamsThatDoNotOverlapAreRefusedNamingBoth) {
  Synthetic s;
  Streams x = make_streams(s);
  for (PoseSample& p : x.poses) p.t += from_seconds(120.0);
  try {
    estimate_time_offset(x.poses, x.imu, options(), "mocap.pose", "imu.imu");
    FAIL() << "no error";
  } catch (const RuntimeError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("only 0 pose intervals of 'mocap.pose' (span [120.000, 180.000] s after the first IMU sample) "
                     "lie inside 'imu.imu' (span [0, 60.000] s)"),
              std::string::npos)
        << m;
  }
}

TEST(TimeOffset, NoRotationIsRefused) {
  std::vector<PoseSample> poses;
  std::vector<ImuSample> imu;
  for (int k = 0; k <= 2000; ++k) {
    ImuSample x;
    x.t = k * 5'000'000LL;
    x.gyro = Vec3(0.01, 0.0, 0.0);  // a bias, and no motion
    imu.push_back(x);
    if (k % 10 == 0) {
      PoseSample p;
      p.t = x.t;
      poses.push_back(p);
    }
  }
  EXPECT_THROW(estimate_time_offset(poses, imu, options()), RuntimeError);
}

}  // namespace
}  // namespace slvnav::engine
