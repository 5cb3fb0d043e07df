// floor_pattern_pose: association on the grid (90 deg / one-cell ambiguities from the INS), the pixel rows against
// their first-order expansion and the pixel noise, a wrong cell association rejected by the filter gate and counted,
// a 20 deg heading error corrected by the first frames, the association hold, and a pattern of finite segments.
#include <slvnav_slv_models/floor_pattern_pose.hpp>
#include <slvnav_filters/error_state_filter.hpp>

#include "model_support.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

namespace slvnav::slv_models {
namespace {

using cross_light::test::defaults;
using test::FrameRenderer;
using test::with_error;

/// `hold`: association_hold (off by default here: these tests are about one frame's 8 rows).
FloorPatternPoseModel configured(bool trust_id = false, bool hold = false) {
  Params p = defaults(kFloorPatternPoseParams.items);
  p.set("trust_id", trust_id);
  p.set("association_hold", hold);
  FloorPatternPoseModel model;
  EXPECT_TRUE(model.configure(p).is_ok());
  EXPECT_TRUE(model.start(RunContext{}).is_ok());
  return model;
}

ErrorMatrix small_prior() {
  ErrorMatrix P0 = ErrorMatrix::Identity() * 1e-6;
  P0.block<3, 3>(err::kPos, err::kPos) = Mat3::Identity() * 0.03 * 0.03;
  P0.block<3, 3>(err::kAtt, err::kAtt) = Mat3::Identity() * std::pow(0.1 * kDegToRad, 2);
  return P0;
}

/// The error state [phi, dP] of `estimate` against `truth` (estimate = truth with it applied, as with_error).
Eigen::Matrix<double, 6, 1> error_of(const NavState& estimate, const NavState& truth) {
  Eigen::Matrix<double, 6, 1> e;
  e << so3_log(estimate.C_bw * truth.C_bw.transpose()), estimate.p_w - truth.p_w;
  return e;
}

/// H restricted to the [phi, dP] columns, for the model's dim rows.
Eigen::MatrixXd h_of(const Linearization& lin) {
  Eigen::MatrixXd H(lin.dim, 6);
  H << lin.H.block(0, err::kAtt, lin.dim, 3), lin.H.block(0, err::kPos, lin.dim, 3);
  return H;
}

NavState truth_at(double yaw_deg, const Vec3& p) {
  NavState x;
  x.C_bw = dcm_from_euler(2.0 * kDegToRad, -3.0 * kDegToRad, yaw_deg * kDegToRad);
  x.p_w = p;
  return x;
}

TEST(FloorPatternPose, NoiseFreeFrameGivesZeroResidualAndTheIdsAssociation) {
  FloorPatternPoseModel model = configured();
  FrameRenderer r;
  std::mt19937 rng(1);
  int frames = 0;
  for (double yaw : {3.0, 87.0, 181.0, -95.0, 10.0}) {
    for (const Vec3& p : {Vec3(0.3, 0.2, 2.0), Vec3(-1.4, 3.3, 3.5), Vec3(5.2, -0.6, 1.5)}) {
      const NavState truth = truth_at(yaw, p);
      SlvMeasurement m;
      r.solver.reset();
      if (!r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m)) continue;
      ++frames;
      Association a, id;
      ASSERT_TRUE(model.associate(m, truth, a));
      ASSERT_TRUE(model.association_of_id(m.segment, id));
      EXPECT_LT((a.node_w - id.node_w).norm(), 1e-9) << "yaw " << yaw;
      EXPECT_LT((a.C_ow - id.C_ow).norm(), 1e-9) << "yaw " << yaw;
      Linearization lin;
      const char* reason = "";
      ASSERT_TRUE(model.linearize(Sample(m), truth, lin, &reason)) << reason;
      ASSERT_EQ(lin.dim, 8);
      EXPECT_LT(lin.z.head<8>().norm(), 1e-8);  // px
    }
  }
  std::printf("segments pattern: %d of 200 poses gave a frame\n", frames);
  EXPECT_GE(frames, 8);
}

}  // namespace
}  // namespace slvnav::slv_models

namespace slvnav::slv_models {
namespace {

// H against central finite differences of the residual with respect to the error state (phi, dP) of the prediction.
TEST(FloorPatternPose, PixelRowsAreTheirFirstOrderExpansionWithThePixelNoise) {
  FloorPatternPoseModel model = configured();
  FrameRenderer r;
  std::mt19937 rng(3);
  const NavState truth = truth_at(25.0, Vec3(0.3, 0.2, 2.5));
  SlvMeasurement m0;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m0));
  // Noise-free frame, prediction off by a typical steady-state error: z = H dx to second order.
  const NavState pred = with_error(truth, Vec3(0.001, -0.002, 0.003), Vec3(0.02, -0.015, 0.01));
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(m0), pred, lin, &reason)) << reason;
  ASSERT_EQ(lin.dim, 8);
  const Eigen::VectorXd Hdx = h_of(lin) * error_of(pred, truth);
  EXPECT_GT(Hdx.norm(), 5.0);                                   // px: the error is well visible
  EXPECT_LT((lin.z.head<8>() - Hdx).norm(), 0.02 * Hdx.norm());  // and the expansion holds
  // R is the pixel noise, and the residual at the truth scatters with it: the rows are the observed pixels
  // themselves (re-rendered pixels from the solved pose would leave two directions without noise).
  EXPECT_DOUBLE_EQ(lin.R(0, 0), 0.25 / 3.0);
  EXPECT_TRUE((lin.R.topLeftCorner<8, 8>() - lin.R(0, 0) * Eigen::Matrix<double, 8, 8>::Identity()).isZero(0.0));
  Eigen::Matrix<double, 8, 8> scatter = Eigen::Matrix<double, 8, 8>::Zero();
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    SlvMeasurement mk;
    r.solver.reset();
    ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, mk, nullptr, &m0.segment));
    ASSERT_TRUE(model.linearize(Sample(mk), truth, lin, &reason)) << reason;
    scatter += lin.z.head<8>() * lin.z.head<8>().transpose() / n;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 8, 8>> eig(scatter / (0.25 / 3.0));
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.85);
  EXPECT_LT(eig.eigenvalues().maxCoeff(), 1.15);
}

TEST(FloorPatternPose, MeasurementWithoutPixelsIsNotFormed) {
  FloorPatternPoseModel model = configured();
  FrameRenderer r;
  std::mt19937 rng(4);
  const NavState truth = truth_at(25.0, Vec3(0.3, 0.2, 2.5));
  SlvMeasurement m;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m));
  m.has_observation = false;  // e.g. a third-party source that publishes only the pose
  Linearization lin;
  const char* reason = "";
  EXPECT_FALSE(model.linearize(Sample(m), truth, lin, &reason));
  EXPECT_STREQ(reason, "no_pixels");
}

// A frame whose node is displaced by 0.6 cell along the line (a detector that put the node pixel near the next
// node): nearest-node association jumps one cell, the innovation is ~0.4 m against a few cm, the filter's gate
// rejects it, and the model counts the rejection and the disagreement with the SegmentId.
TEST(FloorPatternPose, WrongCellAssociationIsGatedAndCounted) {
  FloorPatternPoseModel model = configured();
  FrameRenderer r;
  std::mt19937 rng(5);
  const NavState truth = truth_at(5.0, Vec3(0.3, 0.25, 2.0));
  SlvMeasurement m;
  cross_light::FrameFeatures f;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m, &f));
  filters::ErrorStateFilter filter;
  ASSERT_TRUE(filter.configure(filters::FilterConfig{}).is_ok());
  ASSERT_TRUE(filter.initialize(small_prior()).is_ok());
  // The good frame is accepted.
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(m), truth, lin, &reason));
  ErrorVector dx;
  UpdateResult res = filter.update(lin, dx);
  EXPECT_TRUE(res.accepted);
  model.on_corrected(Sample(m), truth, res);
  EXPECT_EQ(model.counters().gated, 0);
  // The corrupted frame: the node pixel moved to the image of a point 0.6 m further along the segment, and the
  // frame solved again from it (as the solver would).
  CrossLightObservation obs = m.observation;
  const Vec3 moved_w = f.node_w + 0.6 * Vec3(f.dir_w.x(), f.dir_w.y(), 0.0);
  const cross_light::CameraPose cam = cross_light::camera_pose_from_body(r.sensor, truth.C_bw, truth.p_w);
  obs.origin_px = cross_light::project(r.sensor.camera, cam.C_cw.transpose() * (moved_w - cam.p_w));
  SlvMeasurement bad;
  r.solver.reset();
  ASSERT_EQ(r.solver.process(obs, bad), cross_light::SolveReason::kOk);
  Association a, id;
  ASSERT_TRUE(model.associate(bad, truth, a));
  ASSERT_TRUE(model.association_of_id(bad.segment, id));
  EXPECT_NEAR((a.node_w - id.node_w).norm(), 1.0, 1e-9);  // one cell
  ASSERT_TRUE(model.linearize(Sample(bad), truth, lin, &reason));
  // The node pixel is predicted 0.4 m from where it is seen: ~90 px at 2 m, against 0.29 px of noise.
  EXPECT_GT(lin.z.segment<2>(6).norm(), 50.0);
  res = filter.update(lin, dx);
  EXPECT_FALSE(res.accepted);
  EXPECT_STREQ(res.reason, "gate");
  model.on_corrected(Sample(bad), truth, res);
  EXPECT_EQ(model.counters().gated, 1);
  EXPECT_EQ(model.counters().differs_from_id, 1);
  EXPECT_EQ(model.counters().differs_rejected, 1);
}

// The 90 deg ambiguity: without the family the INS heading decides among the four grid directions, and a 20 deg
// heading error still picks the right one. 20 deg is far outside the pixels' linear range, so the rows are expanded
// about the frame's own SLV heading: one such frame brings the filter's heading from 20 deg to within the SLV's own
// accuracy (at 2 m one frame also fixes the cell: the hold commits at once).
TEST(FloorPatternPose, HeadingErrorOfTwentyDegreesKeepsTheDirectionAndIsCorrected) {
  Params p = defaults(kFloorPatternPoseParams.items);
  p.set("use_family", false);
  FloorPatternPoseModel model;
  ASSERT_TRUE(model.configure(p).is_ok());
  ASSERT_TRUE(model.start(RunContext{}).is_ok());
  FrameRenderer r;
  std::mt19937 rng(7);
  const NavState truth = truth_at(15.0, Vec3(0.6, -0.3, 2.0));
  SlvMeasurement m;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, m));
  const NavState pred = with_error(truth, Vec3(0, 0, 20.0 * kDegToRad), Vec3(0.3, -0.2, 0.0));
  Association a, id;
  ASSERT_TRUE(model.associate(m, pred, a));
  ASSERT_TRUE(model.association_of_id(m.segment, id));
  EXPECT_LT((a.C_ow - id.C_ow).norm(), 1e-9);
  EXPECT_LT((a.node_w - id.node_w).norm(), 1e-9);
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(m), pred, lin, &reason)) << reason;
  ASSERT_EQ(lin.dim, 8);
  filters::ErrorStateFilter filter;
  ASSERT_TRUE(filter.configure(filters::FilterConfig{}).is_ok());
  ErrorMatrix P0 = small_prior();
  P0(err::kAtt + 2, err::kAtt + 2) = std::pow(20.0 * kDegToRad, 2);
  P0.block<2, 2>(err::kPos, err::kPos) = Eigen::Matrix2d::Identity() * 0.4 * 0.4;
  ASSERT_TRUE(filter.initialize(P0).is_ok());
  ErrorVector dx;
  const UpdateResult res = filter.update(lin, dx);
  ASSERT_TRUE(res.accepted) << res.reason << " nis " << res.nis;
  EXPECT_LT(res.nis, 30.0);
  // The estimate after the update: pred with the correction dx removed (C_true ~ Exp(-phi_hat) C_pred).
  const double heading_after = (20.0 * kDegToRad - dx(err::kAtt + 2)) / kDegToRad;
  EXPECT_LT(std::abs(heading_after), 1.0) << "heading error after one frame, deg";
}

}  // namespace
}  // namespace slvnav::slv_models

namespace slvnav::slv_models {
namespace {

// association_hold: at 10 m with the INS 0.42 m off along x (near the half cell), the first frames fuse attitude
// and height only (6 rows, orthogonal to the horizontal position); the commit frame takes the node the averaged
// offset points to (the true one: its 8 rows are the first-order expansion of the 0.42 m error, not of a one-cell
// jump), and from then on the frames are the ordinary 8 rows.
TEST(FloorPatternPose, AssociationHoldAveragesTheCellOffsetBeforeCommitting) {
  FloorPatternPoseModel model = configured(false, true);
  FrameRenderer r;
  std::mt19937 rng(21);
  const NavState truth = truth_at(25.0, Vec3(0.3, 0.2, 10.0));
  const Vec3 error(0.42, -0.1, 0.0);
  const NavState pred = with_error(truth, Vec3::Zero(), error);
  int held = 0, committed_at = -1;
  for (int k = 0; k < 60 && committed_at < 0; ++k) {
    SlvMeasurement m;
    if (!r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, m)) continue;
    Linearization lin;
    const char* reason = "";
    ASSERT_TRUE(model.linearize(Sample(m), pred, lin, &reason)) << reason;
    model.on_corrected(Sample(m), pred, UpdateResult{});
    const Eigen::MatrixXd H = h_of(lin);
    if (lin.dim == 6) {
      ++held;
      EXPECT_LT(H.middleCols<2>(3).norm(), 1e-9 * H.norm());  // no horizontal position in the held rows
      EXPECT_GT(H.col(5).norm(), 1.0);                        // px/m: the height is in them
      continue;
    }
    ASSERT_EQ(lin.dim, 8);
    committed_at = k;
    const Eigen::VectorXd Hdx = H * error_of(pred, truth);
    EXPECT_GT(Hdx.norm(), 15.0);                     // px: 0.42 m at 10 m
    EXPECT_LT((lin.z.head<8>() - Hdx).norm(), 5.0);  // a one-cell jump would leave ~50 px
  }
  EXPECT_GE(held, 1);
  ASSERT_GE(committed_at, 0);
  EXPECT_EQ(model.counters().held, held);
  // Committed: the next frame is the ordinary 8-row measurement.
  SlvMeasurement m;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, m));
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(m), truth, lin, &reason));
  EXPECT_EQ(lin.dim, 8);
  EXPECT_EQ(model.counters().held, held);
}

}  // namespace
}  // namespace slvnav::slv_models

namespace slvnav::slv_models {
namespace {

// Any pattern in YAML (pattern: segments): a non-square layout of finite segments. Frames rendered over it are
// associated with the segment the simulator used (even from an INS 0.3 m and 5 deg off), and at the truth the 8
// pixel rows vanish; from the INS error, they are its first-order expansion.
TEST(FloorPatternPose, SegmentsPatternAssociatesAndPredictsThePixels) {
  const std::vector<double> layout = {0.0, 0.0, 4.0, 0.0,  0.0, 0.0, 0.5, 3.5,  4.0, 0.0, 4.5, 3.0,
                                      0.5, 3.5, 4.5, 3.0,  1.0, 1.5, 3.5, 2.0};
  Params p = defaults(kFloorPatternPoseParams.items);
  p.set("pattern", std::string("segments"));
  p.set("segments", layout);
  FloorPatternPoseModel model;
  ASSERT_TRUE(model.configure(p).is_ok());
  ASSERT_TRUE(model.start(RunContext{}).is_ok());
  const cross_light::SensorConfig sensor = FrameRenderer::make_sensor();
  cross_light::FloorPattern pattern;
  ASSERT_TRUE(cross_light::FloorPattern::make_segments(layout, pattern).is_ok());
  const cross_light::ForwardModel forward(sensor, pattern);
  cross_light::CrossLightSolver solver(sensor);
  int frames = 0;
  for (int k = 0; k < 200; ++k) {  // positions spread over the layout (golden-ratio sequences), 2-3.5 m, any heading
    {
      auto frac = [k](double g) { return k * g - std::floor(k * g); };
      const Vec3 position(-0.5 + 5.5 * frac(0.6180339887), -0.5 + 4.5 * frac(0.7548776662), 2.0 + 1.5 * frac(0.5698402910));
      const double yaw = 360.0 * frac(0.4142135624);
      const NavState truth = truth_at(yaw, position);
      cross_light::FrameFeatures f;
      const cross_light::FrameReason why =
          forward.render(cross_light::camera_pose_from_body(sensor, truth.C_bw, truth.p_w), nullptr, f);
      if (why != cross_light::FrameReason::kOk) continue;  // degenerate or no segment in view
      CrossLightObservation obs;
      obs.p0_px = f.p0;
      obs.p1_px = f.p1;
      obs.p2_px = f.p2;
      obs.origin_px = f.o;
      obs.segment = f.segment;
      obs.x_sign = f.x_sign;
      SlvMeasurement m;
      solver.reset();
      ASSERT_EQ(solver.process(obs, m), cross_light::SolveReason::kOk);
      ++frames;
      const NavState pred = with_error(truth, Vec3(0.002, -0.001, 5.0 * kDegToRad), Vec3(0.2, -0.22, 0.03));
      Association a, id;
      ASSERT_TRUE(model.associate(m, pred, a));
      ASSERT_TRUE(model.association_of_id(m.segment, id));
      EXPECT_LT((a.node_w - id.node_w).norm(), 1e-9) << "yaw " << yaw << " at " << position.transpose();
      EXPECT_LT((a.C_ow - id.C_ow).norm(), 1e-9) << "yaw " << yaw << " at " << position.transpose();
      Linearization lin;
      const char* reason = "";
      ASSERT_TRUE(model.linearize(Sample(m), truth, lin, &reason)) << reason;
      ASSERT_EQ(lin.dim, 8);
      EXPECT_LT(lin.z.head<8>().norm(), 1e-8);
      const Eigen::Matrix<double, 6, 1> dx = (Eigen::Matrix<double, 6, 1>() << 0.001, -0.001, 0.002, 0.01, -0.01, 0.005).finished();
      const NavState near = with_error(truth, dx.head<3>(), dx.tail<3>());
      ASSERT_TRUE(model.linearize(Sample(m), near, lin, &reason)) << reason;
      const Eigen::VectorXd Hdx = h_of(lin) * dx;
      EXPECT_LT((lin.z.head<8>() - Hdx).norm(), 0.02 * Hdx.norm() + 1e-6);
    }
  }
  std::printf("segments pattern: %d of 200 poses gave a frame\n", frames);
  EXPECT_GE(frames, 20);
}

}  // namespace
}  // namespace slvnav::slv_models
