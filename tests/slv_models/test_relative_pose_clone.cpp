// relative_pose_clone: the sequence of what each frame forms (clone request, 13 pair rows, 5 rows of an unpaired
// frame), H and H_clone against the change of the rows with each epoch's state (which also moves the estimated floor
// line, so it checks that the line is projected out), the zero-length interval reducing to a plain update, and the
// NIS of the pair rows over noisy frames (R = sigma^2 I with the line estimated from noisy pixels).
#include <slvnav_slv_models/relative_pose_clone.hpp>
#include <slvnav_filters/error_state_filter.hpp>

#include "model_support.hpp"

#include <gtest/gtest.h>

namespace slvnav::slv_models {
namespace {

using slvnav::testing::params_from_yaml;
using test::FrameRenderer;
using test::with_error;

constexpr Timestamp kTa = 1'000'000'000, kTb = 1'100'000'000;

RelativePoseCloneModel configured() {
  RelativePoseCloneModel model;
  EXPECT_TRUE(model.configure(params_from_yaml(kRelativePoseCloneParams.items)).is_ok());
  EXPECT_TRUE(model.start(RunContext{}).is_ok());
  return model;
}

/// Two consecutive frames of one segment and node: truth states a, b and their solved measurements.
struct Pair {
  NavState a, b;
  SlvMeasurement ma, mb;
  Pair(double a_px, std::mt19937& rng, double height = 2.5, double step = 0.08) {
    a.t = kTa;
    a.C_bw = dcm_from_euler(2.0 * kDegToRad, -3.0 * kDegToRad, 25.0 * kDegToRad);
    a.p_w = Vec3(0.3, 0.2, height);
    b.t = kTb;
    b.C_bw = dcm_from_euler(2.3 * kDegToRad, -2.8 * kDegToRad, 25.6 * kDegToRad);
    b.p_w = a.p_w + Vec3(step, 0.02, -0.01);
    FrameRenderer r;
    cross_light::FrameFeatures fa, fb;
    // Frame b keeps frame a's segment and node (keep_segment); the pair is formed from the image track alone, and
    // the forward model's truth confirms that both frames show one line and node.
    ok = r.measure(a.C_bw, a.p_w, kTa, a_px, rng, ma, &fa) && r.measure(b.C_bw, b.p_w, kTb, a_px, rng, mb, &fb, true) &&
         mb.has_relative;
    if (ok) {
      EXPECT_NE(ma.track, 0u);
      EXPECT_EQ(mb.track, ma.track);
      EXPECT_EQ(fb.segment, fa.segment);
    }
  }
  bool ok = false;  ///< both frames solved, on one track (one segment and node)
};

/// Frame a (a clone request) at state a_est, then frame b at b_pred; returns b's Linearization.
Linearization run_pair(RelativePoseCloneModel& model, const Pair& p, const NavState& a_est, const NavState& b_pred) {
  Linearization lin_a, lin_b;
  EXPECT_EQ(model.linearize(Sample(p.ma), a_est, lin_a), Outcome::kOk);
  EXPECT_EQ(lin_a.dim, 0);
  EXPECT_TRUE(lin_a.clone_after_update);
  EXPECT_EQ(model.last_kind(), RelativePoseCloneModel::Kind::kCloneOnly);
  model.on_corrected(Sample(p.ma), a_est, UpdateResult{});
  EXPECT_EQ(model.linearize(Sample(p.mb), b_pred, lin_b), Outcome::kOk);
  EXPECT_EQ(model.last_kind(), RelativePoseCloneModel::Kind::kPair);
  model.on_corrected(Sample(p.mb), b_pred, UpdateResult{});
  EXPECT_EQ(lin_b.dim, kPairRows);
  EXPECT_TRUE(lin_b.uses_clone);
  EXPECT_FALSE(lin_b.clone_after_update);
  return lin_b;
}

Eigen::Matrix<double, kPairRows, 1> rows_of(const Linearization& lin) { return lin.z.head<kPairRows>(); }

TEST(RelativePoseClone, NoiseFreePairAtTheTruthGivesZeroRowsAndThePixelNoise) {
  std::mt19937 rng(11);
  const Pair p(0.0, rng);
  ASSERT_TRUE(p.ok);
  RelativePoseCloneModel model = configured();
  const Linearization lin = run_pair(model, p, p.a, p.b);
  EXPECT_LT(rows_of(lin).norm(), 1e-8);  // px
  const Eigen::Matrix<double, kPairRows, kPairRows> R = lin.R.topLeftCorner<kPairRows, kPairRows>();
  EXPECT_TRUE((R - (0.25 / 3.0) * Eigen::Matrix<double, kPairRows, kPairRows>::Identity()).isZero(0.0));
  // The next frame opens a new pair (disjoint pairs): a clone request again.
  Linearization next;
  SlvMeasurement mc = p.mb;
  mc.t = kTb + 100'000'000;
  mc.t_prev = kTb;
  ASSERT_EQ(model.linearize(Sample(mc), p.b, next), Outcome::kOk);
  EXPECT_EQ(next.dim, 0);
  EXPECT_TRUE(next.clone_after_update);
}

// Each epoch's state error moves the rows by H dx_b + H_clone dx_a to second order. Moving the anchor's state also
// moves the floor line the model estimates from it, so this holds only if the line is projected out.
TEST(RelativePoseClone, HAndHCloneAreTheRowsFirstOrderChangeAtBothEpochs) {
  std::mt19937 rng(12);
  const Pair p(0.0, rng);
  ASSERT_TRUE(p.ok);
  RelativePoseCloneModel model = configured();
  const Linearization at_truth = run_pair(model, p, p.a, p.b);
  Eigen::Matrix<double, 6, 1> da, db;
  da << 0.002, -0.001, 0.004, 0.02, -0.01, 0.015;
  db << -0.001, 0.002, -0.003, -0.015, 0.02, -0.01;
  Eigen::Matrix<double, kPairRows, 6> H_b, H_a;
  H_b << at_truth.H.block<kPairRows, 3>(0, err::kAtt), at_truth.H.block<kPairRows, 3>(0, err::kPos);
  H_a = at_truth.H_clone.topRows<kPairRows>();
  // The remainder |rows - H dx| of a correct H is second order: relative to |H dx| it halves when dx is halved
  // (a wrong H leaves a first-order remainder, whose relative size stays).
  auto remainder = [&](bool epoch_a, double scale) {
    const Eigen::Matrix<double, 6, 1> d = scale * (epoch_a ? da : db);
    const NavState a_est = epoch_a ? with_error(p.a, d.head<3>(), d.tail<3>()) : p.a;
    const NavState b_pred = epoch_a ? p.b : with_error(p.b, d.head<3>(), d.tail<3>());
    RelativePoseCloneModel m = configured();
    const Linearization moved = run_pair(m, p, a_est, b_pred);
    const Eigen::Matrix<double, kPairRows, 1> expect = (epoch_a ? H_a : H_b) * d;
    EXPECT_GT(expect.norm(), 1.0) << epoch_a;  // px
    return (rows_of(moved) - expect).norm() / expect.norm();
  };
  for (bool epoch_a : {false, true}) {
    const double full = remainder(epoch_a, 1.0), half = remainder(epoch_a, 0.5);
    EXPECT_LT(full, 0.05) << epoch_a;
    EXPECT_LT(half, 0.6 * full) << epoch_a;  // relative remainder: ~0.5x for second order, ~1x for first
  }
  // A rigid motion of both epochs along the floor (a turn by theta about the vertical through a's position and a
  // shift t) is the same as moving the floor line the other way: the rows must not see it (the segment's place on
  // the floor is not known to this model), while each epoch alone sees it well.
  const double theta = 0.004;
  const Vec3 t(0.03, -0.02, 0.0);
  Eigen::Matrix<double, 6, 1> common_a, common_b;
  common_a << 0.0, 0.0, theta, t;
  common_b << 0.0, 0.0, theta, t + theta * Vec3::UnitZ().cross(p.b.p_w - p.a.p_w);
  const Eigen::Matrix<double, kPairRows, 1> seen = H_a * common_a + H_b * common_b;
  EXPECT_GT((H_b * common_b).norm(), 5.0);
  EXPECT_LT(seen.norm(), 1e-6 * (H_b * common_b).norm());
}

TEST(RelativePoseClone, FrameThatDoesNotPairUsesTheOpenFrameAloneAndOpensTheNext) {
  std::mt19937 rng(13);
  const Pair p(0.0, rng);
  ASSERT_TRUE(p.ok);
  RelativePoseCloneModel model = configured();
  Linearization lin;
  ASSERT_EQ(model.linearize(Sample(p.ma), p.a, lin), Outcome::kOk);
  model.on_corrected(Sample(p.ma), p.a, UpdateResult{});
  SlvMeasurement other = p.mb;
  other.has_relative = false;  // another segment, or a gap
  ASSERT_EQ(model.linearize(Sample(other), p.b, lin), Outcome::kOk);
  EXPECT_EQ(model.last_kind(), RelativePoseCloneModel::Kind::kSingle);
  EXPECT_EQ(lin.dim, kSingleRows);
  EXPECT_TRUE(lin.uses_clone);
  EXPECT_TRUE(lin.clone_after_update);
  EXPECT_LT(lin.H.topRows<kSingleRows>().norm(), 1e-15);  // frame a's rows: the clone only
  EXPECT_LT(lin.z.head<kSingleRows>().norm(), 1e-8);
  // Frame a's rows see its tilt and height, not its heading or horizontal position (the line is unknown).
  const Eigen::Matrix<double, kSingleRows, 6> H_a = lin.H_clone.topRows<kSingleRows>();
  EXPECT_LT(H_a.col(2).norm() + H_a.col(3).norm() + H_a.col(4).norm(), 1e-3 * H_a.norm());
  EXPECT_GT(H_a.col(5).norm(), 1.0);
  model.on_corrected(Sample(other), p.b, UpdateResult{});
  // The unpaired frame is now the open frame of the next pair.
  SlvMeasurement next = p.mb;
  next.t = kTb + 100'000'000;
  next.t_prev = kTb;
  ASSERT_EQ(model.linearize(Sample(next), p.b, lin), Outcome::kOk);
  EXPECT_EQ(model.last_kind(), RelativePoseCloneModel::Kind::kPair);
  EXPECT_EQ(lin.dim, kPairRows);
}

TEST(RelativePoseClone, ZeroLengthIntervalReducesToAPlainUpdate) {
  std::mt19937 rng(14);
  const Pair p(0.5, rng);
  ASSERT_TRUE(p.ok);
  const NavState x = with_error(p.a, Vec3(0.004, -0.003, 0.01), Vec3(0.03, -0.02, 0.01));
  const NavState xb = with_error(p.b, Vec3(0.004, -0.003, 0.01), Vec3(0.03, -0.02, 0.01));
  RelativePoseCloneModel model = configured();
  const Linearization lin = run_pair(model, p, x, xb);
  Linearization plain = lin;
  plain.uses_clone = false;
  for (int c = 0; c < kCloneDim; ++c) plain.H.col(filters::kCloneIndex[c]) += lin.H_clone.col(c);
  // Same covariance in both filters; a clone taken now (no propagation between clone and update).
  ErrorMatrix P0 = ErrorMatrix::Identity() * 1e-6;
  P0.block<3, 3>(err::kPos, err::kPos) = Mat3::Identity() * 0.01;
  P0.block<3, 3>(err::kAtt, err::kAtt) = Mat3::Identity() * 1e-4;
  filters::ErrorStateFilter fc, fp;
  filters::FilterConfig cfg;
  cfg.gate_probability = 1.0;
  ASSERT_TRUE(fc.configure(cfg).is_ok());
  ASSERT_TRUE(fp.configure(cfg).is_ok());
  ASSERT_TRUE(fc.initialize(P0).is_ok());
  ASSERT_TRUE(fp.initialize(P0).is_ok());
  Linearization clone_only;  // a dim-0 linearisation: only the clone
  clone_only.clone_after_update = true;
  ErrorVector dx_c, dx_p;
  fc.update(clone_only, dx_c);
  const UpdateResult rc = fc.update(lin, dx_c);
  const UpdateResult rp = fp.update(plain, dx_p);
  ASSERT_TRUE(rc.accepted && rp.accepted);
  EXPECT_LT((dx_c - dx_p).norm(), 1e-12);
  EXPECT_LT((fc.covariance() - fp.covariance()).norm(), 1e-12);
  EXPECT_NEAR(rc.nis, rp.nis, 1e-9);
}

// R alone (both states at the truth, so P = 0): z^T R^-1 z of the 13 rows over noisy frames through the real
// solver, with the line estimated from frame a's noisy pixels. Its mean is 13 when R = sigma^2 I describes the rows,
// at 2.5 m and at 10 m alike (the pose-space rows' first-order R was off by two orders of magnitude at 10 m).
TEST(RelativePoseClone, PairRowsHaveTheNisOfTheirDimension) {
  for (double height : {2.5, 10.0}) {
    std::mt19937 rng(15);
    double sum = 0.0;
    int n = 0;
    for (int k = 0; k < 2000; ++k) {
      const Pair p(0.5, rng, height);
      if (!p.ok) continue;  // a noisy frame failed the solver's gates
      RelativePoseCloneModel model = configured();
      const Linearization lin = run_pair(model, p, p.a, p.b);
      sum += rows_of(lin).squaredNorm() / lin.R(0, 0);
      ++n;
    }
    const double mean = sum / n;
    // chi2(13) mean over n draws: sigma = sqrt(26 / n) ~ 0.11; 4 sigma plus the second-order part.
    std::printf("height %.1f m: mean NIS of R alone %.3f over %d pairs (dof 13)\n", height, mean, n);
    EXPECT_NEAR(mean, 13.0, 4.0 * std::sqrt(26.0 / n) + 0.1) << height;
  }
}

}  // namespace
}  // namespace slvnav::slv_models
