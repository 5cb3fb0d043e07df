// The ins_error_model propagator: mechanization accuracy, F against finite differences of the nonlinear
// mechanization, the accumulated transition against a fine Van Loan reference, feedback sign, configuration.
#include "ins_test_util.hpp"

#include <slvnav_ins/error_model.hpp>
#include <slvnav_ins/ins_propagator.hpp>
#include <slvnav_ins/params.hpp>

#include <slvnav/testing.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <map>
#include <set>

namespace slvnav::ins {
namespace {

using test::AnalyticTrajectory;
using test::expm_taylor;
using test::manoeuvre_imu;
using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;

using ImuFn = std::function<ImuSample(double)>;

InsErrorModel make_ins(const InsConfig& c, const NavState& x0) {
  InsErrorModel ins;
  EXPECT_TRUE(ins.configure(c).is_ok());
  EXPECT_TRUE(ins.initialize(x0).is_ok());
  return ins;
}

// Runs `steps` IMU intervals of length dt starting at t0 (seconds) with readings imu(t).
void run(InsErrorModel& ins, const ImuFn& imu, double t0, double dt, int steps) {
  ImuSample a = imu(t0);
  for (int k = 1; k <= steps; ++k) {
    const ImuSample b = imu(t0 + k * dt);
    ins.propagate(a, b);
    a = b;
  }
}

struct Errors {
  double att, vel, pos;
};
Errors errors(const NavState& est, const NavState& truth) {
  return {so3_log(est.C_bw * truth.C_bw.transpose()).norm(), (est.v_w - truth.v_w).norm(),
          (est.p_w - truth.p_w).norm()};
}

// ---------------------------------------------------------------------------------------------------------------
// Mechanization

TEST(InsMechanization, AnalyticTrajectoryAccuracyAndOrder) {
  AnalyticTrajectory traj;
  traj.omega_ie_w = earth::rotation_rate_enu(traj.latitude);
  // The analytic body rate formula against a finite difference of C_bw (the test's own truth must be right).
  for (double t : {0.3, 4.1, 9.7}) {
    const double h = 1e-5;
    const Mat3 dC = (traj.C_bw(t + h) - traj.C_bw(t - h)) / (2 * h);
    const Mat3 W = traj.C_bw(t).transpose() * dC;
    EXPECT_LT((Vec3(W(2, 1), W(0, 2), W(1, 0)) - traj.omega_wb_b(t)).norm(), 1e-8);
  }
  InsConfig c;  // earth rate on, normal gravity at L = 20 deg, 10 m
  const double duration = 20.0;
  Errors e[2];
  const double dts[2] = {0.02, 0.01};
  for (int i = 0; i < 2; ++i) {
    InsErrorModel ins = make_ins(c, traj.state(0.0));
    run(ins, [&](double t) { return traj.imu(t); }, 0.0, dts[i], static_cast<int>(std::lround(duration / dts[i])));
    e[i] = errors(ins.state(), traj.state(duration));
  }
  // 50 Hz over 20 s of a manoeuvre with 0.5 rad/s turns: the readings' linear interpolation dominates.
  // Against the analytic truth the error is set by the engine's input model (readings linear between samples):
  // its mean rate error over a step is -T^2 omega''/12, about 7e-6 rad/s here at 50 Hz, oscillating. Bounds:
  EXPECT_LT(e[0].att, 1e-5);
  EXPECT_LT(e[0].vel, 5e-4);
  EXPECT_LT(e[0].pos, 5e-3);
  // and the error is second order in the step (input-model limited): halving the step quarters it.
  EXPECT_GT(e[0].att / e[1].att, 3.5) << e[0].att << " " << e[1].att;
  EXPECT_GT(e[0].vel / e[1].vel, 3.5) << e[0].vel << " " << e[1].vel;
  EXPECT_GT(e[0].pos / e[1].pos, 3.5) << e[0].pos << " " << e[1].pos;
}

TEST(InsMechanization, IntegrationSchemeIsFourthOrderOnInterpolatedReadings) {
  // The scheme's own error: the same readings, linearly interpolated as the engine defines them, integrated by
  // the reference with 64 substeps per interval. Fourth order: halving the step divides it by about 16 (a third-
  // order scheme would give 8, the Coriolis term done by the trapezoid rule brought position down to 7).
  AnalyticTrajectory traj;
  traj.omega_ie_w = earth::rotation_rate_enu(traj.latitude);
  InsConfig c;
  const MechanizationConfig mech = c.mechanization();
  const double duration = 10.0;
  Errors e[2];
  const double dts[2] = {0.04, 0.02};
  for (int i = 0; i < 2; ++i) {
    const double dt = dts[i];
    const int steps = static_cast<int>(std::lround(duration / dt));
    InsErrorModel ins = make_ins(c, traj.state(0.0));
    run(ins, [&](double t) { return traj.imu(t); }, 0.0, dt, steps);
    NavState x = traj.state(0.0);
    const int sub = 64;
    for (int k = 0; k < steps; ++k) {
      const ImuSample a = traj.imu(k * dt), b = traj.imu((k + 1) * dt);
      for (int j = 0; j < sub; ++j) {
        const auto lerp = [&](int m) {
          const double s = static_cast<double>(m) / sub;
          ImuSample r;
          r.t = a.t + static_cast<Timestamp>(std::llround(s * static_cast<double>(b.t - a.t)));
          r.gyro = (1 - s) * a.gyro + s * b.gyro;
          r.accel = (1 - s) * a.accel + s * b.accel;
          return r;
        };
        StepLinearization lin;
        strapdown_step(mech, lerp(j), lerp(j + 1), x, lin);
      }
    }
    e[i] = errors(ins.state(), x);
  }
  std::printf("scheme error 10 s: 25 Hz att %.3g vel %.3g pos %.3g; 50 Hz att %.3g vel %.3g pos %.3g\n", e[0].att,
              e[0].vel, e[0].pos, e[1].att, e[1].vel, e[1].pos);
  EXPECT_GT(e[0].att / e[1].att, 12.0);
  EXPECT_GT(e[0].vel / e[1].vel, 12.0);
  EXPECT_GT(e[0].pos / e[1].pos, 12.0);
  // Regression bounds at 50 Hz over 10 s (measured 4e-11 rad, 5e-10 m/s, 3e-9 m).
  EXPECT_LT(e[1].att, 1e-10);
  EXPECT_LT(e[1].vel, 2e-9);
  EXPECT_LT(e[1].pos, 1e-8);
}

// A body at rest measures f_b = C_wb (-g_w) and omega_b = C_wb omega_ie; integrating it must stay at rest.
void stationary_drift(bool earth_rate, Errors& out) {
  InsConfig c;
  c.earth_rate = earth_rate;
  const MechanizationConfig mech = c.mechanization();
  NavState x0;
  x0.C_bw = dcm_from_euler(-3.0 * kDegToRad, 4.0 * kDegToRad, 30.0 * kDegToRad);
  const Mat3 C_wb = x0.C_bw.transpose();
  const Vec3 f_b = C_wb * (-mech.gravity_w(0.0));
  const Vec3 omega_b = C_wb * mech.omega_ie_w;
  InsErrorModel ins = make_ins(c, x0);
  run(ins, [&](double t) { return ImuSample{from_seconds(t), omega_b, f_b}; }, 0.0, 0.02, 15000);
  EXPECT_EQ(ins.state().t, from_seconds(300.0));
  out = errors(ins.state(), x0);
}

TEST(InsMechanization, StationaryWithEarthRateDoesNotDrift) {
  Errors e;
  stationary_drift(true, e);
  // Only rounding remains (15000 steps); 1 mm/s of velocity error would mean an inconsistent Earth model.
  EXPECT_LT(e.att, 1e-11);
  EXPECT_LT(e.vel, 1e-9);
  EXPECT_LT(e.pos, 1e-7);
}

TEST(InsMechanization, StationaryWithoutEarthRateDoesNotDrift) {
  Errors e;
  stationary_drift(false, e);
  EXPECT_LT(e.att, 1e-11);
  EXPECT_LT(e.vel, 1e-9);
  EXPECT_LT(e.pos, 1e-7);
}

TEST(InsMechanization, ATiltedGravityIsFollowedAndIgnoringItDrifts) {
  // A motion-capture world frame leaning 0.22 deg against gravity: a body at rest in it measures the tilted
  // gravity. With gravity_tilt set the INS stays at rest; with the level default it slides ~0.2 m in 5 s.
  InsConfig tilted;
  tilted.earth_rate = false;
  tilted.gravity_tilt = Vec2(0.22, -0.05) * kDegToRad;
  const MechanizationConfig mech = tilted.mechanization();
  EXPECT_NEAR(mech.up_w.norm(), 1.0, 1e-15);
  EXPECT_NEAR(std::atan2(mech.up_w.x(), mech.up_w.z()), 0.22 * kDegToRad, 1e-15);
  EXPECT_NEAR(std::atan2(mech.up_w.y(), mech.up_w.z()), -0.05 * kDegToRad, 1e-15);
  NavState x0;
  x0.C_bw = dcm_from_euler(2.0 * kDegToRad, -1.0 * kDegToRad, 80.0 * kDegToRad);
  const Vec3 f_b = x0.C_bw.transpose() * (-mech.gravity_w(0.0));
  const auto imu = [&](double t) { return ImuSample{from_seconds(t), Vec3::Zero(), f_b}; };
  InsErrorModel follows = make_ins(tilted, x0);
  run(follows, imu, 0.0, 0.005, 1000);
  EXPECT_LT(errors(follows.state(), x0).pos, 1e-9);
  InsConfig level = tilted;
  level.gravity_tilt = Vec2::Zero();
  InsErrorModel slides = make_ins(level, x0);
  run(slides, imu, 0.0, 0.005, 1000);
  const double expected = 0.5 * 9.78 * std::sin(0.2256 * kDegToRad) * 25.0;  // 0.5 g sin(tilt) t^2
  EXPECT_NEAR(errors(slides.state(), x0).pos, expected, 0.01 * expected);
}

TEST(InsMechanization, EarthRateMismatchIsVisible) {
  // The same stationary readings (which contain Earth rate) integrated with earth_rate off must drift: the
  // consistency rule of docs/math.md §4 matters, and the stationary tests above are not vacuous.
  InsConfig c;
  const MechanizationConfig mech = c.mechanization();
  NavState x0;
  const Vec3 f_b = -mech.gravity_w(0.0);
  const Vec3 omega_b = mech.omega_ie_w;
  c.earth_rate = false;
  InsErrorModel ins = make_ins(c, x0);
  run(ins, [&](double t) { return ImuSample{from_seconds(t), omega_b, f_b}; }, 0.0, 0.02, 3000);
  EXPECT_GT(errors(ins.state(), x0).att, 60.0 * mech.omega_ie_w.norm() * 0.9);  // about Omega * 60 s
}

// ---------------------------------------------------------------------------------------------------------------
// F against finite differences of the nonlinear mechanization

struct Perturbed {
  ErrorVector dx0;
  Eigen::Matrix<double, 9, 1> dx_end;  // [phi dv dP] of the perturbed run relative to the nominal one
};

Eigen::Matrix<double, 9, 1> perturbed_run(const InsConfig& c, const NavState& x0, const ErrorVector& dx0,
                                          double dt, int steps) {
  // The perturbed state is the "estimate" whose error is dx0 with respect to the nominal "truth": attitude per the
  // phi convention, velocity and position offsets, and residual sensor biases (readings exceed the truth by eps_b +
  // eps_r(t) and nabla(t), the Markov parts decaying as the error model says).
  NavState xp = x0;
  xp.C_bw = so3_exp(dx0.segment<3>(err::kAtt)) * x0.C_bw;
  xp.v_w += dx0.segment<3>(err::kVel);
  xp.p_w += dx0.segment<3>(err::kPos);
  InsErrorModel nominal = make_ins(c, x0);
  InsErrorModel perturbed = make_ins(c, xp);
  const ImuFn imu = manoeuvre_imu;
  const ImuFn imu_p = [&](double t) {
    ImuSample s = manoeuvre_imu(t);
    s.gyro += dx0.segment<3>(err::kGyroBias) + std::exp(-t / c.gyro_markov_tau) * dx0.segment<3>(err::kGyroMarkov);
    s.accel += std::exp(-t / c.accel_markov_tau) * dx0.segment<3>(err::kAccelMarkov);
    return s;
  };
  run(nominal, imu, 0.0, dt, steps);
  run(perturbed, imu_p, 0.0, dt, steps);
  Eigen::Matrix<double, 9, 1> d;
  d.segment<3>(0) = so3_log(perturbed.state().C_bw * nominal.state().C_bw.transpose());
  d.segment<3>(3) = perturbed.state().v_w - nominal.state().v_w;
  d.segment<3>(6) = perturbed.state().p_w - nominal.state().p_w;
  return d;
}

TEST(InsErrorModelLinearisation, PhiMatchesFiniteDifferencesOfMechanization) {
  InsConfig c;
  c.gravity_height_coupling = true;  // F then models every term the mechanization has
  c.gyro_markov_tau = 20.0;          // short correlation times exercise F_M within the run
  c.accel_markov_tau = 30.0;
  NavState x0;
  x0.C_bw = dcm_from_euler(0.1, -0.05, 0.7);
  x0.v_w = Vec3(1.0, -0.5, 0.2);
  x0.p_w = Vec3(0.3, 0.2, 2.0);
  ErrorVector dx0;
  dx0 << 2e-4, -3e-4, 5e-4,  // phi, rad
      0.02, -0.01, 0.015,     // dv, m/s
      0.05, -0.04, 0.03,      // dP, m
      2e-5, -1e-5, 3e-5,      // eps_b, rad/s (about 4 deg/h)
      -1.5e-5, 2e-5, 1e-5,    // eps_r
      2e-3, -3e-3, 1e-3;      // nabla, m/s^2
  const double dt = 0.01, duration = 10.0;
  const int steps = static_cast<int>(duration / dt);

  InsErrorModel nominal = make_ins(c, x0);
  run(nominal, manoeuvre_imu, 0.0, dt, steps);
  const ErrorTransition tr = nominal.take_transition();
  EXPECT_EQ(tr.t_from, 0);
  EXPECT_EQ(tr.t_to, from_seconds(duration));
  const Eigen::Matrix<double, 9, 1> predicted = (tr.Phi * dx0).head<9>();

  const Eigen::Matrix<double, 9, 1> plus = perturbed_run(c, x0, dx0, dt, steps);
  const Eigen::Matrix<double, 9, 1> minus = perturbed_run(c, x0, -dx0, dt, steps);
  const Eigen::Matrix<double, 9, 1> central = 0.5 * (plus - minus);
  const char* names[3] = {"phi", "dv", "dP"};
  for (int b = 0; b < 3; ++b) {
    const double scale = predicted.segment<3>(3 * b).norm();
    ASSERT_GT(scale, 0.0);
    // Central differences cancel the second-order terms: agreement is limited by third-order terms and by the
    // discretisation difference between Phi and the mechanization's own Jacobian.
    EXPECT_LT((central.segment<3>(3 * b) - predicted.segment<3>(3 * b)).norm() / scale, 1e-4) << names[b];
    // One-sided (docs/math.md §4 reports 0.04 % on phi and 1 % on dv/dP over 20 s with its own perturbation sizes).
    EXPECT_LT((plus.segment<3>(3 * b) - predicted.segment<3>(3 * b)).norm() / scale, 0.02) << names[b];
  }
  // Over 10 s the errors grew well beyond the initial offsets, so the check is not dominated by the identity.
  EXPECT_GT(predicted.segment<3>(6).norm(), 5.0 * dx0.segment<3>(err::kPos).norm());
}

// ---------------------------------------------------------------------------------------------------------------
// Accumulated transition against a fine Van Loan reference

// Reference: every IMU step split into `sub` substeps; the nominal at each substep's midpoint from a fine run of
// the same mechanization on linearly interpolated readings; per substep the test's own Van Loan expm.
void fine_reference(const InsConfig& c, const NavState& x0, double dt, int steps, int sub, ErrorMatrix& Phi,
                    ErrorMatrix& Qd) {
  const ErrorModelParams p = c.error_model();
  const MechanizationConfig mech = c.mechanization();
  NavState x = x0;
  Phi.setIdentity();
  Qd.setZero();
  const double h = dt / sub;
  for (int k = 0; k < steps; ++k) {
    const ImuSample a = manoeuvre_imu(k * dt), b = manoeuvre_imu((k + 1) * dt);
    for (int j = 0; j < sub; ++j) {
      const auto lerp = [&](int m) {
        const double s = static_cast<double>(m) / sub;
        ImuSample r;
        r.t = from_seconds(k * dt + m * h);
        r.gyro = (1 - s) * a.gyro + s * b.gyro;
        r.accel = (1 - s) * a.accel + s * b.accel;
        return r;
      };
      StepLinearization lin;
      strapdown_step(mech, lerp(j), lerp(j + 1), x, lin);
      const ErrorMatrix F = system_matrix(p, lin.C_bw_mid, lin.f_w_mid);
      Eigen::Matrix<double, 36, 36> M = Eigen::Matrix<double, 36, 36>::Zero();
      M.topLeftCorner<18, 18>() = -F * h;
      M.topRightCorner<18, 18>() = continuous_noise(p, lin.C_bw_mid) * h;
      M.bottomRightCorner<18, 18>() = F.transpose() * h;
      const Eigen::Matrix<double, 36, 36> E = expm_taylor(M);
      const ErrorMatrix Phi_j = E.bottomRightCorner<18, 18>().transpose();
      const ErrorMatrix Qd_j = Phi_j * E.topRightCorner<18, 18>();
      Phi = (Phi_j * Phi).eval();
      Qd = (Phi_j * Qd * Phi_j.transpose() + Qd_j).eval();
    }
  }
}

void expect_transition_close(const ErrorTransition& tr, const ErrorMatrix& Phi_ref, const ErrorMatrix& Qd_ref,
                             double tol_phi, double tol_qd) {
  for (int bi = 0; bi < 6; ++bi)
    for (int bj = 0; bj < 6; ++bj) {
      const double ref = Phi_ref.block<3, 3>(3 * bi, 3 * bj).norm();
      const double diff = (tr.Phi - Phi_ref).block<3, 3>(3 * bi, 3 * bj).norm();
      if (ref == 0.0) EXPECT_LT(diff, 1e-15) << "Phi block " << bi << "," << bj;
      else EXPECT_LT(diff / ref, tol_phi) << "Phi block " << bi << "," << bj;
    }
  double worst = 0.0;
  for (int i = 0; i < 18; ++i)
    for (int j = 0; j < 18; ++j) {
      const double scale = std::sqrt(Qd_ref(i, i) * Qd_ref(j, j));
      if (scale == 0.0) {
        EXPECT_EQ(tr.Qd(i, j), 0.0) << i << "," << j;
        continue;
      }
      worst = std::max(worst, std::abs(tr.Qd(i, j) - Qd_ref(i, j)) / scale);
    }
  EXPECT_LT(worst, tol_qd);
  EXPECT_EQ((tr.Qd - tr.Qd.transpose()).cwiseAbs().maxCoeff(), 0.0);
}

InsConfig noisy_config() {
  InsConfig c;
  c.gravity_height_coupling = true;
  c.accel_white = 50e-6 * 9.80665;  // all four noise inputs active
  return c;
}

NavState moving_state() {
  NavState x0;
  x0.C_bw = dcm_from_euler(0.1, -0.05, 0.7);
  x0.v_w = Vec3(1.0, -0.5, 0.2);
  x0.p_w = Vec3(0.0, 0.0, 2.0);
  return x0;
}

TEST(InsTransition, AccumulationMatchesFineVanLoan50HzFiveSteps) {
  const InsConfig c = noisy_config();
  const NavState x0 = moving_state();
  InsErrorModel ins = make_ins(c, x0);
  run(ins, manoeuvre_imu, 0.0, 0.02, 5);
  const ErrorTransition tr = ins.take_transition();
  ErrorMatrix Phi_ref, Qd_ref;
  fine_reference(c, x0, 0.02, 5, 40, Phi_ref, Qd_ref);
  // Midpoint F per 20 ms step vs F(t) varying at up to 0.5 rad/s: relative (omega T)^2/24 ~ 1e-5 on Phi; Simpson
  // on Qd: the (P, P) share ~ 1/N^4 plus the same midpoint error.
  expect_transition_close(tr, Phi_ref, Qd_ref, 1e-4, 1e-3);
}

TEST(InsTransition, PaperQdOverTheIntervalIsLowWhereVanLoanIsNot) {
  // docs/math.md §10.5 through the plugin: Gamma (q/T) Gamma^T over a 0.1 s interval (five 50 Hz steps) is low on the
  // velocity and position diagonals (zero-order hold: 3/4 and 20/36 for the gyro and Markov inputs), while the
  // default per-step accumulation matches the fine reference. No accelerometer white noise here: its share of
  // the velocity diagonal is exact under zero-order hold.
  InsConfig c;
  const NavState x0 = moving_state();
  ErrorMatrix Phi_ref, Qd_ref;
  fine_reference(c, x0, 0.02, 5, 40, Phi_ref, Qd_ref);
  InsConfig cp = c;
  cp.qd_method = QdMethod::kPaper;
  InsErrorModel van_loan = make_ins(c, x0);
  InsErrorModel paper = make_ins(cp, x0);
  run(van_loan, manoeuvre_imu, 0.0, 0.02, 5);
  run(paper, manoeuvre_imu, 0.0, 0.02, 5);
  const ErrorTransition tv = van_loan.take_transition();
  const ErrorTransition tp = paper.take_transition();
  EXPECT_EQ((tp.Phi - tv.Phi).cwiseAbs().maxCoeff(), 0.0);  // the method changes Qd only
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(tv.Qd(3 + i, 3 + i) / Qd_ref(3 + i, 3 + i), 1.0, 1e-3) << i;
    EXPECT_NEAR(tv.Qd(6 + i, 6 + i) / Qd_ref(6 + i, 6 + i), 1.0, 1e-3) << i;
    EXPECT_NEAR(tp.Qd(3 + i, 3 + i) / Qd_ref(3 + i, 3 + i), 0.75, 0.03) << i;
    EXPECT_NEAR(tp.Qd(6 + i, 6 + i) / Qd_ref(6 + i, 6 + i), 20.0 / 36.0, 0.03) << i;
  }
}

TEST(InsTransition, AccumulationMatchesFineVanLoan200HzTwentySteps) {
  const InsConfig c = noisy_config();
  const NavState x0 = moving_state();
  InsErrorModel ins = make_ins(c, x0);
  run(ins, manoeuvre_imu, 0.0, 0.005, 20);
  const ErrorTransition tr = ins.take_transition();
  ErrorMatrix Phi_ref, Qd_ref;
  fine_reference(c, x0, 0.005, 20, 10, Phi_ref, Qd_ref);
  expect_transition_close(tr, Phi_ref, Qd_ref, 1e-5, 1e-4);
}

TEST(InsTransition, GroupedStepsAreAsAccurateAsTheirOwnRate) {
  // linearization_interval 0.02 s on a 200 Hz IMU linearises the 20 steps of 0.1 s in five groups of four: held
  // to the fine reference with the tolerances of a 50 Hz IMU's own five 20 ms steps (above), which the grouped
  // scheme must meet (its first-order terms equal the per-step scheme's), while linearising it once over the whole
  // 0.1 s must not.
  const InsConfig c = noisy_config();
  const NavState x0 = moving_state();
  ErrorMatrix Phi_ref, Qd_ref;
  fine_reference(c, x0, 0.005, 20, 10, Phi_ref, Qd_ref);
  InsConfig grouped = c;
  grouped.linearization_interval = 0.02;
  InsErrorModel ins = make_ins(grouped, x0);
  run(ins, manoeuvre_imu, 0.0, 0.005, 20);
  const ErrorTransition tr = ins.take_transition();
  expect_transition_close(tr, Phi_ref, Qd_ref, 1e-4, 1e-3);

  // The error grows with the group, faster than its square: per step < 20 ms groups < one group of 0.1 s,
  // measured as the worst block-relative error of Phi against the fine reference.
  const auto phi_error = [&](double interval) {
    InsConfig ci = c;
    ci.linearization_interval = interval;
    InsErrorModel m = make_ins(ci, x0);
    run(m, manoeuvre_imu, 0.0, 0.005, 20);
    const ErrorTransition t = m.take_transition();
    double worst = 0.0;
    for (int bi = 0; bi < 6; ++bi)
      for (int bj = 0; bj < 6; ++bj) {
        const double ref = Phi_ref.block<3, 3>(3 * bi, 3 * bj).norm();
        if (ref > 0.0) worst = std::max(worst, (t.Phi - Phi_ref).block<3, 3>(3 * bi, 3 * bj).norm() / ref);
      }
    return worst;
  };
  const double e0 = phi_error(0.0), e10 = phi_error(0.01), e20 = phi_error(0.02), e50 = phi_error(0.05),
               e100 = phi_error(0.1);
  std::printf("Phi worst block error: per step %.3g, 10 ms %.3g, 20 ms %.3g, 50 ms %.3g, 100 ms %.3g\n", e0, e10,
              e20, e50, e100);
  EXPECT_LT(e0, e20);
  EXPECT_LT(e20, e100);
  EXPECT_GT(e100, 25.0 * e20);  // measured: about 5^3, third order in the group length

  // A group never spans a take: a take after 3 of a group's 4 steps integrates those three, and nothing of
  // them is carried into the next transition.
  InsErrorModel split = make_ins(grouped, x0);
  run(split, manoeuvre_imu, 0.0, 0.005, 3);
  const ErrorTransition first = split.take_transition();
  EXPECT_EQ(first.t_to - first.t_from, from_seconds(0.015));
  const ErrorTransition peeked = split.peek_transition();
  EXPECT_EQ((peeked.Phi - ErrorMatrix::Identity()).cwiseAbs().maxCoeff(), 0.0);
}

TEST(InsTransition, GroupOfOneStepIsThePerStepScheme) {
  // An interval no longer than one IMU step closes every group at once: bit-identical to the per-step scheme.
  const InsConfig c = noisy_config();
  const NavState x0 = moving_state();
  InsConfig grouped = c;
  grouped.linearization_interval = 0.005;
  InsErrorModel a = make_ins(c, x0), b = make_ins(grouped, x0);
  run(a, manoeuvre_imu, 0.0, 0.005, 20);
  run(b, manoeuvre_imu, 0.0, 0.005, 20);
  const ErrorTransition ta = a.take_transition(), tb = b.take_transition();
  EXPECT_EQ((ta.Phi - tb.Phi).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((ta.Qd - tb.Qd).cwiseAbs().maxCoeff(), 0.0);
}

TEST(InsTransition, TakeResetsAndConsecutiveTakesCompose) {
  const InsConfig c = noisy_config();
  const NavState x0 = moving_state();
  InsErrorModel whole = make_ins(c, x0);
  InsErrorModel split = make_ins(c, x0);
  run(whole, manoeuvre_imu, 0.0, 0.02, 10);
  run(split, manoeuvre_imu, 0.0, 0.02, 4);
  const ErrorTransition t1 = split.take_transition();
  const ErrorTransition empty = split.take_transition();  // nothing since the previous take
  EXPECT_EQ(empty.t_from, from_seconds(0.08));
  EXPECT_EQ(empty.t_to, from_seconds(0.08));
  EXPECT_EQ((empty.Phi - ErrorMatrix::Identity()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(empty.Qd.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(split.peek_transition().t_from, from_seconds(0.08));
  ImuSample a = manoeuvre_imu(0.08);
  for (int k = 5; k <= 10; ++k) {
    const ImuSample b = manoeuvre_imu(k * 0.02);
    split.propagate(a, b);
    a = b;
  }
  const ErrorTransition t2 = split.take_transition();
  const ErrorTransition all = whole.take_transition();
  EXPECT_EQ(t1.t_from, 0);
  EXPECT_EQ(t1.t_to, from_seconds(0.08));
  EXPECT_EQ(t2.t_from, from_seconds(0.08));
  EXPECT_EQ(t2.t_to, all.t_to);
  // Phi(t2, t0) = Phi(t2, t1) Phi(t1, t0); Qd composes likewise: the reset loses nothing.
  EXPECT_LT((t2.Phi * t1.Phi - all.Phi).cwiseAbs().maxCoeff(), 1e-13);
  const ErrorMatrix Qd = t2.Phi * t1.Qd * t2.Phi.transpose() + t2.Qd;
  for (int i = 0; i < 18; ++i)
    for (int j = 0; j < 18; ++j) {
      const double scale = std::sqrt(all.Qd(i, i) * all.Qd(j, j));
      EXPECT_LE(std::abs(Qd(i, j) - all.Qd(i, j)), 1e-12 * scale) << i << "," << j;
    }
  // The second interval's transition differs from the first (it is not a stale copy).
  EXPECT_GT((t2.Phi - t1.Phi).cwiseAbs().maxCoeff(), 1e-3);
}

// A method without a filter (RunContext::transitions_used = false) skips the accumulation: the nominal state is
// bit-for-bit the same, and nothing is accumulated.
TEST(InsTransition, WithoutAFilterTheNominalStateIsUnchangedAndNothingAccumulates) {
  const InsConfig c = noisy_config();
  const NavState x0 = moving_state();
  InsErrorModel with = make_ins(c, x0);
  InsErrorModel without;
  ASSERT_TRUE(without.configure(c).is_ok());
  RunContext ctx;
  ctx.transitions_used = false;
  ASSERT_TRUE(without.start(ctx).is_ok());
  ASSERT_TRUE(without.initialize(x0).is_ok());
  run(with, manoeuvre_imu, 0.0, 0.02, 10);
  run(without, manoeuvre_imu, 0.0, 0.02, 10);
  EXPECT_EQ(with.state().C_bw, without.state().C_bw);
  EXPECT_EQ(with.state().v_w, without.state().v_w);
  EXPECT_EQ(with.state().p_w, without.state().p_w);
  EXPECT_GT(with.peek_transition().Qd.norm(), 0.0);
  EXPECT_EQ(without.peek_transition().Qd.norm(), 0.0);
}

// ---------------------------------------------------------------------------------------------------------------
// Closed-loop feedback

TEST(InsFeedback, CorrectWithTrueErrorRestoresTruthAndStopsTheDrift) {
  AnalyticTrajectory traj;
  traj.omega_ie_w = earth::rotation_rate_enu(traj.latitude);
  const Vec3 b_g(0.01, -0.02, 0.015);  // rad/s, true gyro bias
  const Vec3 b_a(0.05, -0.03, 0.02);   // m/s^2, true accelerometer bias
  const ImuFn biased = [&](double t) {
    ImuSample s = traj.imu(t);
    s.gyro += b_g;
    s.accel += b_a;
    return s;
  };
  InsConfig c;
  InsErrorModel ins = make_ins(c, traj.state(0.0));
  run(ins, biased, 0.0, 0.01, 200);  // 2 s uncompensated
  const NavState truth2 = traj.state(2.0);
  const Errors before = errors(ins.state(), truth2);
  ASSERT_GT(before.att, 1e-2);
  ASSERT_GT(before.pos, 1e-2);

  // The true error state, per nav_state.hpp: phi from C_est = (I + [phi x]) C_true, dv = v_est - v_true,
  // dP = p_est - p_true, biases = residual (reading minus truth, after the current compensation).
  const NavState& est = ins.state();
  ErrorVector dx = ErrorVector::Zero();
  dx.segment<3>(err::kAtt) = so3_log(est.C_bw * truth2.C_bw.transpose());
  dx.segment<3>(err::kVel) = est.v_w - truth2.v_w;
  dx.segment<3>(err::kPos) = est.p_w - truth2.p_w;
  const Vec3 residual_g = b_g - est.bias_gyro;
  dx.segment<3>(err::kGyroBias) = 0.6 * residual_g;  // split between the constant and Markov parts
  dx.segment<3>(err::kGyroMarkov) = 0.4 * residual_g;
  dx.segment<3>(err::kAccelMarkov) = b_a - est.bias_accel;

  InsErrorModel flipped = ins;
  ins.correct(dx);
  flipped.correct(-dx);
  const Errors after = errors(ins.state(), truth2);
  EXPECT_LT(after.att, 1e-12);
  EXPECT_LT(after.vel, 1e-12);
  EXPECT_LT(after.pos, 1e-12);
  EXPECT_LT((ins.state().bias_gyro - b_g).norm(), 1e-15);
  EXPECT_LT((ins.state().bias_accel - b_a).norm(), 1e-15);
  EXPECT_GT(errors(flipped.state(), truth2).att, 1.9 * before.att);  // the opposite sign doubles the error

  // The loop is closed: with the bias now compensated the INS follows the truth for another 5 s.
  ImuSample a = biased(2.0);
  for (int k = 1; k <= 500; ++k) {
    const ImuSample b = biased(2.0 + 0.01 * k);
    ins.propagate(a, b);
    flipped.propagate(a, b);
    a = b;
  }
  // Reference: the same mechanization started from the truth at 2 s with the true bias compensation. Comparing
  // with it isolates the feedback from the mechanization's own discretisation error.
  NavState x_ref = truth2;
  x_ref.bias_gyro = b_g;
  x_ref.bias_accel = b_a;
  InsErrorModel reference = make_ins(c, x_ref);
  run(reference, biased, 2.0, 0.01, 500);
  const Errors closed = errors(ins.state(), reference.state());
  EXPECT_LT(closed.att, 1e-11);
  EXPECT_LT(closed.vel, 1e-10);
  EXPECT_LT(closed.pos, 1e-10);
  EXPECT_GT(errors(flipped.state(), reference.state()).pos, 1.0);
}

// ---------------------------------------------------------------------------------------------------------------
// Configuration

/// The declared defaults in SI, converted by hand: what the engine must hand configure().
std::map<std::string, std::vector<double>> default_values_si() {
  return {{"latitude", {20.0 * kDegToRad}},
          {"longitude", {110.0 * kDegToRad}},
          {"reference_height", {10.0}},
          {"gravity_constant", {9.80665}},
          {"gravity_tilt", {0.0, 0.0}},
          {"gyro_arw", {0.05 * kDegToRad / 60.0}},
          {"gyro_bias_sigma", {kDegToRad / 3600.0}},
          {"gyro_markov_sigma", {kDegToRad / 3600.0}},
          {"gyro_markov_tau", {300.0}},
          {"accel_markov_sigma", {1e-3 * 9.80665}},
          {"accel_markov_tau", {300.0}},
          {"accel_white", {0.0}},
          {"linearization_interval", {0.0}},
          {"initial_attitude_sigma", {0.1 * kDegToRad, 0.1 * kDegToRad, 0.5 * kDegToRad}},
          {"initial_velocity_sigma", {0.05}},
          {"initial_position_sigma", {0.1}}};
}

TEST(InsConfigTest, ParamSpecsAreCompleteAndConfigureReadsThem) {
  std::set<std::string> names;
  for (const ParamSpec& s : kInsErrorModelParams) {
    EXPECT_TRUE(names.insert(s.name).second) << "duplicate " << s.name;
    EXPECT_NE(s.default_value, nullptr) << s.name;
    EXPECT_NE(std::string(s.doc), "") << s.name;
  }
  const Params p = params_from_yaml(kInsErrorModelParams);  // every default passes its own declaration
  EXPECT_EQ(names.size(), p.values().size());
  for (const auto& [name, v] : default_values_si()) {
    const std::vector<double> got = v.size() == 1 ? std::vector<double>{p.real(name)} : p.reals(name);
    ASSERT_EQ(got.size(), v.size()) << name;
    for (std::size_t i = 0; i < v.size(); ++i) EXPECT_NEAR(got[i], v[i], 1e-15 * std::abs(v[i])) << name;
  }
  EXPECT_EQ(p.integer("orthonormalize_every"), 100);
  EXPECT_EQ(p.choice<QdMethod>("qd_method"), QdMethod::kVanLoan);

  InsErrorModel ins;
  ASSERT_TRUE(ins.configure(p).is_ok());
  EXPECT_TRUE(ins.config().normal_gravity);
  EXPECT_EQ(ins.config().qd_method, QdMethod::kVanLoan);
  const ErrorMatrix P0 = ins.initial_covariance();
  const double d2r = kDegToRad;
  const double expected[18] = {0.1 * d2r, 0.1 * d2r, 0.5 * d2r, 0.05, 0.05, 0.05, 0.1, 0.1, 0.1,
                               d2r / 3600, d2r / 3600, d2r / 3600, d2r / 3600, d2r / 3600, d2r / 3600,
                               9.80665e-3, 9.80665e-3, 9.80665e-3};
  for (int i = 0; i < 18; ++i) EXPECT_NEAR(std::sqrt(P0(i, i)), expected[i], 1e-12 * expected[i]) << i;
  EXPECT_EQ((P0 - ErrorMatrix(P0.diagonal().asDiagonal())).cwiseAbs().maxCoeff(), 0.0);

  InsErrorModel paper;
  ASSERT_TRUE(paper.configure(params_from_yaml(kInsErrorModelParams, "qd_method: paper\ngravity: constant")).is_ok());
  EXPECT_EQ(paper.config().qd_method, QdMethod::kPaper);
  EXPECT_FALSE(paper.config().normal_gravity);
}

TEST(InsConfigTest, DeclaredRulesAndBoundsAreEnforcedWithTheKey) {
  // gravity_height_coupling's rule: constant gravity has no height gradient.
  const std::string rule = param_errors(kInsErrorModelParams, "gravity: constant\ngravity_height_coupling: true");
  EXPECT_NE(rule.find("gravity_height_coupling = true needs gravity = normal (found constant)"), std::string::npos)
      << rule;
  EXPECT_EQ(param_errors(kInsErrorModelParams, "gravity: normal\ngravity_height_coupling: true"), "");
  const std::string choice = param_errors(kInsErrorModelParams, "qd_method: exact");
  EXPECT_NE(choice.find("qd_method: 'exact' is not one of van_loan, paper"), std::string::npos) << choice;
  const std::string tau = param_errors(kInsErrorModelParams, "gyro_markov_tau_s: 0");
  EXPECT_NE(tau.find("gyro_markov_tau_s = 0; violated constraint: 0.001 <= gyro_markov_tau_s"), std::string::npos)
      << tau;
  const std::string g = param_errors(kInsErrorModelParams, "gravity_constant_m_s2: 0");
  EXPECT_NE(g.find("gravity_constant_m_s2 = 0; violated constraint: 0 < gravity_constant_m_s2 <= 30"),
            std::string::npos)
      << g;
}

// A zero initial sigma made P0 singular: the filter's initialize() failed at run time (exit 1, no location). Each
// P0 sigma is now declared above zero, so the engine refuses the key where it is written.
TEST(InsConfigTest, ZeroInitialSigmasAreRefusedByTheirDeclaredBound) {
  for (const char* key : {"gyro_bias_sigma_deg_h", "gyro_markov_sigma_deg_h", "accel_markov_sigma_mg",
                          "initial_velocity_sigma_m_s", "initial_position_sigma_m"}) {
    const std::string e = param_errors(kInsErrorModelParams, std::string(key) + ": 0");
    EXPECT_NE(e.find(std::string(key) + " = 0; violated constraint: 0 < " + key + " <= "), std::string::npos)
        << key << ": " << e;
    EXPECT_EQ(param_errors(kInsErrorModelParams, std::string(key) + ": 1e-9"), "") << key;
  }
  const std::string att = param_errors(kInsErrorModelParams, "initial_attitude_sigma_deg: [0.1, 0, 0.5]");
  EXPECT_NE(att.find("initial_attitude_sigma_deg[1] = 0; violated constraint: 0 < initial_attitude_sigma_deg[1] <= 180"),
            std::string::npos)
      << att;
}

TEST(InsConfigTest, RejectsNonPositiveIntervalsWithoutTouchingTheState) {
  InsConfig c;
  InsErrorModel ins = make_ins(c, moving_state());
  const NavState before = ins.state();
  ins.propagate(manoeuvre_imu(0.0), manoeuvre_imu(0.0));
  EXPECT_EQ(ins.state().t, before.t);
  EXPECT_EQ((ins.state().p_w - before.p_w).norm(), 0.0);
  EXPECT_EQ(ins.peek_transition().t_to, before.t);
}

}  // namespace
}  // namespace slvnav::ins
