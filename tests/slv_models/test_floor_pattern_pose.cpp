// floor_pattern_pose: association on the grid (90 deg / one-cell ambiguities from the INS), H against finite
// differences, R against the Monte Carlo scatter of the solver, and a wrong cell association rejected by the filter
// gate and counted.
#include <slvnav_slv_models/floor_pattern_pose.hpp>
#include <slvnav_filters/error_state_filter.hpp>

#include "model_support.hpp"

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

namespace slvnav::slv_models {
namespace {

using cross_light::test::defaults;
using test::FrameRenderer;
using test::with_error;

/// `first_order`: R without conditioning (r_floor = r_inflation = 0), for the Monte Carlo checks of R itself.
/// `hold`: association_hold (off by default here: these tests are about one frame's 6 rows).
FloorPatternPoseModel configured(bool trust_id = false, bool first_order = false, bool hold = false) {
  Params p = defaults(kFloorPatternPoseParams.items);
  p.set("trust_id", trust_id);
  p.set("association_hold", hold);
  if (first_order) {
    p.set("r_floor", 0.0);
    p.set("r_inflation", 0.0);
  }
  FloorPatternPoseModel model;
  EXPECT_TRUE(model.configure(p).is_ok());
  EXPECT_TRUE(model.start(RunContext{}).is_ok());
  return model;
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
      EXPECT_LT(lin.z.head<6>().norm(), 1e-8);
    }
  }
  EXPECT_GE(frames, 8);
}

}  // namespace
}  // namespace slvnav::slv_models

namespace slvnav::slv_models {
namespace {

// H against central finite differences of the residual with respect to the error state (phi, dP) of the prediction.
TEST(FloorPatternPose, HMatchesFiniteDifferences) {
  FloorPatternPoseModel model = configured();
  FrameRenderer r;
  std::mt19937 rng(3);
  const NavState truth = truth_at(25.0, Vec3(0.3, 0.2, 2.5));
  SlvMeasurement m;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, m));
  const NavState pred = with_error(truth, Vec3(0.01, -0.02, 0.03), Vec3(0.05, -0.04, 0.02));
  Association a;
  ASSERT_TRUE(model.associate(m, pred, a));
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(m), pred, lin, &reason));
  const double h = 1e-6;
  for (int j = 0; j < 6; ++j) {
    Vec3 dphi = Vec3::Zero(), dp = Vec3::Zero();
    (j < 3 ? dphi : dp)(j % 3) = h;
    const auto zp = model.residual(m.R_oc, m.T_oc, a, with_error(pred, dphi, dp));
    const auto zm = model.residual(m.R_oc, m.T_oc, a, with_error(pred, -dphi, -dp));
    const auto col = ((zp - zm) / (2 * h)).eval();
    const int state = j < 3 ? err::kAtt + j : err::kPos + j - 3;
    // phi enters through Log(Exp(phi) C C_meas^T): the right Jacobian of Log at the residual, ~I to O(|z|).
    EXPECT_LT((col - lin.H.col(state).head<6>()).norm(), 0.05) << "state " << state;
    EXPECT_LT((col - lin.H.col(state).head<6>()).norm(), 2.0 * lin.z.head<3>().norm() + 1e-6) << "state " << state;
  }
  // R is the pixel noise through the solver: compare its diagonal, taken at the noise-free frame, with the Monte
  // Carlo scatter of the residual of noisy frames around it.
  FloorPatternPoseModel first_order = configured(false, true);
  SlvMeasurement m0;
  r.solver.reset();
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m0));
  ASSERT_TRUE(first_order.associate(m0, truth, a));
  ASSERT_TRUE(first_order.linearize(Sample(m0), truth, lin, &reason));
  Eigen::Matrix<double, 6, 1> sum_sq = Eigen::Matrix<double, 6, 1>::Zero(), sum = sum_sq;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    SlvMeasurement mk;
    r.solver.reset();
    ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, mk));
    const auto z = model.residual(mk.R_oc, mk.T_oc, a, truth);
    sum += z;
    sum_sq += z.cwiseProduct(z);
  }
  for (int i = 0; i < 6; ++i) {
    const double var = sum_sq(i) / n - (sum(i) / n) * (sum(i) / n);
    const double r_first_order = lin.R(i, i);
    EXPECT_NEAR(var / r_first_order, 1.0, 0.1) << "channel " << i;
  }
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
  ErrorMatrix P0 = ErrorMatrix::Identity() * 1e-6;
  P0.block<3, 3>(err::kPos, err::kPos) = Mat3::Identity() * 0.03 * 0.03;
  P0.block<3, 3>(err::kAtt, err::kAtt) = Mat3::Identity() * std::pow(0.1 * kDegToRad, 2);
  ASSERT_TRUE(filter.initialize(P0).is_ok());
  // The good frame is accepted.
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(m), truth, lin, &reason));
  ErrorVector dx;
  UpdateResult res = filter.update(lin, dx);
  EXPECT_TRUE(res.accepted);
  model.on_corrected(Sample(m), truth, res);
  EXPECT_EQ(model.counters().gated, 0);
  // The corrupted frame: T_oc moved by 0.6 m along the segment (X_o in camera axes).
  SlvMeasurement bad = m;
  bad.T_oc += 0.6 * m.R_oc.col(0);
  Association a, id;
  ASSERT_TRUE(model.associate(bad, truth, a));
  ASSERT_TRUE(model.association_of_id(bad.segment, id));
  EXPECT_NEAR((a.node_w - id.node_w).norm(), 1.0, 1e-9);  // one cell
  ASSERT_TRUE(model.linearize(Sample(bad), truth, lin, &reason));
  EXPECT_NEAR(lin.z.segment<3>(3).norm(), 0.4, 0.02);
  res = filter.update(lin, dx);
  EXPECT_FALSE(res.accepted);
  EXPECT_STREQ(res.reason, "gate");
  model.on_corrected(Sample(bad), truth, res);
  EXPECT_EQ(model.counters().gated, 1);
  EXPECT_EQ(model.counters().differs_from_id, 1);
  EXPECT_EQ(model.counters().differs_rejected, 1);
}

// The 90 deg ambiguity: without the family the INS heading decides among the four grid directions; a 20 deg
// heading error still picks the right one, and the residual then measures the 20 deg.
TEST(FloorPatternPose, HeadingErrorOfTwentyDegreesKeepsTheDirection) {
  Params p = defaults(kFloorPatternPoseParams.items);
  p.set("use_family", false);
  FloorPatternPoseModel model;
  ASSERT_TRUE(model.configure(p).is_ok());
  FrameRenderer r;
  std::mt19937 rng(7);
  const NavState truth = truth_at(15.0, Vec3(0.6, -0.3, 2.0));
  SlvMeasurement m;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.0, rng, m));
  const NavState pred = with_error(truth, Vec3(0, 0, 20.0 * kDegToRad), Vec3(0.3, -0.2, 0.0));
  Association a, id;
  ASSERT_TRUE(model.associate(m, pred, a));
  ASSERT_TRUE(model.association_of_id(m.segment, id));
  EXPECT_LT((a.C_ow - id.C_ow).norm(), 1e-9);
  EXPECT_LT((a.node_w - id.node_w).norm(), 1e-9);
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(m), pred, lin, &reason));
  EXPECT_NEAR(lin.z(2), 20.0 * kDegToRad, 1e-9);
  EXPECT_NEAR(lin.z(3), 0.3, 1e-9);
}

}  // namespace
}  // namespace slvnav::slv_models

namespace slvnav::slv_models {
namespace {

// condition_covariance (math.md §10.9): the correlation eigenvalues end at or above the floor, a well-conditioned
// R is untouched, and the result scales with the channels' units (R -> S R S gives S R' S).
TEST(ConditionCovariance, FloorsCorrelationEigenvaluesOnly) {
  Eigen::Matrix<double, 3, 3> A;
  A << 1.0, 0.2, 0.0, 0.2, 2.0, 0.3, 0.0, 0.3, 0.5;
  Eigen::Matrix<double, 3, 3> R = A;
  condition_covariance<3>(R, 0.0, 0.03);  // correlation eigenvalues of A are all well above 0.03
  EXPECT_LT((R - A).norm(), 1e-12);
  // Nearly singular: two channels almost perfectly correlated, in different units.
  const Vec3 sigma(0.01, 2.0, 0.3);
  Eigen::Matrix<double, 3, 3> C;
  C << 1.0, 0.9999, 0.1, 0.9999, 1.0, 0.1, 0.1, 0.1, 1.0;
  const Eigen::Matrix<double, 3, 3> R0 = sigma.asDiagonal() * C * sigma.asDiagonal();
  R = R0;
  condition_covariance<3>(R, 0.0, 0.03);
  const Vec3 inv = R.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::Matrix<double, 3, 3> C_out = inv.asDiagonal() * R * inv.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 3, 3>> before(C), after(C_out);
  EXPECT_LT(before.eigenvalues()(0), 1e-3);
  EXPECT_GT(after.eigenvalues()(0), 0.03 / 1.02);  // the floor, up to the re-normalised diagonal (+1.5 %)
  EXPECT_NEAR(R(0, 0) / R0(0, 0), 1.015, 0.01);     // diagonal grows by about floor / 2 for the lifted pair
  const Vec3 scale(1000.0, 0.01, 3.0);  // another choice of units
  Eigen::Matrix<double, 3, 3> R_scaled = scale.asDiagonal() * R0 * scale.asDiagonal();
  condition_covariance<3>(R_scaled, 0.0, 0.03);
  EXPECT_LT((R_scaled - scale.asDiagonal() * R * scale.asDiagonal()).norm(), 1e-9 * R_scaled.norm());
  // The inflation multiplies the diagonal.
  Eigen::Matrix<double, 3, 3> R_infl = A;
  condition_covariance<3>(R_infl, 0.1, 0.0);
  EXPECT_LT((R_infl.diagonal() - 1.1 * A.diagonal()).norm(), 1e-12);
}

// The measured NIS of R alone (prediction = truth, so P = 0): z^T R^-1 z over noisy frames through the real solver,
// with R evaluated at each noisy frame as in the filter. The first-order R leaves the nearly null directions
// uncovered at 10 m (mean NIS/6 >> 1: the gate would reject those frames); the default floor (0.03) covers them
// while at 3 m, where the solver is nearly linear, the mean NIS/6 stays near 1 (the old 10 % diagonal inflation:
// 0.59 there).
double mean_nis_of_r(const FloorPatternPoseModel& model, double height, int n) {
  FrameRenderer r;
  std::mt19937 rng(11);
  const NavState truth = truth_at(25.0, Vec3(0.3, 0.2, height));
  double sum = 0.0;
  int used = 0;
  for (int k = 0; k < n; ++k) {
    SlvMeasurement mk;
    r.solver.reset();
    if (!r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, mk)) continue;
    Linearization lin;
    const char* reason = "";
    FloorPatternPoseModel copy = model;
    if (!copy.linearize(Sample(mk), truth, lin, &reason)) continue;
    const Eigen::Matrix<double, 6, 6> R = lin.R.topLeftCorner<6, 6>();
    const Eigen::Matrix<double, 6, 1> z = lin.z.head<6>();
    sum += z.dot(R.ldlt().solve(z));
    ++used;
  }
  EXPECT_GT(used, n / 2);
  return sum / used / 6.0;
}

TEST(FloorPatternPose, ConditionedRCoversTheNearlyNullDirections) {
  const FloorPatternPoseModel first_order = configured(false, true), conditioned = configured();
  const double high_first = mean_nis_of_r(first_order, 10.0, 2000);
  const double high = mean_nis_of_r(conditioned, 10.0, 2000);
  const double low = mean_nis_of_r(conditioned, 3.0, 2000);
  std::printf("mean NIS/6 of R alone: first order at 10 m %.2f; conditioned at 10 m %.2f, at 3 m %.3f\n",
              high_first, high, low);
  EXPECT_GT(high_first, 20.0);
  EXPECT_LT(high, 3.5);
  EXPECT_NEAR(low, 1.0, 0.1);
}

}  // namespace
}  // namespace slvnav::slv_models

namespace slvnav::slv_models {
namespace {

// association_hold: at 10 m with the INS 0.42 m off along x (near the half cell), the first frames fuse attitude
// and height only (dim 4); the commit frame's horizontal rows are the averaged INS error (z = p_pred - p_true),
// within 3 sigma of its R, and from then on the frames are the ordinary 6 rows.
TEST(FloorPatternPose, AssociationHoldAveragesTheCellOffsetBeforeCommitting) {
  FloorPatternPoseModel model = configured(false, false, true);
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
    if (lin.dim == 4) {
      ++held;
      EXPECT_EQ(lin.H(3, err::kPos + 2), 1.0);
      EXPECT_EQ(lin.H.row(3).sum(), 1.0);
      continue;
    }
    ASSERT_EQ(lin.dim, 6);
    committed_at = k;
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(lin.z(3 + i), error(i), 3.0 * std::sqrt(lin.R(3 + i, 3 + i))) << "axis " << i;
      EXPECT_LT(std::sqrt(lin.R(3 + i, 3 + i)), 0.051);
    }
  }
  EXPECT_GE(held, 1);
  ASSERT_GE(committed_at, 0);
  EXPECT_EQ(model.counters().held, held);
  // Committed: the next frame is the ordinary 6-row measurement.
  SlvMeasurement m;
  ASSERT_TRUE(r.measure(truth.C_bw, truth.p_w, 0, 0.5, rng, m));
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(m), truth, lin, &reason));
  EXPECT_EQ(lin.dim, 6);
  EXPECT_EQ(model.counters().held, held);
}

}  // namespace
}  // namespace slvnav::slv_models
