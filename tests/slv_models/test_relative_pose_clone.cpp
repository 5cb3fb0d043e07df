// relative_pose_clone: H and H_clone against finite differences at both epochs, the zero-length interval reducing
// to a plain update, and the decorrelation of the pair rows from frame a's rows (Monte Carlo through the solver).
#include <slvnav_slv_models/relative_pose_clone.hpp>
#include <slvnav_filters/error_state_filter.hpp>

#include "model_support.hpp"

#include <gtest/gtest.h>

namespace slvnav::slv_models {
namespace {

using cross_light::test::defaults;
using test::FrameRenderer;
using test::with_error;

constexpr Timestamp kTa = 1'000'000'000, kTb = 1'100'000'000;

/// `first_order`: R without conditioning (r_floor = r_inflation = 0), for the Monte Carlo checks of R itself.
RelativePoseCloneModel configured(bool decorrelate, bool first_order = false) {
  Params p = defaults(kRelativePoseCloneParams.items);
  p.set("decorrelate", decorrelate);
  if (first_order) {
    p.set("r_floor", 0.0);
    p.set("r_inflation", 0.0);
  }
  RelativePoseCloneModel model;
  EXPECT_TRUE(model.configure(p).is_ok());
  EXPECT_TRUE(model.start(RunContext{}).is_ok());
  return model;
}

struct Pair {
  NavState a, b;
  SlvMeasurement ma, mb;
  cross_light::SegmentPose pa, pb;
  explicit Pair(double a_px, unsigned seed = 11, double step = 0.08) {
    a.t = kTa;
    a.C_bw = dcm_from_euler(2.0 * kDegToRad, -3.0 * kDegToRad, 10.0 * kDegToRad);
    a.p_w = Vec3(0.3, 0.2, 2.5);
    b.t = kTb;
    b.C_bw = dcm_from_euler(2.3 * kDegToRad, -2.8 * kDegToRad, 10.6 * kDegToRad);
    b.p_w = a.p_w + Vec3(step, 0.02, -0.01);
    FrameRenderer r;
    std::mt19937 rng(seed);
    EXPECT_TRUE(r.measure(a.C_bw, a.p_w, kTa, a_px, rng, ma));
    EXPECT_TRUE(r.measure(b.C_bw, b.p_w, kTb, a_px, rng, mb, nullptr, &ma.segment));
    EXPECT_TRUE(mb.has_relative);
    for (auto [m, p] : {std::pair{&ma, &pa}, std::pair{&mb, &pb}}) {
      p->R_oc = m->R_oc;
      p->T_oc = m->T_oc;
      p->height = m->height;
    }
  }
};

// Runs frame a (3 absolute rows + clone) then frame b; returns b's Linearization.
Linearization run_pair(RelativePoseCloneModel& model, const Pair& p, const NavState& a_est, const NavState& b_pred) {
  Linearization lin_a, lin_b;
  const char* reason = "";
  EXPECT_TRUE(model.linearize(Sample(p.ma), a_est, lin_a, &reason));
  EXPECT_EQ(lin_a.dim, 3);
  EXPECT_TRUE(lin_a.clone_after_update);
  model.on_corrected(Sample(p.ma), a_est, UpdateResult{});
  EXPECT_TRUE(model.linearize(Sample(p.mb), b_pred, lin_b, &reason));
  EXPECT_EQ(lin_b.dim, 6);
  EXPECT_TRUE(lin_b.uses_clone);
  EXPECT_FALSE(lin_b.clone_after_update);
  EXPECT_TRUE(model.last_was_pair());
  return lin_b;
}

// H is the first-order expansion in the error states about the current residual; Log's Jacobian and the measured
// (not nominal) floor normal make it differ from the exact derivative by O(|z|), so noise-free frames are used and
// the tolerance is |z| (the residual here is the state errors only, ~0.01).
TEST(RelativePoseClone, HAndHCloneMatchFiniteDifferencesAtBothEpochs) {
  const Pair p(0.0);
  RelativePoseCloneModel model = configured(false);
  const NavState a_est = with_error(p.a, Vec3(0.004, -0.003, 0.01), Vec3(0.03, -0.02, 0.01));
  const NavState b_pred = with_error(p.b, Vec3(0.005, -0.002, 0.012), Vec3(0.05, -0.01, 0.02));
  const Linearization lin = run_pair(model, p, a_est, b_pred);
  const double h = 1e-6;
  for (int j = 0; j < 6; ++j) {
    Vec3 dphi = Vec3::Zero(), dp = Vec3::Zero();
    (j < 3 ? dphi : dp)(j % 3) = h;
    const Vec6 db = (model.pair_rows(p.pa, p.pb, a_est, with_error(b_pred, dphi, dp)) -
                     model.pair_rows(p.pa, p.pb, a_est, with_error(b_pred, -dphi, -dp))) / (2 * h);
    const Vec6 da = (model.pair_rows(p.pa, p.pb, with_error(a_est, dphi, dp), b_pred) -
                     model.pair_rows(p.pa, p.pb, with_error(a_est, -dphi, -dp), b_pred)) / (2 * h);
    const int state = j < 3 ? err::kAtt + j : err::kPos + j - 3;
    const double tol = lin.z.head<6>().norm();
    EXPECT_LT((db - lin.H.col(state).head<6>()).norm(), tol) << "epoch b, state " << state;
    EXPECT_LT((da - lin.H_clone.col(j).head<6>()).norm(), tol) << "epoch a (clone), state " << j;
  }
  // The attitude coupling of the translation rows is the [dp x] term (about 0.08 m here): present and checked.
  EXPECT_GT((lin.H_clone.block<2, 3>(3, 0).norm()), 0.05);
}

TEST(RelativePoseClone, AbsoluteRowsMatchFiniteDifferences) {
  const Pair p(0.0);
  RelativePoseCloneModel model = configured(true);
  const NavState x = with_error(p.a, Vec3(0.004, -0.003, 0.01), Vec3(0.03, -0.02, 0.01));
  Linearization lin;
  const char* reason = "";
  ASSERT_TRUE(model.linearize(Sample(p.ma), x, lin, &reason));
  const double h = 1e-6;
  for (int j = 0; j < 6; ++j) {
    Vec3 dphi = Vec3::Zero(), dp = Vec3::Zero();
    (j < 3 ? dphi : dp)(j % 3) = h;
    const Vec3 d = (model.absolute_rows(p.pa.R_oc, p.pa.height, with_error(x, dphi, dp)) -
                    model.absolute_rows(p.pa.R_oc, p.pa.height, with_error(x, -dphi, -dp))) / (2 * h);
    const int state = j < 3 ? err::kAtt + j : err::kPos + j - 3;
    EXPECT_LT((d - lin.H.col(state).head<3>()).norm(), lin.z.head<3>().norm()) << state;
  }
}

// Zero-length interval: b is the same pose as a (same frame solved twice). The relative rows then carry no state
// information (H + H_clone scattered into the [phi, dP] columns is zero except the absolute height row), and the
// cloned 24-state update equals a plain 18-state update with that scattered H.
TEST(RelativePoseClone, ZeroLengthIntervalReducesToAPlainUpdate) {
  const Pair p(0.5, 11, 0.0);
  for (bool decorrelate : {false, true}) {
    RelativePoseCloneModel model = configured(decorrelate);
    // b's frame re-solved at a's pose: the same truth pose, noisy pixels of its own.
    Pair q(0.5, 11, 0.0);
    q.b = q.a;
    q.b.t = kTb;
    FrameRenderer r;
    std::mt19937 rng(12);
    ASSERT_TRUE(r.measure(q.a.C_bw, q.a.p_w, kTa, 0.5, rng, q.ma));
    ASSERT_TRUE(r.measure(q.a.C_bw, q.a.p_w, kTb, 0.5, rng, q.mb, nullptr, &q.ma.segment));
    const NavState x = with_error(q.a, Vec3(0.004, -0.003, 0.01), Vec3(0.03, -0.02, 0.01));
    NavState xb = x;
    xb.t = kTb;
    const Linearization lin = run_pair(model, q, x, xb);
    Linearization plain = lin;
    plain.uses_clone = false;
    for (int c = 0; c < kCloneDim; ++c) plain.H.col(filters::kCloneIndex[c]) += lin.H_clone.col(c);
    if (!decorrelate) {
      EXPECT_LT(plain.H.topRows<5>().norm(), 1e-12);
      EXPECT_DOUBLE_EQ(plain.H(5, err::kPos + 2), 1.0);
    }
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
    EXPECT_LT((dx_c - dx_p).norm(), 1e-12) << decorrelate;
    EXPECT_LT((fc.covariance() - fp.covariance()).norm(), 1e-12) << decorrelate;
    EXPECT_NEAR(rc.nis, rp.nis, 1e-9);
  }
}

// The MA(1) handling: frame a's noise enters a's 3 absolute rows and b's pair rows. Over noise draws through the
// real solver, the cross-covariance between the two residual noises is clearly non-zero without decorrelation and
// vanishes with it, and the pair rows' scatter matches their R.
TEST(RelativePoseClone, DecorrelatedPairRowsAreUncorrelatedWithFrameA) {
  const Pair truth_pair(0.0);
  RelativePoseCloneModel raw = configured(false, true), dec = configured(true, true);
  const int n = 3000;
  Eigen::Matrix<double, 6, 3> cross_raw = Eigen::Matrix<double, 6, 3>::Zero(), cross_dec = cross_raw;
  Eigen::Matrix<double, 6, 1> var_dec = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 3, 1> var_a = Eigen::Matrix<double, 3, 1>::Zero();
  Linearization lin_dec_ref;
  FrameRenderer r;
  std::mt19937 rng(99);
  for (int k = 0; k < n; ++k) {
    Pair p(0.0);
    r.solver.reset();
    ASSERT_TRUE(r.measure(p.a.C_bw, p.a.p_w, kTa, 0.5, rng, p.ma));
    ASSERT_TRUE(r.measure(p.b.C_bw, p.b.p_w, kTb, 0.5, rng, p.mb, nullptr, &p.ma.segment));
    Linearization la, lb_raw, lb_dec;
    const char* reason = "";
    // States exact: the residuals are pure noise.
    ASSERT_TRUE(raw.linearize(Sample(p.ma), p.a, la, &reason));
    raw.on_corrected(Sample(p.ma), p.a, UpdateResult{});
    ASSERT_TRUE(raw.linearize(Sample(p.mb), p.b, lb_raw, &reason));
    Linearization tmp;
    ASSERT_TRUE(dec.linearize(Sample(p.ma), p.a, tmp, &reason));
    dec.on_corrected(Sample(p.ma), p.a, UpdateResult{});
    ASSERT_TRUE(dec.linearize(Sample(p.mb), p.b, lb_dec, &reason));
    const Vec3 wa = la.z.head<3>();
    cross_raw += lb_raw.z.head<6>() * wa.transpose();
    cross_dec += lb_dec.z.head<6>() * wa.transpose();
    var_dec += lb_dec.z.head<6>().cwiseProduct(lb_dec.z.head<6>());
    var_a += wa.cwiseProduct(wa);
    if (k == 0) lin_dec_ref = lb_dec;
  }
  cross_raw /= n;
  cross_dec /= n;
  var_dec /= n;
  var_a /= n;
  // Correlation coefficients.
  double max_raw = 0.0, max_dec = 0.0;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double s = std::sqrt(var_dec(i) * var_a(j));
      max_dec = std::max(max_dec, std::abs(cross_dec(i, j)) / s);
      max_raw = std::max(max_raw, std::abs(cross_raw(i, j)) / s);
    }
  }
  std::printf("max |corr| with frame a's rows: raw %.3f, decorrelated %.3f\n", max_raw, max_dec);
  EXPECT_GT(max_raw, 0.3);
  EXPECT_LT(max_dec, 0.1);  // 3000 draws: sampling sd ~ 0.018
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(var_dec(i) / lin_dec_ref.R(i, i), 1.0, 0.25) << "channel " << i;
  }
}

}  // namespace
}  // namespace slvnav::slv_models
