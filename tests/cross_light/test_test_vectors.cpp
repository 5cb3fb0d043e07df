// docs/math.md §8 test vectors TV-A, TV-B, TV-C through the forward model and the solver, and proof that the printed
// (wrong) formulas of eq 9 and eq 19 fail on them.
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav_slv_geometry/solver.hpp>

#include <gtest/gtest.h>

namespace slvnav::cross_light {
namespace {

constexpr double kTolExact = 1e-9;
constexpr double kTolNoisyRel = 1e-7;

SensorConfig make(const SensorSettings& s) {
  SensorConfig c;
  EXPECT_TRUE(build_sensor(s, c).is_ok());
  return c;
}

CameraPose pose_deg(const SensorConfig& sensor, double yaw, double pitch, double roll, const Vec3& p) {
  return camera_pose_from_body(sensor, dcm_from_euler(roll * kDegToRad, pitch * kDegToRad, yaw * kDegToRad), p);
}

void expect_vec(const Vec3& got, const Vec3& want, double tol, const char* what) {
  EXPECT_LT((got - want).cwiseAbs().maxCoeff(), tol) << what << ": got " << got.transpose() << " want "
                                                     << want.transpose();
}
void expect_px(const Vec2& got, const Vec2& want, double tol, const char* what) {
  EXPECT_LT((got - want).cwiseAbs().maxCoeff(), tol) << what << ": got " << got.transpose() << " want "
                                                     << want.transpose();
}
void expect_rel(double got, double want, const char* what) {
  EXPECT_LE(std::abs(got - want), kTolNoisyRel * std::max(1.0, std::abs(want))) << what;
}
void expect_vec_rel(const Vec3& got, const Vec3& want, const char* what) {
  EXPECT_LE((got - want).cwiseAbs().maxCoeff(), kTolNoisyRel * std::max(1.0, want.cwiseAbs().maxCoeff()))
      << what << ": got " << got.transpose() << " want " << want.transpose();
}

// θ, ψ, γ of R_O^C = Rz(ψ) Ry(-θ) Rx(γ) (§2.3), in rad. Compared in rad: the tolerances are in SI units (the
// printed pixels carry 9 decimals, which alone moves TV-B's angles by 5e-11 rad = 3e-9 deg).
Vec3 angles(const Mat3& R) {
  return Vec3(std::asin(R(2, 0)), std::atan2(R(1, 0), R(0, 0)), std::atan2(R(2, 1), R(2, 2)));
}
Vec3 deg(double a, double b, double c) { return Vec3(a, b, c) * kDegToRad; }

const Vec2 kOff0(0.31, -0.22), kOff1(-0.45, 0.12), kOff2(0.18, 0.40), kOffO(-0.07, -0.33);

// ---- TV-A -------------------------------------------------------------------------------------------------------

const Vec2 kA_p0(363.988146054, 240.0), kA_p1(581.856099467, 460.005663128), kA_p2(302.173884266, 301.727966004),
    kA_o(93.232899249, 183.484130157);

TEST(TestVectors, TvAForwardModelProducesThePixels) {
  const SensorConfig sensor = make(sensor_a_settings());
  EXPECT_NEAR(sensor.camera.fx, 554.256258422, 1e-9);
  const ForwardModel model(sensor, FloorPattern::grid(1.0));
  const CameraPose pose = pose_deg(sensor, 30, 4, -3, Vec3(0.37, 0.21, 2.5));
  const FloorSegment line{Vec2(0, 0), Vec2(0, 1), -1e9, 1e9};  // x_w = 0, positive direction +N
  FrameFeatures f;
  ASSERT_TRUE(model.features_on_line(pose, line, Vec3(0, 1, 0), f));
  expect_vec(f.P0_c, Vec3(0.2, 0, 2.520025544), kTolExact, "P0");
  expect_vec(f.P1_c, Vec3(1.251390056, 1.051390056, 2.648747812), kTolExact, "P1");
  expect_vec(f.P2_c, Vec3(-0.08120895, 0.28120895, 2.524979039), kTolExact, "P2");
  expect_vec(f.O_c, Vec3(-0.998217846, -0.248780135, 2.439809332), kTolExact, "O");
  expect_px(f.p0, kA_p0, kTolExact, "p0");
  expect_px(f.p1, kA_p1, kTolExact, "p1");
  expect_px(f.p2, kA_p2, kTolExact, "p2");
  expect_px(f.o, kA_o, kTolExact, "o");
  // P2 -> P1 runs towards -N here, so the identity sign is -1.
  EXPECT_EQ(f.x_sign, -1);
}

TEST(TestVectors, TvANoiseFreeInverse) {
  const SensorConfig sensor = make(sensor_a_settings());
  SegmentPose s;
  ASSERT_EQ(solve_frame(sensor, kA_p0, kA_p1, kA_p2, kA_o, 0, s), SolveReason::kOk);
  expect_vec(angles(s.R_oc), deg(4.597458242, 30.025942468, 1.963932482), kTolExact, "theta psi gamma");
  Mat3 R;
  R << 0.86301316, -0.502476428, -0.052208468, 0.498782025, 0.863915809, -0.069756474, 0.080154705, 0.034160109,
      0.996196923;
  EXPECT_LT((s.R_oc - R).cwiseAbs().maxCoeff(), kTolExact) << s.R_oc;
  EXPECT_NEAR(s.CO, 2.5, kTolExact);
  EXPECT_NEAR(s.lambda, 2.439809332, kTolExact);
  expect_vec(s.T_oc, Vec3(-0.998217846, -0.248780135, 2.439809332), kTolExact, "T");
  EXPECT_NEAR(s.height, 2.5, kTolExact);  // l^b = 0

  // With the identity sign (x_sign = -1), X_o follows +N and R equals the true C_wc C_ow of the segment frame.
  SegmentPose s2;
  ASSERT_EQ(solve_frame(sensor, kA_p0, kA_p1, kA_p2, kA_o, -1, s2), SolveReason::kOk);
  const CameraPose pose = pose_deg(sensor, 30, 4, -3, Vec3(0.37, 0.21, 2.5));
  Mat3 C_ow;  // X_o = +N, Z_o = down, Y_o = Z_o x X_o = +E
  C_ow << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  EXPECT_LT((s2.R_oc - pose.C_cw.transpose() * C_ow).cwiseAbs().maxCoeff(), kTolExact);
  expect_vec(s2.T_oc, s.T_oc, kTolExact, "T does not depend on the X_o sign");
}

TEST(TestVectors, TvANoisyInverse) {
  const SensorConfig sensor = make(sensor_a_settings());
  SegmentPose s;
  ASSERT_EQ(solve_frame(sensor, kA_p0 + kOff0, kA_p1 + kOff1, kA_p2 + kOff2, kA_o + kOffO, 0, s), SolveReason::kOk);
  expect_vec_rel(s.P0_c, Vec3(0.2, 0, 2.502328597), "P0");
  expect_vec_rel(s.P1_c, Vec3(1.266489033, 1.066489033, 2.685321705), "P1");
  expect_vec_rel(s.P2_c, Vec3(-0.079340745, 0.279340745, 2.492055771), "P2");
  const Vec3 a = angles(s.R_oc) * kRadToDeg;
  expect_rel(a(0), 7.066237285, "theta");
  expect_rel(a(1), 30.322491315, "psi");
  expect_rel(a(2), 0.317653626, "gamma");
  expect_rel(s.CO, 2.462606835, "CO");
  expect_rel(s.lambda, 2.364338960, "lambda");
  expect_vec_rel(s.T_oc, Vec3(-0.967638681, -0.242492354, 2.364338960), "T");
  SegmentPose exact;
  ASSERT_EQ(solve_frame(sensor, kA_p0, kA_p1, kA_p2, kA_o, 0, exact), SolveReason::kOk);
  const double rot_err = so3_log(s.R_oc * exact.R_oc.transpose()).norm() * kRadToDeg;
  EXPECT_NEAR(rot_err, 2.965, 5e-4);
}

// ---- TV-B -------------------------------------------------------------------------------------------------------

const Vec2 kB_p0(318.401855429, 240.0), kB_p1(33.602424035, 76.99913791), kB_p2(381.462929367, 130.40670194),
    kB_o(320.325469266, 121.020172671);

TEST(TestVectors, SensorBMatchesThePrintedPlanes) {
  const SensorSettings b = sensor_b_settings();
  const Vec4 s1(0.499314767, -0.866025404, 0.026167978, -0.099862953);
  const Vec4 s2(0.864838546, 0.5, 0.045324268, -0.172967709);
  EXPECT_LT((b.plane_1 - s1).cwiseAbs().maxCoeff(), 5e-10);
  EXPECT_LT((b.plane_2 - s2).cwiseAbs().maxCoeff(), 5e-10);
}

TEST(TestVectors, TvBForwardModelProducesThePixels) {
  const SensorConfig sensor = make(sensor_b_settings());
  const ForwardModel model(sensor, FloorPattern::grid(1.0));
  const CameraPose pose = pose_deg(sensor, 100, -6, 5, Vec3(-0.42, 0.77, 4.0));
  const FloorSegment line{Vec2(0, 2), Vec2(1, 0), -1e9, 1e9};  // y_w = 2, positive direction +E
  FrameFeatures f;
  ASSERT_TRUE(model.features_on_line(pose, line, Vec3(-1, 2, 0), f));
  expect_px(f.p0, kB_p0, kTolExact, "p0");
  expect_px(f.p1, kB_p1, kTolExact, "p1");
  expect_px(f.p2, kB_p2, kTolExact, "p2");
  expect_px(f.o, kB_o, kTolExact, "o");
}

TEST(TestVectors, TvBNoiseFreeAndNoisyInverse) {
  const SensorConfig sensor = make(sensor_b_settings());
  SegmentPose s;
  ASSERT_EQ(solve_frame(sensor, kB_p0, kB_p1, kB_p2, kB_o, 0, s), SolveReason::kOk);
  expect_vec(angles(s.R_oc), deg(5.964587107, -170.000654324, 5.042237387), kTolExact, "theta psi gamma");
  EXPECT_NEAR(s.CO, 4.0, kTolExact);
  EXPECT_NEAR(s.lambda, 4.130739308, kTolExact);
  expect_vec(s.T_oc, Vec3(0.002425645, -0.886728191, 4.130739308), kTolExact, "T");

  SegmentPose n;
  ASSERT_EQ(solve_frame(sensor, kB_p0 + kOff0, kB_p1 + kOff1, kB_p2 + kOff2, kB_o + kOffO, 0, n), SolveReason::kOk);
  const Vec3 a = angles(n.R_oc) * kRadToDeg;
  expect_rel(a(0), 9.366209349, "theta");
  expect_rel(a(1), -169.241437697, "psi");
  expect_rel(a(2), 5.128468692, "gamma");
  expect_rel(n.CO, 3.922738144, "CO");
  expect_vec_rel(n.T_oc, Vec3(0.001888595, -0.882016018, 4.097423567), "T");
}

// Eq 9 as printed and as corrected (§2.3), written out here only to show that the test vectors tell them apart.
struct Eq9 {
  double theta, psi_atan2, psi_printed, gamma_printed, gamma_corrected;
};
Eq9 eq9(const SegmentPose& s) {
  const Vec3 d = s.P1_c - s.P0_c;
  const Vec3 p12 = s.P1_c - s.P2_c;
  const double b = p12.norm();
  Eq9 e;
  e.theta = std::asin(std::clamp(p12.z() / b, -1.0, 1.0));
  e.psi_atan2 = std::atan2(p12.y(), p12.x());
  e.psi_printed = std::atan(p12.y() / p12.x());
  const double ct = std::cos(e.theta), st = std::sin(e.theta);
  const double cp = std::cos(e.psi_atan2), sp = std::sin(e.psi_atan2);
  const double den = cp * d.y() - sp * d.x();
  e.gamma_printed = std::atan((d.z() * ct - d.y() * st * cp - d.x() * st * sp) / den);
  e.gamma_corrected = std::atan((d.z() * ct - d.x() * st * cp - d.y() * st * sp) / den);
  return e;
}

TEST(TestVectors, PrintedEq9FailsOnTvB) {
  const SensorConfig sensor = make(sensor_b_settings());
  SegmentPose s;
  ASSERT_EQ(solve_frame(sensor, kB_p0, kB_p1, kB_p2, kB_o, 0, s), SolveReason::kOk);
  const Eq9 e = eq9(s);
  EXPECT_NEAR(e.gamma_corrected, 5.042237387 * kDegToRad, kTolExact);  // agrees with the direct construction
  EXPECT_NEAR(e.gamma_printed * kRadToDeg, 10.246851, 5e-7);           // the printed numerator (6 decimals)
  EXPECT_GT(std::abs(e.gamma_printed - e.gamma_corrected) * kRadToDeg, 5.0);
  EXPECT_NEAR(e.psi_atan2, -170.000654324 * kDegToRad, kTolExact);
  EXPECT_NEAR(e.psi_printed * kRadToDeg, 10.0, 0.01);  // arctan folds psi by 180 deg
  EXPECT_NEAR(e.theta, 5.964587107 * kDegToRad, kTolExact);

  // On TV-A (the 45 deg layout) the printed numerator coincides: a test built on sensor A alone cannot tell.
  const SensorConfig a = make(sensor_a_settings());
  SegmentPose sa;
  ASSERT_EQ(solve_frame(a, kA_p0, kA_p1, kA_p2, kA_o, 0, sa), SolveReason::kOk);
  const Eq9 ea = eq9(sa);
  EXPECT_NEAR(ea.gamma_printed, 1.963932482 * kDegToRad, kTolExact);
}

// ---- TV-C -------------------------------------------------------------------------------------------------------

TEST(TestVectors, TvCRelativeMotion) {
  const SensorConfig sensor = make(sensor_a_settings());
  const ForwardModel model(sensor, FloorPattern::grid(1.0));
  const Mat3 C_bw_prev = dcm_from_euler(-3 * kDegToRad, 4 * kDegToRad, 30 * kDegToRad);
  const Mat3 C_bw_cur = dcm_from_euler(-2.9 * kDegToRad, 3.8 * kDegToRad, 30.5 * kDegToRad);
  const Vec3 p_prev(0.37, 0.21, 2.5), p_cur(0.36, 0.18, 2.49);
  const Vec2 p0(364.184654441, 240), p1(589.975978421, 467.920118142), p2(302.406393933, 301.700312864),
      o(88.779122034, 178.22034331);

  // The forward model reproduces the k pixels from pose k.
  FrameFeatures f;
  ASSERT_TRUE(model.features_on_line(camera_pose_from_body(sensor, C_bw_cur, p_cur),
                                     FloorSegment{Vec2(0, 0), Vec2(0, 1), -1e9, 1e9}, Vec3(0, 1, 0), f));
  expect_px(f.p0, p0, kTolExact, "p0");
  expect_px(f.p1, p1, kTolExact, "p1");
  expect_px(f.p2, p2, kTolExact, "p2");
  expect_px(f.o, o, kTolExact, "o");

  SegmentPose prev, cur;
  ASSERT_EQ(solve_frame(sensor, kA_p0, kA_p1, kA_p2, kA_o, 0, prev), SolveReason::kOk);
  ASSERT_EQ(solve_frame(sensor, p0, p1, p2, o, 0, cur), SolveReason::kOk);
  const RelativeMotion m = relative_motion(sensor, prev, cur);
  Mat3 Rc, Rb;
  Rc << 0.999963082, -0.0085174, 0.001135004, 0.008512869, 0.999956007, 0.003938928, -0.001168503, -0.003929121,
      0.999991598;
  Rb << 0.999956007, 0.008512869, 0.003938928, -0.0085174, 0.999963082, 0.001135004, -0.003929121, -0.001168503,
      0.999991598;
  EXPECT_LT((m.R_rel_c - Rc).cwiseAbs().maxCoeff(), kTolExact);
  EXPECT_LT((m.R_rel_b - Rb).cwiseAbs().maxCoeff(), kTolExact);
  expect_vec(m.d_c, Vec3(0.020343546, 0.022905054, 0.012708211), kTolExact, "d_c");
  expect_vec(m.d_b, Vec3(-0.022905054, -0.020343546, -0.012708211), kTolExact, "d_b");
  // Against the truth: d^b = C_wb(k-1) (P_k - P_{k-1}) and R^b = C_wb(k) C_bw(k-1).
  expect_vec(m.d_b, C_bw_prev.transpose() * (p_cur - p_prev), kTolExact, "d_b vs truth");
  EXPECT_LT((m.R_rel_b - C_bw_cur.transpose() * C_bw_prev).cwiseAbs().maxCoeff(), kTolExact);

  // Eq 19 as printed, T_k - T_{k-1}: the value docs/math.md quotes, and nowhere near the displacement.
  const Vec3 printed = cur.T_oc - prev.T_oc;
  expect_vec(printed, Vec3(-0.015237122, -0.022003804, -0.010470927), kTolExact, "printed eq 19");
  EXPECT_GT((printed - m.d_c).norm(), 0.03);
  // And the identity sign does not change the relative motion (both frames flipped alike).
  SegmentPose prev_s, cur_s;
  ASSERT_EQ(solve_frame(sensor, kA_p0, kA_p1, kA_p2, kA_o, -1, prev_s), SolveReason::kOk);
  ASSERT_EQ(solve_frame(sensor, p0, p1, p2, o, -1, cur_s), SolveReason::kOk);
  const RelativeMotion ms = relative_motion(sensor, prev_s, cur_s);
  EXPECT_LT((ms.R_rel_b - m.R_rel_b).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((ms.d_b - m.d_b).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace slvnav::cross_light
