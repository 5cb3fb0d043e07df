// floor_pattern_pose: the association from the data and the INS prior alone (the 90 deg / one-cell ambiguities,
// the acquiring -> tracking -> lost states), the pixel rows against their first-order expansion and the pixel
// noise, a wrong cell refused by the model's own gate and declared lost, a 20 deg heading error, the acquisition
// window with the cell-independent relative rows, and a pattern of finite segments. The truth of each frame
// (line, node, X_o sign) comes from the forward model's FrameFeatures, never from the observation.
#include <slvnav_slv_models/floor_pattern_pose.hpp>
#include <slvnav_filters/error_state_filter.hpp>

#include "model_support.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

namespace slvnav::slv_models {
namespace {

using slvnav::testing::params_from_yaml;
using test::FrameRenderer;
using test::with_error;

/// `acquire_frames` = 1: these tests are mostly about one frame's 8 rows, so the model commits on the first frame.
FloorPatternPoseModel configured(int acquire_frames = 1) {
  const Params p = params_from_yaml(kFloorPatternPoseParams.items, "acquire_frames: " + std::to_string(acquire_frames));
  FloorPatternPoseModel model;
  EXPECT_TRUE(model.configure(p).is_ok());
  EXPECT_TRUE(model.start(RunContext{}).is_ok());
  return model;
}

ErrorMatrix prior(double position_sigma, double heading_sigma_deg = 0.1) {
  ErrorMatrix P = ErrorMatrix::Identity() * 1e-6;
  P.block<3, 3>(err::kPos, err::kPos) = Mat3::Identity() * position_sigma * position_sigma;
  P.block<3, 3>(err::kAtt, err::kAtt) = Mat3::Identity() * std::pow(0.1 * kDegToRad, 2);
  P(err::kAtt + 2, err::kAtt + 2) = std::pow(heading_sigma_deg * kDegToRad, 2);
  P.block<3, 3>(err::kVel, err::kVel) = Mat3::Identity() * 0.01 * 0.01;
  return P;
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

/// The association the truth of a frame implies: its node, and X_o along the solver's P2 -> P1 (x_sign).
void expect_true_association(const FloorPatternPoseModel& model, const cross_light::FrameFeatures& f) {
  const Association& a = model.last_association();
  EXPECT_LT((a.node_w - f.node_w).norm(), 1e-9);
  const Vec2 x_o = static_cast<double>(f.x_sign) * f.dir_w;
  EXPECT_LT((a.C_ow.col(0).head<2>() - x_o).norm(), 1e-9);
  EXPECT_NEAR(a.C_ow(2, 2), -1.0, 1e-12);
}

TEST(FloorPatternPose, NoiseFreeFrameGivesZeroResidualAndTheTrueAssociation) {
  FrameRenderer r;
  std::mt19937 rng(1);
  int frames = 0;
  for (double yaw : {3.0, 87.0, 181.0, -95.0, 10.0}) {
    for (const Vec3& p : {Vec3(0.3, 0.2, 2.0), Vec3(-1.4, 3.3, 3.5), Vec3(5.2, -0.6, 1.5)}) {
      FloorPatternPoseModel model = configured();
      const NavState truth = truth_at(yaw, p);
      SlvMeasurement m;
      cross_light::FrameFeatures f;
      r.reset();
      if (!r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m, &f)) continue;
      ++frames;
      model.prior_covariance(prior(0.05));
      Linearization lin;
      ASSERT_EQ(model.linearize(Sample(m), truth, lin), Outcome::kOk);
      ASSERT_EQ(lin.dim, 8);
      EXPECT_EQ(model.state(), FloorPatternPoseModel::State::kTracking);
      EXPECT_STREQ(model.state_label(), "tracking");
      expect_true_association(model, f);
      EXPECT_LT(lin.z.head<8>().norm(), 1e-8);  // px
    }
  }
  EXPECT_GE(frames, 8);
}

// H against the residual's change with the error state (phi, dP) of the prediction; R is the pixel noise.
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
  ASSERT_EQ(model.linearize(Sample(m0), pred, lin), Outcome::kOk);
  ASSERT_EQ(lin.dim, 8);
  const Eigen::VectorXd Hdx = h_of(lin) * error_of(pred, truth);
  EXPECT_GT(Hdx.norm(), 5.0);                                   // px: the error is well visible
  EXPECT_LT((lin.z.head<8>() - Hdx).norm(), 0.02 * Hdx.norm());  // and the expansion holds
  EXPECT_DOUBLE_EQ(lin.R(0, 0), 0.25 / 3.0);
  EXPECT_TRUE((lin.R.topLeftCorner<8, 8>() - lin.R(0, 0) * Eigen::Matrix<double, 8, 8>::Identity()).isZero(0.0));
  // The residual at the truth scatters with the pixel noise: the rows are the observed pixels themselves.
  Eigen::Matrix<double, 8, 8> scatter = Eigen::Matrix<double, 8, 8>::Zero();
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    SlvMeasurement mk;
    r.reset();
    ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, mk));
    ASSERT_EQ(model.linearize(Sample(mk), truth, lin), Outcome::kOk);
    ASSERT_EQ(lin.dim, 8);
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
  EXPECT_EQ(model.linearize(Sample(m), truth, lin), Outcome::kNoPixels);
}

// A frame whose node pixel is displaced to the image of a point 0.6 cell further along the segment (a detector that
// put the node near the next node): the likeliest cell is then the neighbour, whose rows are ~90 px off at 2 m
// against 0.29 px of noise: the model's own gate refuses them before the filter sees them, and a run of
// loss_gate_run such frames declares the association lost; the next good frame starts acquiring again.
TEST(FloorPatternPose, WrongCellIsRefusedByTheModelsGateAndARunOfThemIsALoss) {
  FloorPatternPoseModel model = configured();
  FrameRenderer r;
  std::mt19937 rng(5);
  const NavState truth = truth_at(5.0, Vec3(0.3, 0.25, 2.0));
  SlvMeasurement m;
  cross_light::FrameFeatures f;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m, &f));
  const ErrorMatrix P = prior(0.03);
  model.prior_covariance(P);
  Linearization lin;
  ASSERT_EQ(model.linearize(Sample(m), truth, lin), Outcome::kOk);
  ASSERT_EQ(lin.dim, 8);
  model.on_corrected(Sample(m), truth, UpdateResult{});
  ASSERT_EQ(model.state(), FloorPatternPoseModel::State::kTracking);

  CrossLightObservation obs = m.observation;
  const Vec3 moved_w = f.node_w + 0.6 * Vec3(f.dir_w.x(), f.dir_w.y(), 0.0);
  const cross_light::CameraPose cam = cross_light::camera_pose_from_body(r.sensor, truth.C_bw, truth.p_w);
  obs.origin_px = cross_light::project(r.sensor.camera, cam.C_cw.transpose() * (moved_w - cam.p_w));
  const int run = 5;  // the default loss_gate_run
  for (int k = 1; k <= run; ++k) {
    obs.t = k;
    SlvMeasurement bad;
    ASSERT_EQ(r.solver.process(obs, bad), cross_light::SolveReason::kOk);
    model.prior_covariance(P);
    const Outcome reason = model.linearize(Sample(bad), truth, lin);
    model.on_corrected(Sample(bad), truth, UpdateResult{});
    if (k < run) {
      EXPECT_EQ(reason, Outcome::kAssociationMisfit);
      EXPECT_STREQ(model.state_label(), "tracking");
    } else {
      EXPECT_EQ(reason, Outcome::kAssociationLost);
      EXPECT_STREQ(model.state_label(), "lost");
    }
  }
  EXPECT_EQ(model.counters().gated, run);
  EXPECT_EQ(model.counters().lost[static_cast<int>(FloorPatternPoseModel::LossCause::kGateRun)], 1);
  // Frames again as they should be: acquisition afresh (committing at once: acquire_frames = 1).
  SlvMeasurement good;
  r.reset();
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 10, 0.0, rng, good));
  model.prior_covariance(P);
  ASSERT_EQ(model.linearize(Sample(good), truth, lin), Outcome::kOk);
  EXPECT_EQ(lin.dim, 8);
  EXPECT_EQ(model.counters().commits, 2);
}

// After an outage the INS horizontal sigma has grown past what singles out one cell: the next frame declares the
// association lost (prior_uncertain) and the model acquires again, with the cell-independent relative rows.
TEST(FloorPatternPose, APriorTooWideForTheCellIsALossAndAcquisitionUsesRelativeRows) {
  FloorPatternPoseModel model = configured(3);
  FrameRenderer r;
  std::mt19937 rng(9);
  const NavState truth = truth_at(12.0, Vec3(0.3, 0.2, 3.0));
  model.prior_covariance(prior(0.05));
  Linearization lin;
  Outcome reason = Outcome::kOk;
  int t = 0;
  auto next = [&](const ErrorMatrix& P) {
    SlvMeasurement m;
    EXPECT_TRUE(r.measure(truth.C_bw, truth.p_w, ++t, 0.5, rng, m));
    model.prior_covariance(P);
    reason = model.linearize(Sample(m), truth, lin);
    const bool formed = reason == Outcome::kOk;
    model.on_corrected(Sample(m), truth, UpdateResult{});
    return formed;
  };
  // Acquiring: a clone request, the pair against it (14 rows: the grid's direction is decided, only the node is
  // projected out), then the commit.
  ASSERT_TRUE(next(prior(0.05)));
  EXPECT_EQ(lin.dim, 0);
  EXPECT_TRUE(lin.clone_after_update);
  EXPECT_STREQ(model.state_label(), "acquiring");
  ASSERT_TRUE(next(prior(0.05)));
  EXPECT_EQ(lin.dim, 14);
  EXPECT_TRUE(lin.uses_clone);
  ASSERT_TRUE(next(prior(0.05)));
  EXPECT_EQ(lin.dim, 8);
  EXPECT_STREQ(model.state_label(), "tracking");
  // 0.6 m of horizontal sigma against a 1 m cell: not resolvable at a ratio of 1000.
  EXPECT_FALSE(next(prior(0.6)));
  EXPECT_EQ(reason, Outcome::kAssociationLost);
  EXPECT_STREQ(model.state_label(), "lost");
  EXPECT_EQ(model.counters().lost[static_cast<int>(FloorPatternPoseModel::LossCause::kPriorUncertain)], 1);
  // Still 0.6 m: acquiring with relative rows, never committing.
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(next(prior(0.6)));
    EXPECT_NE(lin.dim, 8);
    EXPECT_STREQ(model.state_label(), "acquiring");
  }
  EXPECT_EQ(model.counters().commits, 1);
}

// The acquisition window: at 10 m with the INS 0.3 m off along x and a prior of 0.12 m, the frames agree on the INS
// error modulo the cell; the commit frame takes the node that error points to (the true one: its 8 rows are the
// first-order expansion of the 0.3 m error, not of a one-cell jump).
TEST(FloorPatternPose, AcquisitionCommitsToTheCellTheWindowAndThePriorPointTo) {
  FloorPatternPoseModel model = configured(3);
  FrameRenderer r;
  std::mt19937 rng(21);
  const NavState truth = truth_at(25.0, Vec3(0.3, 0.2, 10.0));
  const Vec3 error(0.3, -0.1, 0.0);
  const NavState pred = with_error(truth, Vec3::Zero(), error);
  int committed_at = -1;
  cross_light::FrameFeatures f;
  for (int k = 0; k < 10 && committed_at < 0; ++k) {
    SlvMeasurement m;
    if (!r.measure(truth.C_bw, truth.p_w, k, 0.5, rng, m, &f)) continue;
    model.prior_covariance(prior(0.12));
    Linearization lin;
    ASSERT_EQ(model.linearize(Sample(m), pred, lin), Outcome::kOk);
    model.on_corrected(Sample(m), pred, UpdateResult{});
    if (lin.dim != 8) continue;
    committed_at = k;
    expect_true_association(model, f);
    const Eigen::VectorXd Hdx = h_of(lin) * error_of(pred, truth);
    EXPECT_GT(Hdx.norm(), 15.0);                     // px: 0.3 m at 10 m
    EXPECT_LT((lin.z.head<8>() - Hdx).norm(), 5.0);  // a one-cell jump would leave ~50 px
  }
  EXPECT_EQ(committed_at, 2);  // the third frame
}

// The 90 deg ambiguity: the INS heading decides among the four grid directions, and a 20 deg heading error (with a
// prior that says so) still picks the right one. 20 deg is far outside the pixels' linear range, so the rows are
// expanded about the frame's own SLV heading: one frame brings the heading to within the SLV's own accuracy.
TEST(FloorPatternPose, HeadingErrorOfTwentyDegreesKeepsTheDirectionAndIsCorrected) {
  FloorPatternPoseModel model = configured();
  FrameRenderer r;
  std::mt19937 rng(7);
  const NavState truth = truth_at(15.0, Vec3(0.6, -0.3, 2.0));
  SlvMeasurement m;
  cross_light::FrameFeatures f;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, m, &f));
  const NavState pred = with_error(truth, Vec3(0, 0, 20.0 * kDegToRad), Vec3(0.25, -0.2, 0.0));
  ErrorMatrix P0 = prior(0.15, 15.0);  // 20 deg off is 1.3 sigma: the prior still excludes the 90 deg turns
  model.prior_covariance(P0);
  Linearization lin;
  ASSERT_EQ(model.linearize(Sample(m), pred, lin), Outcome::kOk);
  ASSERT_EQ(lin.dim, 8);
  expect_true_association(model, f);
  filters::ErrorStateFilter filter;
  ASSERT_TRUE(filter.configure(filters::FilterConfig{}).is_ok());
  ASSERT_TRUE(filter.initialize(P0).is_ok());
  ErrorVector dx;
  const UpdateResult res = filter.update(lin, dx);
  ASSERT_TRUE(res.accepted) << outcome_name(res.outcome) << " nis " << res.nis;
  EXPECT_LT(res.nis, 30.0);
  const double heading_after = (20.0 * kDegToRad - dx(err::kAtt + 2)) / kDegToRad;
  EXPECT_LT(std::abs(heading_after), 1.0) << "heading error after one frame, deg";
}

// Any pattern in YAML (pattern: segments): a non-square layout of finite segments. Frames rendered over it are
// associated with the segment that made them (from an INS 0.3 m and 5 deg off, with a prior that says so), and at
// the truth the 8 pixel rows vanish; near it, they are its first-order expansion.
TEST(FloorPatternPose, SegmentsPatternAssociatesAndPredictsThePixels) {
  const std::vector<double> layout = {0.0, 0.0, 4.0, 0.0,  0.0, 0.0, 0.5, 3.5,  4.0, 0.0, 4.5, 3.0,
                                      0.5, 3.5, 4.5, 3.0,  1.0, 1.5, 3.5, 2.0};
  std::string segments;
  for (double v : layout) segments += (segments.empty() ? "" : ", ") + std::to_string(v);
  const Params p =
      params_from_yaml(kFloorPatternPoseParams.items, "pattern: segments\nsegments_m: [" + segments + "]\nacquire_frames: 1");
  const cross_light::SensorConfig sensor = FrameRenderer::make_sensor();
  cross_light::FloorPattern pattern;
  ASSERT_TRUE(cross_light::FloorPattern::make_segments(layout, pattern).is_ok());
  const cross_light::ForwardModel forward(sensor, pattern);
  cross_light::CrossLightSolver solver(sensor);
  int frames = 0;
  for (int k = 0; k < 200; ++k) {  // positions spread over the layout (golden-ratio sequences), 2-3.5 m, any heading
    auto frac = [k](double g) { return k * g - std::floor(k * g); };
    const Vec3 position(-0.5 + 5.5 * frac(0.6180339887), -0.5 + 4.5 * frac(0.7548776662), 2.0 + 1.5 * frac(0.5698402910));
    const double yaw = 360.0 * frac(0.4142135624);
    const NavState truth = truth_at(yaw, position);
    cross_light::FrameFeatures f;
    if (forward.render(cross_light::camera_pose_from_body(sensor, truth.C_bw, truth.p_w), nullptr, f) !=
        cross_light::FrameReason::kOk) {
      continue;  // degenerate or no segment in view
    }
    CrossLightObservation obs;
    obs.p0_px = f.p0;
    obs.p1_px = f.p1;
    obs.p2_px = f.p2;
    obs.origin_px = f.o;
    obs.track = 1;
    SlvMeasurement m;
    solver.reset();
    ASSERT_EQ(solver.process(obs, m), cross_light::SolveReason::kOk);
    ++frames;
    SCOPED_TRACE("yaw " + std::to_string(yaw));
    FloorPatternPoseModel model;
    ASSERT_TRUE(model.configure(p).is_ok());
    ASSERT_TRUE(model.start(RunContext{}).is_ok());
    const NavState pred = with_error(truth, Vec3(0.002, -0.001, 3.0 * kDegToRad), Vec3(0.2, -0.22, 0.03));
    model.prior_covariance(prior(0.3, 5.0));
    Linearization lin;
    ASSERT_EQ(model.linearize(Sample(m), pred, lin), Outcome::kOk);
    EXPECT_EQ(lin.dim, 8);
    expect_true_association(model, f);
    // At the truth the rows vanish; near it they are the first-order expansion.
    ASSERT_EQ(model.linearize(Sample(m), truth, lin), Outcome::kOk);
    ASSERT_EQ(lin.dim, 8);
    EXPECT_LT(lin.z.head<8>().norm(), 1e-8);
    const Eigen::Matrix<double, 6, 1> dx = (Eigen::Matrix<double, 6, 1>() << 0.001, -0.001, 0.002, 0.01, -0.01, 0.005).finished();
    const NavState near = with_error(truth, dx.head<3>(), dx.tail<3>());
    ASSERT_EQ(model.linearize(Sample(m), near, lin), Outcome::kOk);
    const Eigen::VectorXd Hdx = h_of(lin) * dx;
    EXPECT_LT((lin.z.head<8>() - Hdx).norm(), 0.02 * Hdx.norm() + 1e-6);
  }
  std::printf("segments pattern: %d of 200 poses gave a frame\n", frames);
  EXPECT_GE(frames, 20);
}

}  // namespace
}  // namespace slvnav::slv_models
