// relative_pose_paper against docs/math.md §5.5 (TV-D, poses of TV-C) and its epoch bookkeeping.
#include <slvnav_slv_models/relative_pose_paper.hpp>

#include <slvnav/testing.hpp>

#include <gtest/gtest.h>

namespace slvnav::slv_models {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;

constexpr Timestamp kT0 = 1'000'000'000, kT1 = 1'100'000'000;

struct TvD {
  NavState prev, truth_k, predicted;
  SlvMeasurement meas;
  Vec3 phi{0.2 * kDegToRad, -0.1 * kDegToRad, 0.5 * kDegToRad};
  Vec3 dP{0.03, -0.02, 0.05};
  TvD() {
    prev.t = kT0;
    prev.C_bw = dcm_from_euler(-3.0 * kDegToRad, 4.0 * kDegToRad, 30.0 * kDegToRad);
    prev.p_w = Vec3(0.37, 0.21, 2.5);
    truth_k.t = kT1;
    truth_k.C_bw = dcm_from_euler(-2.9 * kDegToRad, 3.8 * kDegToRad, 30.5 * kDegToRad);
    truth_k.p_w = Vec3(0.36, 0.18, 2.49);
    // INS at k with the TV-D errors: C_bw_est = Exp(phi) C_bw (docs/math.md §4 convention), p_est = p + dP.
    predicted = truth_k;
    predicted.C_bw = so3_exp(phi) * truth_k.C_bw;
    predicted.p_w = truth_k.p_w + dP;
    // Noise-free SLV relative motion (docs/math.md §2.7-2.8, camera at the body origin).
    meas.t = kT1;
    meas.track = 4;
    meas.has_relative = true;
    meas.t_prev = kT0;
    meas.R_rel_b = truth_k.C_bw.transpose() * prev.C_bw;
    meas.d_b = prev.C_bw.transpose() * (truth_k.p_w - prev.p_w);
    meas.height = 2.49;
    meas.height_prev = 2.5;
  }
  SlvMeasurement first_frame() const {
    SlvMeasurement m;
    m.t = kT0;
    m.track = meas.track;
    m.height = 2.5;
    return m;
  }
};

RelativePosePaperModel configured(bool frame_fix) {
  const Params p = params_from_yaml(kRelativePosePaperParams, frame_fix ? "frame_fix: true" : "frame_fix: false");
  RelativePosePaperModel model;
  EXPECT_TRUE(model.configure(p).is_ok());
  EXPECT_TRUE(model.start(RunContext{}).is_ok());
  return model;
}

// Runs the first epoch (no relative data) and the TV-D epoch.
bool run_tvd(RelativePosePaperModel& model, const TvD& tv, Linearization& lin, Outcome* reason) {
  Linearization unused;
  const Sample first = tv.first_frame();
  EXPECT_EQ(model.linearize(first, tv.prev, unused), Outcome::kNoRelative);
  model.on_corrected(first, tv.prev, UpdateResult{});
  *reason = model.linearize(Sample(tv.meas), tv.predicted, lin);
  return *reason == Outcome::kOk;
}

Eigen::Matrix<double, 18, 1> tvd_state(const TvD& tv) {
  ErrorVector x = ErrorVector::Zero();
  x.segment<3>(err::kAtt) = tv.phi;
  x.segment<3>(err::kPos) = tv.dP;
  return x;
}

TEST(RelativePosePaper, TvcInputsMatchPrintedValues) {
  const TvD tv;
  Mat3 R_b;
  R_b << 0.999956007, 0.008512869, 0.003938928, -0.0085174, 0.999963082, 0.001135004, -0.003929121, -0.001168503,
      0.999991598;
  EXPECT_LT((tv.meas.R_rel_b - R_b).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((tv.meas.d_b - Vec3(-0.022905054, -0.020343546, -0.012708211)).cwiseAbs().maxCoeff(), 1e-9);
  Mat3 C_ins;
  C_ins << 0.855394609, -0.517167053, 0.028953441, 0.514131865, 0.854515585, 0.073969857, -0.062995939,
      -0.04838753, 0.996840087;
  EXPECT_LT((tv.predicted.C_bw - C_ins).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(RelativePosePaper, TvdResidualsAndFrameFixedH) {
  const TvD tv;
  RelativePosePaperModel model = configured(true);
  Linearization lin;
  Outcome reason = Outcome::kOk;
  ASSERT_TRUE(run_tvd(model, tv, lin, &reason)) << outcome_name(reason);
  ASSERT_EQ(lin.dim, 6);
  const Vec3 z_r = lin.z.head<3>(), z_t = lin.z.segment<3>(3);
  EXPECT_LT((z_r - Vec3(0.000769409, -0.001859463, 0.004335518)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((z_t - Vec3(0.01245401, -0.034944979, 0.049231555)).cwiseAbs().maxCoeff(), 1e-8);
  // World-frame variant: C_bw_INS(k) z_r = 1/2 phi.
  const Vec3 z_r_w = tv.predicted.C_bw * z_r;
  EXPECT_LT((z_r_w - Vec3(0.001745329, -0.000872665, 0.004363323)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((z_r_w - 0.5 * tv.phi).norm(), 1e-12);
  // With the frame fix, H x reproduces z (exactly here: Exp(-phi) phi = phi, and the previous epoch is exact).
  const Linearization::Vector Hx = lin.H * tvd_state(tv);
  EXPECT_LT((Hx - lin.z).norm(), 1e-12);
  EXPECT_FALSE(lin.uses_clone);
  EXPECT_FALSE(lin.clone_after_update);
}

TEST(RelativePosePaper, PaperHalfIdentityGivesThePrintedWrongValue) {
  const TvD tv;
  RelativePosePaperModel model = configured(false);
  Linearization lin;
  Outcome reason = Outcome::kOk;
  ASSERT_TRUE(run_tvd(model, tv, lin, &reason));
  // The residual is the same; only H differs. The paper's 1/2 I predicts 1/2 phi, which is not z_r at 30 deg yaw.
  EXPECT_LT((lin.z.head<3>() - Vec3(0.000769409, -0.001859463, 0.004335518)).cwiseAbs().maxCoeff(), 1e-9);
  const Linearization::Vector Hx = lin.H * tvd_state(tv);
  EXPECT_LT((Hx.head<3>() - Vec3(0.001745329, -0.000872665, 0.004363323)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((Hx.head<3>() - lin.z.head<3>()).norm(), 1e-3);
  EXPECT_LT((Hx.segment<3>(3) - lin.z.segment<3>(3)).norm(), 1e-12);  // the translation block is right as printed
}

TEST(RelativePosePaper, HeightComesFromTheSlvAtPreviousEpoch) {
  TvD tv;
  tv.prev.p_w.z() = 3.7;  // a drifted INS height at k-1 must not matter: P'_{k-1} takes height_prev (§5.3)
  RelativePosePaperModel model = configured(true);
  Linearization lin;
  Outcome reason = Outcome::kOk;
  ASSERT_TRUE(run_tvd(model, tv, lin, &reason));
  EXPECT_LT((lin.z.segment<3>(3) - Vec3(0.01245401, -0.034944979, 0.049231555)).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(RelativePosePaper, NominalRIsThePapersRConverted) {
  const RelativePosePaperModel model = configured(true);
  const Linearization::Matrix& R = model.nominal_R();
  const double r0 = 0.5 * 0.3 * kDegToRad, r1 = 0.5 * 1.5 * kDegToRad;
  EXPECT_NEAR(R(0, 0), r0 * r0, 1e-20);
  EXPECT_NEAR(R(0, 0), 6.854e-6, 0.5e-9);  // TV-F's U_{k-1}
  EXPECT_NEAR(R(1, 1), r1 * r1, 1e-20);
  EXPECT_NEAR(R(2, 2), 1.71347e-4, 0.5e-9);
  EXPECT_NEAR(R(3, 3), 9e-6, 1e-20);
  EXPECT_NEAR(R(4, 4), 9e-6, 1e-20);
  EXPECT_NEAR(R(5, 5), 4.9e-5, 1e-20);
  EXPECT_EQ((R - Linearization::Matrix(R.diagonal().asDiagonal())).cwiseAbs().maxCoeff(), 0.0);
}

TEST(RelativePosePaper, EpochBookkeeping) {
  const TvD tv;
  Outcome reason = Outcome::kOk;
  Linearization lin;
  {  // no epoch remembered yet
    RelativePosePaperModel model = configured(true);
    EXPECT_EQ(model.linearize(Sample(tv.meas), tv.predicted, lin), Outcome::kNoPreviousEpoch);
  }
  {  // the solver's k-1 is not the epoch this model holds (a frame it never saw)
    RelativePosePaperModel model = configured(true);
    model.on_corrected(Sample(tv.first_frame()), tv.prev, UpdateResult{});
    SlvMeasurement m = tv.meas;
    m.t_prev = kT0 + 50'000'000;
    EXPECT_EQ(model.linearize(Sample(m), tv.predicted, lin), Outcome::kNoPreviousEpoch);
    // ... and the failed epoch becomes the new k-1, so the next frame pairs with it.
    SlvMeasurement next = tv.meas;
    next.t = kT1 + 100'000'000;
    next.t_prev = kT1;
    EXPECT_EQ(model.linearize(Sample(next), tv.predicted, lin), Outcome::kOk);
  }
  {  // same t_prev but another track (the solver would not pair them; the model checks it too)
    RelativePosePaperModel model = configured(true);
    model.on_corrected(Sample(tv.first_frame()), tv.prev, UpdateResult{});
    SlvMeasurement m = tv.meas;
    m.track = 5;
    EXPECT_EQ(model.linearize(Sample(m), tv.predicted, lin), Outcome::kTrackChanged);
    // ... and that epoch is the new k-1: the next frame of track 5 pairs with it.
    SlvMeasurement next = m;
    next.t = kT1 + 100'000'000;
    next.t_prev = kT1;
    EXPECT_EQ(model.linearize(Sample(next), tv.predicted, lin), Outcome::kOk);
  }
  {  // a frame the solver skipped: k pairs with the last valid epoch j when t_prev == j
    RelativePosePaperModel model = configured(true);
    model.on_corrected(Sample(tv.first_frame()), tv.prev, UpdateResult{});
    SlvMeasurement m = tv.meas;
    m.t = kT1 + 200'000'000;  // two frames later, t_prev still kT0
    EXPECT_EQ(model.linearize(Sample(m), tv.predicted, lin), Outcome::kOk);
  }
  {  // a gate-rejected update still moves k-1 to this epoch (corrected == predicted then)
    RelativePosePaperModel model = configured(true);
    ASSERT_TRUE(run_tvd(model, tv, lin, &reason));
    UpdateResult rejected;
    rejected.outcome = Outcome::kGate;
    model.on_corrected(Sample(tv.meas), tv.predicted, rejected);
    SlvMeasurement next = tv.meas;
    next.t = kT1 + 100'000'000;
    next.t_prev = kT1;
    next.R_rel_b = Mat3::Identity();
    next.d_b.setZero();
    next.height_prev = tv.predicted.p_w.z();
    EXPECT_EQ(model.linearize(Sample(next), tv.predicted, lin), Outcome::kOk);
    EXPECT_LT(lin.z.norm(), 1e-15);  // same state at both epochs, no motion measured
  }
  {  // other sample kinds are refused
    RelativePosePaperModel model = configured(true);
    EXPECT_EQ(model.linearize(Sample(ImuSample{}), tv.predicted, lin), Outcome::kWrongSample);
  }
}

TEST(RelativePosePaper, ZeroSigmaIsRefusedByTheDeclaration) {
  // R must be positive definite: every sigma is declared > 0, so the engine refuses a zero with its position.
  const std::string e = param_errors(kRelativePosePaperParams, "translation_sigma_mm: [3, 0, 7]");
  EXPECT_NE(e.find("translation_sigma_mm[1] = 0; violated constraint: translation_sigma_mm[1] > 0"), std::string::npos)
      << e;
  EXPECT_NE(param_errors(kRelativePosePaperParams, "rotation_sigma_deg: [0.3, 1.5, 0]"), "");
}

}  // namespace
}  // namespace slvnav::slv_models
