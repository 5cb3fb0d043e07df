// Forward model followed by the solver recovers the true pose in the segment frame, the body height and the
// relative motion, noise-free, for hundreds of random poses, both grid families and two sensor set-ups (sensor A
// with the default mounting; sensor B with a tilted mounting and a lever arm).
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav/random.hpp>
#include <slvnav_slv_geometry/solver.hpp>

#include <gtest/gtest.h>

namespace slvnav::cross_light {
namespace {

constexpr double kTol = 1e-9;

struct RandomPose {
  Mat3 C_bw;
  Vec3 p_w;
};

RandomPose random_pose(Xoshiro256& rng, double h_min, double h_max) {
  const double yaw = rng.uniform_symmetric(kPi);
  const double pitch = rng.uniform_symmetric(10.0 * kDegToRad);
  const double roll = rng.uniform_symmetric(10.0 * kDegToRad);
  const double h = h_min + (h_max - h_min) * rng.uniform01();
  return {dcm_from_euler(roll, pitch, yaw), Vec3(rng.uniform_symmetric(5.0), rng.uniform_symmetric(5.0), h)};
}

// The true segment frame of a grid line: X_o along the pattern direction, Z_o down, Y_o = Z_o x X_o.
Mat3 true_C_ow(const Vec2& dir_w) {
  const Vec3 x(dir_w.x(), dir_w.y(), 0.0), z(0, 0, -1);
  Mat3 C;
  C.col(0) = x;
  C.col(1) = z.cross(x);
  C.col(2) = z;
  return C;
}

struct SensorCase {
  const char* name;
  SensorSettings settings;
};

std::vector<SensorCase> sensor_cases() {
  SensorSettings mounted = sensor_b_settings();
  mounted.C_cb = mounted.C_cb * rot_x(4.0 * kDegToRad) * rot_y(-3.0 * kDegToRad);  // camera not quite level
  mounted.lever_arm_b = Vec3(0.05, -0.03, -0.08);
  return {{"sensor_a", sensor_a_settings()}, {"sensor_b_mounted", mounted}};
}

TEST(RoundTrip, AbsolutePoseNoiseFree) {
  for (const SensorCase& setup : sensor_cases()) {
    SensorConfig sensor;
    ASSERT_TRUE(build_sensor(setup.settings, sensor).is_ok()) << setup.name;
    const ForwardModel model(sensor, FloorPattern::grid(1.0));
    Xoshiro256 rng(17);
    int valid = 0, per_family[2] = {0, 0}, negative_sign = 0;
    for (int i = 0; i < 600; ++i) {
      const RandomPose rp = random_pose(rng, 1.0, 10.0);
      const CameraPose cam = camera_pose_from_body(sensor, rp.C_bw, rp.p_w);
      FrameFeatures f;
      if (model.render(cam, nullptr, f) != FrameReason::kOk) continue;
      ++valid;
      ++per_family[f.segment.family];
      negative_sign += f.x_sign < 0;
      SegmentPose s;
      ASSERT_EQ(solve_frame(sensor, f.p0, f.p1, f.p2, f.o, f.x_sign, s), SolveReason::kOk) << setup.name << " " << i;
      const Mat3 C_wc = cam.C_cw.transpose();
      const Mat3 R_true = C_wc * true_C_ow(f.dir_w);
      EXPECT_LT((s.R_oc - R_true).cwiseAbs().maxCoeff(), kTol) << setup.name << " pose " << i;
      EXPECT_LT((s.T_oc - C_wc * (f.node_w - cam.p_w)).cwiseAbs().maxCoeff(), kTol * rp.p_w.z());
      EXPECT_NEAR(s.CO, cam.p_w.z(), kTol * rp.p_w.z());
      EXPECT_NEAR(s.height, rp.p_w.z(), kTol * rp.p_w.z());
      EXPECT_LT((s.P1_c - f.P1_c).norm(), kTol * rp.p_w.z());
      EXPECT_LT((s.P0_c - f.P0_c).norm(), kTol * rp.p_w.z());
    }
    EXPECT_GT(valid, 200) << setup.name;
    EXPECT_GT(per_family[0], 60) << setup.name;
    EXPECT_GT(per_family[1], 60) << setup.name;
    EXPECT_GT(negative_sign, 30) << setup.name << ": both X_o signs must occur";
  }
}

TEST(RoundTrip, RelativeMotionNoiseFree) {
  for (const SensorCase& setup : sensor_cases()) {
    SensorConfig sensor;
    ASSERT_TRUE(build_sensor(setup.settings, sensor).is_ok());
    const ForwardModel model(sensor, FloorPattern::grid(1.0));
    Xoshiro256 rng(99);
    int checked = 0;
    for (int i = 0; i < 600; ++i) {
      const RandomPose a = random_pose(rng, 1.0, 10.0);
      const CameraPose cam_a = camera_pose_from_body(sensor, a.C_bw, a.p_w);
      FrameFeatures fa;
      if (model.render(cam_a, nullptr, fa) != FrameReason::kOk) continue;
      // Frame k: a small motion of the body (up to 3 deg, 10 cm), same segment and node.
      const Vec3 dphi(rng.uniform_symmetric(0.05), rng.uniform_symmetric(0.05), rng.uniform_symmetric(0.05));
      const Vec3 dp(rng.uniform_symmetric(0.1), rng.uniform_symmetric(0.1), rng.uniform_symmetric(0.1));
      const RandomPose b{so3_exp(dphi) * a.C_bw, a.p_w + dp};
      const CameraPose cam_b = camera_pose_from_body(sensor, b.C_bw, b.p_w);
      const FloorSegment line{fa.node_w.head<2>(), fa.dir_w, -1e9, 1e9};
      FrameFeatures fb;
      if (!model.features_on_line(cam_b, line, fa.node_w, fb)) continue;
      SegmentPose sa, sb;
      ASSERT_EQ(solve_frame(sensor, fa.p0, fa.p1, fa.p2, fa.o, fa.x_sign, sa), SolveReason::kOk);
      // The gates may refuse the moved frame; the solver returns a reason then, never a NaN.
      if (solve_frame(sensor, fb.p0, fb.p1, fb.p2, fb.o, fb.x_sign, sb) != SolveReason::kOk) continue;
      const RelativeMotion m = relative_motion(sensor, sa, sb);
      EXPECT_LT((m.R_rel_b - b.C_bw.transpose() * a.C_bw).cwiseAbs().maxCoeff(), kTol) << setup.name << " " << i;
      EXPECT_LT((m.d_b - a.C_bw.transpose() * (b.p_w - a.p_w)).cwiseAbs().maxCoeff(), kTol * a.p_w.z())
          << setup.name << " " << i;
      // The camera-frame relation of §2.7: d^c = C_wc(k-1) (p_cam(k) - p_cam(k-1)).
      EXPECT_LT((m.d_c - cam_a.C_cw.transpose() * (cam_b.p_w - cam_a.p_w)).cwiseAbs().maxCoeff(), kTol * a.p_w.z());
      ++checked;
    }
    EXPECT_GT(checked, 150) << setup.name;
  }
}

TEST(RoundTrip, SolverStreamFormsRelativeOnlyForTheSameTrack) {
  SensorConfig sensor;
  ASSERT_TRUE(build_sensor(sensor_a_settings(), sensor).is_ok());
  const ForwardModel model(sensor, FloorPattern::grid(1.0));
  CrossLightSolver solver(sensor);
  const Mat3 C_bw = dcm_from_euler(0.02, -0.01, 0.3);
  FrameFeatures f;
  ASSERT_EQ(model.render(camera_pose_from_body(sensor, C_bw, Vec3(0.3, 0.4, 2.0)), nullptr, f), FrameReason::kOk);
  CrossLightObservation obs;
  obs.t = 100;
  obs.p0_px = f.p0;
  obs.p1_px = f.p1;
  obs.p2_px = f.p2;
  obs.origin_px = f.o;
  obs.track = 7;
  SlvMeasurement m;
  ASSERT_EQ(solver.process(obs, m), SolveReason::kOk);
  EXPECT_FALSE(m.has_relative);  // first frame
  EXPECT_EQ(m.track, 7u);
  obs.t = 200;
  ASSERT_EQ(solver.process(obs, m), SolveReason::kOk);
  ASSERT_TRUE(m.has_relative);
  EXPECT_EQ(m.track, 7u);
  EXPECT_EQ(m.t_prev, 100);
  EXPECT_LT((m.R_rel_b - Mat3::Identity()).norm(), 1e-12);
  EXPECT_LT(m.d_b.norm(), 1e-12);
  EXPECT_NEAR(m.height_prev, 2.0, 1e-9);
  obs.t = 300;
  obs.track = 8;  // a new track: the same pixels, but the source could not tell it is the same node
  ASSERT_EQ(solver.process(obs, m), SolveReason::kOk);
  EXPECT_FALSE(m.has_relative);
  EXPECT_EQ(m.track, 8u);
  // A dropped frame (cross centre on the segment line) does not become k-1.
  CrossLightObservation bad = obs;
  bad.t = 400;
  bad.p0_px = 0.5 * (obs.p1_px + obs.p2_px);
  EXPECT_EQ(solver.process(bad, m), SolveReason::kSmallHeight);
  obs.t = 500;
  ASSERT_EQ(solver.process(obs, m), SolveReason::kOk);
  ASSERT_TRUE(m.has_relative);
  EXPECT_EQ(m.t_prev, 300);
  // Without a track (0) the solver forms no relative motion, not even between two such frames.
  obs.track = 0;
  obs.t = 600;
  ASSERT_EQ(solver.process(obs, m), SolveReason::kOk);
  EXPECT_FALSE(m.has_relative);
  obs.t = 700;
  ASSERT_EQ(solver.process(obs, m), SolveReason::kOk);
  EXPECT_FALSE(m.has_relative);
  EXPECT_EQ(m.track, 0u);
}

TEST(RoundTrip, XoStaysContinuousAlongATrackWhenP2ToP1Reverses) {
  // The solver knows no pattern direction: it builds X_o from P2 to P1 and keeps it within 90 deg of the previous
  // frame's. Frame pairs on one floor line and node where the camera turned 40-80 deg about the vertical so that
  // P2 -> P1 runs the other way along the line (the truth's x_sign flips): X_o stays the same floor direction and
  // the relative rotation is the true one, not 180 deg off. Without the continuity X_o would reverse.
  SensorConfig sensor;
  ASSERT_TRUE(build_sensor(sensor_a_settings(), sensor).is_ok());
  const ForwardModel model(sensor, FloorPattern::grid(1.0));
  Xoshiro256 rng(31);
  int checked = 0;
  for (int i = 0; i < 4000 && checked < 40; ++i) {
    const RandomPose a = random_pose(rng, 1.5, 6.0);
    const CameraPose cam_a = camera_pose_from_body(sensor, a.C_bw, a.p_w);
    FrameFeatures fa;
    if (model.render(cam_a, nullptr, fa) != FrameReason::kOk) continue;
    const double turn = (rng.uniform01() < 0.5 ? -1.0 : 1.0) * (40.0 + 40.0 * rng.uniform01()) * kDegToRad;
    const RandomPose b{rot_z(turn) * a.C_bw, a.p_w + Vec3(rng.uniform_symmetric(0.05), rng.uniform_symmetric(0.05), 0.0)};
    const CameraPose cam_b = camera_pose_from_body(sensor, b.C_bw, b.p_w);
    const FloorSegment line{fa.node_w.head<2>(), fa.dir_w, -1e9, 1e9};
    FrameFeatures fb;
    if (!model.features_on_line(cam_b, line, fa.node_w, fb) || fb.x_sign != -fa.x_sign) continue;
    SegmentPose raw_b;
    if (solve_frame(sensor, fb.p0, fb.p1, fb.p2, fb.o, 0, raw_b) != SolveReason::kOk) continue;
    CrossLightSolver solver(sensor);
    CrossLightObservation oa;
    oa.t = 0;
    oa.p0_px = fa.p0;
    oa.p1_px = fa.p1;
    oa.p2_px = fa.p2;
    oa.origin_px = fa.o;
    oa.track = 3;
    CrossLightObservation ob = oa;
    ob.t = 100'000'000;
    ob.p0_px = fb.p0;
    ob.p1_px = fb.p1;
    ob.p2_px = fb.p2;
    ob.origin_px = fb.o;
    SlvMeasurement ma, mb;
    ASSERT_EQ(solver.process(oa, ma), SolveReason::kOk);
    ASSERT_EQ(solver.process(ob, mb), SolveReason::kOk);
    ASSERT_TRUE(mb.has_relative);
    const Vec3 x_a = cam_a.C_cw * ma.R_oc.col(0), x_b = cam_b.C_cw * mb.R_oc.col(0);
    EXPECT_LT((x_b - x_a).norm(), 1e-9) << i << ": X_o must stay the same floor direction";
    EXPECT_LT((cam_b.C_cw * raw_b.R_oc.col(0) + x_a).norm(), 1e-9) << i << ": P2 -> P1 alone reverses it";
    EXPECT_LT((mb.R_rel_b - b.C_bw.transpose() * a.C_bw).cwiseAbs().maxCoeff(), kTol) << i;
    EXPECT_LT((mb.d_b - a.C_bw.transpose() * (b.p_w - a.p_w)).cwiseAbs().maxCoeff(), kTol * a.p_w.z()) << i;
    ++checked;
  }
  EXPECT_GE(checked, 40);
}

}  // namespace
}  // namespace slvnav::cross_light
