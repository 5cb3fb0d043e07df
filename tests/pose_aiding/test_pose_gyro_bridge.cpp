// pose_gyro_bridge: a 20 Hz pose stream of a body turning with a varying rate, and its 200 Hz gyro with a bias the
// poses carry: the bridged attitude at 30 Hz against the truth, beside the geodesic interpolation it replaces.
#include <slvnav_pose_aiding/pose_gyro_bridge.hpp>

#include "support.hpp"

#include <slvnav/nav_math.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace slvnav::pose_aiding {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;

// Body rate (body axes) of the test motion: up to ~60 deg/s, changing within a pose interval.
Vec3 rate(double t) { return Vec3(0.6 * std::sin(3.1 * t), 0.4 * std::cos(2.3 * t), 1.0 * std::sin(1.7 * t)); }

struct Truth {  // the attitude integrated finely (1 kHz, RK-like midpoint), sampled on demand
  std::vector<Mat3> C;
  double dt = 1e-4;
  explicit Truth(double duration) {
    C.push_back(dcm_from_euler(0.1, -0.2, 0.5));
    for (int i = 0; i * dt < duration; ++i) C.push_back(C.back() * so3_exp(rate((i + 0.5) * dt) * dt));
  }
  Mat3 at(double t) const {  // exactly at t: the last fine step, then the remainder
    const auto i = static_cast<std::size_t>(std::floor(t / dt + 1e-9));
    const double r = t - static_cast<double>(i) * dt;
    return C[i] * so3_exp(rate(static_cast<double>(i) * dt + 0.5 * r) * r);
  }
};

TEST(PoseGyroBridge, TheGyroBridgesWhereInterpolationErrs) {
  const double duration = 10.0;
  const Truth truth(duration + 0.1);
  const Vec3 bias(0.01, -0.02, 0.015);  // rad/s: 0.6-1.1 deg/s, carried by the poses (vicon2gt-like)
  PoseGyroBridge bridge;
  ASSERT_TRUE(bridge.configure(params_from_yaml(kPoseGyroBridgeParams, "rate_hz: 30")).is_ok());
  RecordingReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(bridge.start(ctx).is_ok());
  RecordingEmitter out;
  // Merged in time order, imu first at ties, as the engine delivers them: IMU every 5 ms, poses every 50 ms.
  for (int k = 0; k <= static_cast<int>(duration * 200); ++k) {
    const double t = k * 0.005;
    ImuSample m;
    m.t = from_seconds(t);
    m.gyro = rate(t) + bias;
    ASSERT_TRUE(bridge.consume(0, Sample{m}, out).is_ok());
    if (k % 10 == 0) {
      PoseSample s;
      s.t = m.t;
      s.C_bw = truth.at(t);
      s.p_w = Vec3(t, 2 * t, 1.0);
      s.flags = PoseSample::kHasBias;
      s.bias_gyro = bias;
      ASSERT_TRUE(bridge.consume(1, Sample{s}, out).is_ok());
    }
  }
  ASSERT_TRUE(bridge.finish(out).is_ok());
  bridge.stop();
  const std::vector<PoseSample> poses = out.of<PoseSample>(0);
  ASSERT_EQ(poses.size(), 301u);  // 0, 1/30, ..., 10 s
  double bridged2 = 0.0, interp2 = 0.0, interp_max = 0.0;
  for (const PoseSample& q : poses) {
    const double t = to_seconds(q.t);
    EXPECT_EQ(q.t % 33333333, 0) << q.t;  // on the 30 Hz schedule (period llround(1e9 / 30) ns)
    const double e = so3_log(q.C_bw * truth.at(t).transpose()).norm();
    const double a = std::floor(t / 0.05 + 1e-9) * 0.05, b = a + 0.05;
    const Mat3 geo = interpolate_rotation(truth.at(a), truth.at(std::min(b, duration)), (t - a) / 0.05);
    const double ei = so3_log(geo * truth.at(t).transpose()).norm();
    bridged2 += e * e;
    interp2 += ei * ei;
    interp_max = std::max(interp_max, ei);
    EXPECT_NEAR(q.p_w.x(), t, 1e-9);  // linear position (no velocities given) of a linear motion is exact
  }
  const double bridged = std::sqrt(bridged2 / poses.size()) * kRadToDeg;
  const double interp = std::sqrt(interp2 / poses.size()) * kRadToDeg;
  std::printf("attitude RMS error: gyro bridge %.2e deg, geodesic interpolation %.2e deg (max %.2e)\n", bridged, interp,
              interp_max * kRadToDeg);
  EXPECT_GT(interp, 1e-3);              // the motion makes interpolation err visibly
  EXPECT_LT(bridged, interp / 100.0);   // the bridge removes it (only its trapezoid and the rate's curvature remain)
  EXPECT_LT(bridged, 1e-4);             // measured 4e-7 deg; a bridge that kept the 1 deg/s bias errs 0.01 deg
  EXPECT_EQ(rep.counter("intervals_without_imu"), 0);
  EXPECT_EQ(rep.counter("poses_emitted"), 301);
}

TEST(PoseGyroBridge, WithoutIMUSamplesItSaysSo) {
  PoseGyroBridge bridge;
  ASSERT_TRUE(bridge.configure(params_from_yaml(kPoseGyroBridgeParams, "rate_hz: 40")).is_ok());
  RecordingReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(bridge.start(ctx).is_ok());
  RecordingEmitter out;
  for (int k = 0; k < 5; ++k) {
    PoseSample s;
    s.t = from_seconds(0.1 * k);
    s.C_bw = rot_z(0.1 * k);
    ASSERT_TRUE(bridge.consume(1, Sample{s}, out).is_ok());
  }
  ASSERT_TRUE(bridge.finish(out).is_ok());
  EXPECT_EQ(rep.counter("intervals_without_imu"), 4);
  ASSERT_FALSE(rep.warnings.empty());
  // A rate of 0 has no schedule: the declaration refuses it, naming the key and the bound.
  const std::string errors = param_errors(kPoseGyroBridgeParams, "rate_hz: 0");
  EXPECT_NE(errors.find("rate_hz = 0; violated constraint: 0.001 <= rate_hz <= 10000"), std::string::npos) << errors;
}

}  // namespace
}  // namespace slvnav::pose_aiding
