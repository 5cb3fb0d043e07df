// absolute_pose: H against central differences of the measurement function along every direction of the error state
// (with residuals from zero to 179 deg, where H differs from the identity), R from the configured sigmas, the rows
// option, and the sign of the whole loop: one update of the real filter fed back through the real INS brings a
// perturbed state back to the fix (a sign error in z or H doubles the error instead).
#include "support.hpp"

#include <slvnav_filters/error_state_filter.hpp>
#include <slvnav_ins/ins_propagator.hpp>

#include <gtest/gtest.h>

#include <cmath>

namespace slvnav::pose_aiding {
namespace {

using test::model_params;

/// The nominal state moved along error-state direction `i` by h, with the SDK's conventions (nav_state.hpp):
/// C_bw = Exp(phi) C_bw, v += dv, p += dP; the bias states shift the compensation (the fix cannot see them).
NavState perturbed(NavState x, int i, double h) {
  if (i < err::kVel) x.C_bw = so3_exp(h * Vec3::Unit(i)) * x.C_bw;
  else if (i < err::kPos) x.v_w(i - err::kVel) += h;
  else if (i < err::kGyroBias) x.p_w(i - err::kPos) += h;
  else if (i < err::kAccelMarkov) x.bias_gyro((i - err::kGyroBias) % 3) += h;
  else x.bias_accel(i - err::kAccelMarkov) += h;
  return x;
}

Linearization linearize(AbsolutePoseModel& m, const PoseSample& fix, const NavState& x) {
  Linearization lin;
  const Outcome outcome = m.linearize(fix, x, lin);
  EXPECT_EQ(outcome, Outcome::kOk) << outcome_name(outcome);
  return lin;
}

struct Case {
  NavState predicted;
  PoseSample fix;
};

/// A predicted state whose attitude differs from the fix by a rotation of `angle_deg` about a tilted axis.
Case make_case(double angle_deg) {
  Case c;
  c.fix.C_bw = dcm_from_euler(0.2, -0.4, 2.0);
  c.fix.p_w = Vec3(1.0, -2.0, 1.5);
  c.predicted.C_bw = so3_exp(angle_deg * kDegToRad * Vec3(0.48, -0.6, 0.64)) * c.fix.C_bw;
  c.predicted.p_w = c.fix.p_w + Vec3(0.02, -0.01, 0.03);
  c.predicted.v_w = Vec3(0.5, 0.1, -0.2);
  return c;
}

TEST(AbsolutePose, HMatchesCentralDifferencesOfTheMeasurementAlongEveryErrorState) {
  AbsolutePoseModel m;
  ASSERT_TRUE(m.configure(model_params(Vec3(0.1, 0.1, 0.2), Vec3(1, 1, 2))).is_ok());
  for (double angle : {0.0, 0.1, 5.0, 60.0, 120.0, 179.0}) {
    const Case c = make_case(angle);
    const Linearization lin = linearize(m, c.fix, c.predicted);
    ASSERT_EQ(lin.dim, 6);
    EXPECT_NEAR(lin.z.head<3>().norm() * kRadToDeg, angle, 1e-9) << angle;
    for (int i = 0; i < kErrorDim; ++i) {
      const double h = i < err::kVel ? 1e-6 : 1e-5;
      const Linearization plus = linearize(m, c.fix, perturbed(c.predicted, i, h));
      const Linearization minus = linearize(m, c.fix, perturbed(c.predicted, i, -h));
      const Eigen::Matrix<double, 6, 1> column = (plus.z.head<6>() - minus.z.head<6>()) / (2.0 * h);
      // Central differences: O(h^2) truncation and ~1e-16/h rounding, both far below 1e-7.
      EXPECT_LT((column - lin.H.block<6, 1>(0, i)).norm(), 1e-7) << "residual " << angle << " deg, state " << i;
    }
  }
}

TEST(AbsolutePose, TheAttitudeRowsNeedTheInverseLeftJacobianNotTheIdentity) {
  // At a 5 deg residual the identity would be wrong by 1/2 [z x] (~0.044): the difference test above can tell.
  const Case c = make_case(5.0);
  AbsolutePoseModel m;
  ASSERT_TRUE(m.configure(model_params(Vec3(0.1, 0.1, 0.1), Vec3(1, 1, 1))).is_ok());
  const Linearization lin = linearize(m, c.fix, c.predicted);
  EXPECT_GT((lin.H.block<3, 3>(0, err::kAtt) - Mat3::Identity()).norm(), 0.04);
  // And the closed form agrees with the series near zero and stays finite at pi.
  const Vec3 tiny(1e-5, -2e-5, 3e-5);
  EXPECT_LT((so3_left_jacobian_inverse(tiny) - (Mat3::Identity() - 0.5 * skew(tiny))).norm(), 1e-9);
  EXPECT_TRUE(so3_left_jacobian_inverse(Vec3(0, 0, kPi)).allFinite());
}

TEST(AbsolutePose, RIsTheConfiguredNoiseAndRowsSelectTheBlocks) {
  AbsolutePoseModel m;
  ASSERT_TRUE(m.configure(model_params(Vec3(0.1, 0.2, 0.3), Vec3(1, 2, 3))).is_ok());
  const Case c = make_case(0.0);
  const Linearization lin = linearize(m, c.fix, c.predicted);
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(lin.R(k, k), std::pow((k + 1) * 0.1 * kDegToRad, 2));
    EXPECT_DOUBLE_EQ(lin.R(3 + k, 3 + k), std::pow((k + 1) * 1e-3, 2));
  }
  EXPECT_EQ((lin.R.topLeftCorner<6, 6>() - Eigen::Matrix<double, 6, 6>(lin.R.topLeftCorner<6, 6>().diagonal().asDiagonal())).norm(), 0.0);
  EXPECT_FALSE(lin.uses_clone);
  EXPECT_FALSE(lin.clone_after_update);
  // z = predicted - measured.
  EXPECT_LT((lin.z.segment<3>(3) - Vec3(0.02, -0.01, 0.03)).norm(), 1e-15);

  AbsolutePoseModel pos;
  ASSERT_TRUE(pos.configure(model_params(Vec3(0, 0, 0), Vec3(1, 2, 3), "position")).is_ok());
  const Linearization p = linearize(pos, c.fix, c.predicted);
  ASSERT_EQ(p.dim, 3);
  EXPECT_EQ(Mat3(p.H.block<3, 3>(0, err::kPos)), Mat3::Identity());
  EXPECT_EQ(Mat3(p.H.block<3, 3>(0, err::kAtt)), Mat3::Zero());
  EXPECT_DOUBLE_EQ(p.R(2, 2), 9e-6);

  AbsolutePoseModel att;
  ASSERT_TRUE(att.configure(model_params(Vec3(0.1, 0.1, 0.1), Vec3(0, 0, 0), "attitude")).is_ok());
  const Linearization a = linearize(att, make_case(2.0).fix, make_case(2.0).predicted);
  ASSERT_EQ(a.dim, 3);
  EXPECT_EQ(Mat3(a.H.block<3, 3>(0, err::kPos)), Mat3::Zero());
  EXPECT_NEAR(a.z.head<3>().norm() * kRadToDeg, 2.0, 1e-9);
}

TEST(AbsolutePose, OneUpdateThroughTheRealFilterAndInsBringsTheStateBackToTheFix) {
  ins::InsErrorModel ins;
  const Status configured = ins.configure(ins::InsConfig{});
  ASSERT_TRUE(configured.is_ok()) << configured.message();
  const Case c = make_case(0.0);
  NavState x0 = c.predicted;
  const Vec3 phi0 = Vec3(0.3, -0.2, 0.5) * kDegToRad, dp0(0.05, -0.03, 0.02);
  x0.C_bw = so3_exp(phi0) * c.fix.C_bw;
  x0.p_w = c.fix.p_w + dp0;
  ASSERT_TRUE(ins.initialize(x0).is_ok());

  filters::ErrorStateFilter f;
  ASSERT_TRUE(f.configure(filters::FilterConfig{}).is_ok());
  ErrorMatrix P0 = ErrorMatrix::Identity() * 1e-6;
  P0.block<3, 3>(err::kAtt, err::kAtt) = Mat3::Identity() * std::pow(1.0 * kDegToRad, 2);
  P0.block<3, 3>(err::kPos, err::kPos) = Mat3::Identity() * 0.25;
  ASSERT_TRUE(f.initialize(P0).is_ok());

  AbsolutePoseModel m;
  ASSERT_TRUE(m.configure(model_params(Vec3(0.001, 0.001, 0.001), Vec3(0.01, 0.01, 0.01))).is_ok());
  const Linearization lin = linearize(m, c.fix, ins.state());
  ErrorVector dx;
  const UpdateResult r = f.update(lin, dx);
  ASSERT_TRUE(r.accepted) << outcome_name(r.outcome);
  ins.correct(dx);
  const double att_left = so3_log(ins.state().C_bw * c.fix.C_bw.transpose()).norm();
  const double pos_left = (ins.state().p_w - c.fix.p_w).norm();
  // R is 1e-6 of P on both blocks: what remains is ~1e-6 of the error; a wrong sign would leave twice the error.
  EXPECT_LT(att_left, 1e-4 * phi0.norm());
  EXPECT_LT(pos_left, 1e-4 * dp0.norm());
}

TEST(AbsolutePose, BadInputIsRefusedOrReported) {
  AbsolutePoseModel m;
  const Status zero_att = m.configure(model_params(Vec3(0.1, 0.0, 0.1), Vec3(1, 1, 1)));
  ASSERT_FALSE(zero_att.is_ok());
  EXPECT_NE(zero_att.message().find("attitude_sigma_deg: every entry must be > 0"), std::string::npos);
  const Status zero_pos = m.configure(model_params(Vec3(0.1, 0.1, 0.1), Vec3(1, 0, 1)));
  ASSERT_FALSE(zero_pos.is_ok());
  EXPECT_NE(zero_pos.message().find("position_sigma_mm: every entry must be > 0"), std::string::npos);
  ASSERT_TRUE(m.configure(model_params(Vec3(0.1, 0.1, 0.1), Vec3(1, 1, 1))).is_ok());
  Linearization lin;
  EXPECT_EQ(m.linearize(ImuSample{}, NavState{}, lin), Outcome::kWrongSample);
}

}  // namespace
}  // namespace slvnav::pose_aiding
