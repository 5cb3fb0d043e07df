// Tests of `paper_trajectory` (plugins/paper_sim): the truth is self-consistent (integrating its own omega_b and
// f_b with an independent strapdown integrator reproduces its pose), its derivatives match finite differences,
// the default flight has the shape docs/math.md §3 / §10.3 asks for, and bad waypoints are refused by name.
#include <slvnav_paper_sim/paper_trajectory.hpp>
#include <slvnav/random.hpp>

#include <slvnav/earth_model.hpp>

#include "sim_test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace slvnav::paper_sim {
namespace {

using sim_test::yaml_text;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;

PaperTrajectory configured(const std::map<std::string, std::string>& overrides = {}) {
  PaperTrajectory trajectory;
  const Status s = trajectory.configure(params_from_yaml(PaperTrajectory::kParams, yaml_text(overrides)));
  EXPECT_TRUE(s.is_ok()) << s.message();
  return trajectory;
}

// ---------------------------------------------------------------------------------------------------------------
// Independent strapdown integrator (RK4) of the Earth-fixed ENU mechanization, written from docs/math.md §4 and the
// SDK earth model, not from the plugin's code:
//   dq_bw/dt = 1/2 q_bw (x) [0, omega_b] - 1/2 [0, omega_ie^w] (x) q_bw
//   dv_w/dt  = C_bw f_b - coriolis_sign * 2 omega_ie^w x v_w + g_w(p_w.z)
//   dp_w/dt  = v_w
// The signs are parameters so the test can show that a wrong sign is detected.
struct IntegratorSigns {
  double coriolis = 1.0;
  double earth_rate_attitude = 1.0;
};

struct StrapdownState {
  Eigen::Vector4d q;  // (w, x, y, z) of q_bw
  Vec3 v_w, p_w;
};

struct IntegrationErrors {
  double max_position = 0.0;  // m
  double max_velocity = 0.0;  // m/s
  double max_attitude = 0.0;  // rad
};

Eigen::Quaterniond as_quat(const Eigen::Vector4d& c) { return Eigen::Quaterniond(c(0), c(1), c(2), c(3)); }
Eigen::Vector4d as_vec(const Eigen::Quaterniond& q) { return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()); }

IntegrationErrors integrate_against_truth(const FlightTruth& truth, double latitude, double reference_height,
                                          bool earth_rate, IntegratorSigns signs, double step_s) {
  const Vec3 omega_ie_w = earth_rate ? earth::rotation_rate_enu(latitude) : Vec3::Zero();
  auto derivative = [&](const StrapdownState& x, const PoseSample& imu, StrapdownState& dx) {
    const Eigen::Quaterniond q = as_quat(x.q);
    const Eigen::Quaterniond w_b(0.0, imu.omega_b.x(), imu.omega_b.y(), imu.omega_b.z());
    const Eigen::Quaterniond w_ie(0.0, omega_ie_w.x(), omega_ie_w.y(), omega_ie_w.z());
    dx.q = 0.5 * as_vec(q * w_b) - signs.earth_rate_attitude * 0.5 * as_vec(w_ie * q);
    const Mat3 C_bw = q.normalized().toRotationMatrix();
    dx.v_w = C_bw * imu.f_b - signs.coriolis * 2.0 * omega_ie_w.cross(x.v_w) +
             earth::gravity_enu(latitude, reference_height + x.p_w.z());
    dx.p_w = x.v_w;
  };
  auto axpy = [](const StrapdownState& x, double a, const StrapdownState& d) {
    return StrapdownState{x.q + a * d.q, x.v_w + a * d.v_w, x.p_w + a * d.p_w};
  };

  const double t0 = truth.curve().t_first(), t1 = truth.curve().t_last();
  const PoseSample s0 = truth.at(t0);
  StrapdownState x{as_vec(Eigen::Quaterniond(s0.C_bw)), s0.v_w, s0.p_w};
  IntegrationErrors err;
  const long n = std::lround((t1 - t0) / step_s);
  PoseSample at_start = s0;
  for (long k = 0; k < n; ++k) {
    const double t = t0 + static_cast<double>(k) * step_s;
    const PoseSample mid = truth.at(t + 0.5 * step_s);
    const PoseSample end = truth.at(t + step_s);
    StrapdownState k1, k2, k3, k4;
    derivative(x, at_start, k1);
    derivative(axpy(x, 0.5 * step_s, k1), mid, k2);
    derivative(axpy(x, 0.5 * step_s, k2), mid, k3);
    derivative(axpy(x, step_s, k3), end, k4);
    x.q += step_s / 6.0 * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q);
    x.v_w += step_s / 6.0 * (k1.v_w + 2.0 * k2.v_w + 2.0 * k3.v_w + k4.v_w);
    x.p_w += step_s / 6.0 * (k1.p_w + 2.0 * k2.p_w + 2.0 * k3.p_w + k4.p_w);
    x.q.normalize();
    at_start = end;
    if ((k + 1) % 20 == 0) {  // compare at every 50 Hz sample time of a 1 kHz integration
      const Mat3 C_int = as_quat(x.q).toRotationMatrix();
      err.max_position = std::max(err.max_position, (x.p_w - end.p_w).norm());
      err.max_velocity = std::max(err.max_velocity, (x.v_w - end.v_w).norm());
      err.max_attitude = std::max(err.max_attitude, so3_log(end.C_bw.transpose() * C_int).norm());
    }
  }
  return err;
}

// Tolerances: RK4 at 1 kHz on a C3 path (knots on the step grid) has a local error ~ h^5 |d^5 x| per step; the
// measured drift over 300 s is ~2e-10 m and ~1e-13 rad (rounding-level). The tolerances, 1 um and 1e-9 rad
// (6e-8 deg), keep a margin of >1000 for other compilers and are 1e4 times tighter than "1 cm, 1e-3 deg":
// the truth is consistent with the mechanization to the bit level, not just to a navigation-grade level.
// Modelling errors are far above them: a flipped Coriolis sign (4 omega_ie x v ~ 3e-4 m/s^2 at 1 m/s) moves the
// position by decimetres over 300 s, a flipped earth rate in attitude (2 omega_ie ~ 30 deg/h) tilts by degrees.
constexpr double kPosTol = 1e-6;
constexpr double kAttTol = 1e-9;

TEST(PaperTrajectoryIntegration, DefaultFlightIntegratesBackToItself) {
  const PaperTrajectory trajectory = configured();
  const IntegrationErrors e = integrate_against_truth(trajectory.truth(), 20.0 * kDegToRad, 10.0, true, {}, 1e-3);
  EXPECT_LT(e.max_position, kPosTol);
  EXPECT_LT(e.max_velocity, kPosTol / 10.0);
  EXPECT_LT(e.max_attitude, kAttTol);
  std::printf("integration over 300 s: max |dp| = %.3g m, |dv| = %.3g m/s, |dphi| = %.3g rad\n", e.max_position,
              e.max_velocity, e.max_attitude);
}

TEST(PaperTrajectoryIntegration, WithoutEarthRateAndOtherLatitudeIntegratesBackToItself) {
  const PaperTrajectory trajectory =
      configured({{"earth_rate", "false"}, {"latitude_deg", "-45"}, {"reference_height_m", "500"}});
  const IntegrationErrors e =
      integrate_against_truth(trajectory.truth(), -45.0 * kDegToRad, 500.0, false, {}, 1e-3);
  EXPECT_LT(e.max_position, kPosTol);
  EXPECT_LT(e.max_attitude, kAttTol);
}

TEST(PaperTrajectoryIntegration, FlippedCoriolisSignIsDetected) {
  const PaperTrajectory trajectory = configured();
  IntegratorSigns wrong;
  wrong.coriolis = -1.0;
  const IntegrationErrors e = integrate_against_truth(trajectory.truth(), 20.0 * kDegToRad, 10.0, true, wrong, 1e-3);
  std::printf("flipped Coriolis: max |dp| = %.3g m\n", e.max_position);
  EXPECT_GT(e.max_position, 1e-2);
}

TEST(PaperTrajectoryIntegration, FlippedEarthRateInAttitudeIsDetected) {
  const PaperTrajectory trajectory = configured();
  IntegratorSigns wrong;
  wrong.earth_rate_attitude = -1.0;
  const IntegrationErrors e = integrate_against_truth(trajectory.truth(), 20.0 * kDegToRad, 10.0, true, wrong, 1e-3);
  std::printf("flipped earth rate in attitude: max |dphi| = %.3g rad, |dp| = %.3g m\n", e.max_attitude,
              e.max_position);
  EXPECT_GT(e.max_attitude, 1e-3);
  EXPECT_GT(e.max_position, 1e-1);
}

TEST(PaperTrajectoryIntegration, TruthWithoutEarthRateFailsAnIntegratorWithEarthRate) {
  // The consistency requirement of docs/math.md §4: a simulator without earth rate and an INS with it disagree.
  const PaperTrajectory trajectory = configured({{"earth_rate", "false"}});
  const IntegrationErrors e = integrate_against_truth(trajectory.truth(), 20.0 * kDegToRad, 10.0, true, {}, 1e-3);
  std::printf("truth without earth rate: max |dphi| = %.3g rad\n", e.max_attitude);
  EXPECT_GT(e.max_attitude, 1e-3);
}

// ---------------------------------------------------------------------------------------------------------------
// Derivatives against central differences of the truth itself (h = 1e-4 s; the truncation error h^2/6 |x'''| is
// ~1e-8 for the default flight's jerk and snap, rounding ~1e-11).

std::vector<double> probe_times(double t_last) {
  std::vector<double> times;
  std::uint64_t state = 12345;
  for (int i = 0; i < 3000; ++i) times.push_back(t_last * (static_cast<double>(splitmix64(state) >> 11) * 0x1.0p-53));
  return times;
}

TEST(PaperTrajectoryDerivatives, VelocityIsTheDerivativeOfPosition) {
  const PaperTrajectory trajectory = configured();
  const FlightTruth& truth = trajectory.truth();
  constexpr double h = 1e-4;
  double worst = 0.0;
  for (double t : probe_times(truth.curve().t_last())) {
    const Vec3 fd = (truth.at(t + h).p_w - truth.at(t - h).p_w) / (2.0 * h);
    worst = std::max(worst, (fd - truth.at(t).v_w).norm());
  }
  EXPECT_LT(worst, 1e-7);
}

TEST(PaperTrajectoryDerivatives, SpecificForceMatchesTheDerivativeOfVelocity) {
  const PaperTrajectory trajectory = configured();
  const FlightTruth& truth = trajectory.truth();
  const double lat = 20.0 * kDegToRad;
  const Vec3 omega_ie_w = earth::rotation_rate_enu(lat);
  constexpr double h = 1e-4;
  double worst = 0.0, worst_lateral = 0.0;
  for (double t : probe_times(truth.curve().t_last())) {
    const PoseSample s = truth.at(t);
    const Vec3 a_w = (truth.at(t + h).v_w - truth.at(t - h).v_w) / (2.0 * h);
    const Vec3 f_b = s.C_bw.transpose() *
                     (a_w + 2.0 * omega_ie_w.cross(s.v_w) - earth::gravity_enu(lat, 10.0 + s.p_w.z()));
    worst = std::max(worst, (f_b - s.f_b).norm());
    // Multirotor: thrust along body z, so f_b has no x/y part beyond the Coriolis term the attitude ignores.
    worst_lateral = std::max(worst_lateral, s.f_b.head<2>().norm() - 2.0 * omega_ie_w.norm() * s.v_w.norm());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(worst_lateral, 1e-12);
}

TEST(PaperTrajectoryDerivatives, AngularRateIsTheDerivativeOfAttitude) {
  const PaperTrajectory trajectory = configured();
  const FlightTruth& truth = trajectory.truth();
  const Vec3 omega_ie_w = earth::rotation_rate_enu(20.0 * kDegToRad);
  constexpr double h = 1e-4;
  double worst = 0.0, worst_earth = 0.0;
  for (double t : probe_times(truth.curve().t_last())) {
    const PoseSample s = truth.at(t);
    const Vec3 fd = so3_log(truth.at(t - h).C_bw.transpose() * truth.at(t + h).C_bw) / (2.0 * h);
    worst = std::max(worst, (fd - truth.omega_wb_b(t)).norm());
    worst_earth = std::max(worst_earth, (s.omega_b - fd - s.C_bw.transpose() * omega_ie_w).norm());
  }
  EXPECT_LT(worst, 1e-7);
  EXPECT_LT(worst_earth, 1e-7);
}

// ---------------------------------------------------------------------------------------------------------------
// The default flight: docs/math.md §3 and §10 item 3.

std::vector<PoseSample> generate(PaperTrajectory& trajectory, Timestamp t_end) {
  RecordingReporter reporter;
  RunContext context;
  context.t_end = t_end;
  context.reporter = &reporter;
  EXPECT_TRUE(trajectory.start(context).is_ok());
  RecordingEmitter out;
  EXPECT_TRUE(trajectory.generate(out).is_ok());
  for (const auto& [port, sample] : out.samples) {
    EXPECT_EQ(port, 0);
    EXPECT_TRUE(std::holds_alternative<PoseSample>(sample));
  }
  return out.of<PoseSample>();
}

TEST(PaperTrajectoryDefaultFlight, ShapeMatchesThePaperScenario) {
  PaperTrajectory trajectory = configured();
  const std::vector<PoseSample> truth = generate(trajectory, 300 * kNanosPerSecond);
  ASSERT_EQ(truth.size(), 15001u);  // 300 s at 50 Hz, both ends included
  for (std::size_t k = 0; k < truth.size(); ++k) {
    ASSERT_EQ(truth[k].t, static_cast<Timestamp>(k) * 20'000'000);
    ASSERT_EQ(truth[k].flags, PoseSample::kHasVelocity | PoseSample::kHasRates);
  }
  EXPECT_LT((truth.front().p_w - Vec3(0, 0, 10)).norm(), 1e-12);
  EXPECT_LT(truth.front().v_w.norm(), 1e-12);
  EXPECT_LT(so3_log(truth.front().C_bw).norm(), 1e-12);  // level, yaw 0, at rest

  double h_min = 1e9, h_max = -1e9, pattern_h_min = 1e9, pattern_h_max = -1e9, speed_max = 0.0, tilt_max = 0.0;
  double yaw_travel = 0.0, prev_yaw = euler_from_dcm(truth.front().C_bw).z();
  int cruise_samples = 0, hover_samples = 0;
  for (const PoseSample& s : truth) {
    const double t = to_seconds(s.t);
    const Vec3 euler = euler_from_dcm(s.C_bw);
    h_min = std::min(h_min, s.p_w.z());
    h_max = std::max(h_max, s.p_w.z());
    if (t >= 60.0 && t <= 240.0) {
      pattern_h_min = std::min(pattern_h_min, s.p_w.z());
      pattern_h_max = std::max(pattern_h_max, s.p_w.z());
    }
    const double speed = s.v_w.head<2>().norm();
    speed_max = std::max(speed_max, speed);
    if (std::abs(speed - 1.0) < 1e-6) ++cruise_samples;
    tilt_max = std::max(tilt_max, std::acos(std::clamp(s.C_bw(2, 2), -1.0, 1.0)));
    yaw_travel += std::abs(wrap_pi(euler.z() - prev_yaw));
    prev_yaw = euler.z();
    // At rest (hover, corner): yaw within 0.5 deg of a multiple of 90 deg, never near the blind 45 deg + n 90 deg.
    const double yaw_rate = s.omega_b.z() - (s.C_bw.transpose() * earth::rotation_rate_enu(20 * kDegToRad)).z();
    if (s.v_w.norm() < 1e-3 && std::abs(yaw_rate) < 1e-3) {
      ++hover_samples;
      const double off = std::remainder(euler.z(), 0.5 * kPi);
      EXPECT_LT(std::abs(off), 0.5 * kDegToRad) << "t = " << t;
    }
  }
  EXPECT_NEAR(h_min, 2.0, 1e-9);
  EXPECT_NEAR(h_max, 10.0, 1e-9);
  EXPECT_GE(pattern_h_min, 2.0 - 1e-9);
  EXPECT_LE(pattern_h_max, 4.0);
  EXPECT_NEAR(truth.back().p_w.z(), 8.0, 1e-9);
  EXPECT_NEAR(speed_max, 1.0, 1e-6);            // legs are flown at exactly 1 m/s, never faster
  // Cruise at exactly 1 m/s: 3 laps x (10 + 4 + 10 + 4) s = 84 s; the rest of the pattern is ramps and turns.
  EXPECT_GE(cruise_samples, 50 * 84);
  EXPECT_GT(hover_samples, 50 * 30);            // the initial hover, the hover at 2 m and the final hover
  EXPECT_GT(yaw_travel, 3.0 * 2.0 * kPi - 1e-6);  // three laps of 4 x 90 deg turns
  EXPECT_LT(tilt_max, 10.0 * kDegToRad);
  EXPECT_GT(tilt_max, 1.0 * kDegToRad);         // the ramps do tilt the vehicle
}

TEST(PaperTrajectoryDefaultFlight, RunEndCapsTheFlightAndLongRunsWarn) {
  PaperTrajectory trajectory = configured({{"rate_hz", "10"}});
  std::vector<PoseSample> truth = generate(trajectory, 100 * kNanosPerSecond);
  ASSERT_EQ(truth.size(), 1001u);
  EXPECT_EQ(truth.back().t, 100 * kNanosPerSecond);

  RecordingReporter reporter;
  RunContext context;
  context.t_end = 400 * kNanosPerSecond;
  context.reporter = &reporter;
  ASSERT_TRUE(trajectory.start(context).is_ok());
  RecordingEmitter out;
  ASSERT_TRUE(trajectory.generate(out).is_ok());
  EXPECT_EQ(out.samples.size(), 3001u);
  ASSERT_EQ(reporter.warnings.size(), 1u);
  EXPECT_NE(reporter.warnings[0].find("300"), std::string::npos);
}

TEST(PaperTrajectoryDefaultFlight, CustomWaypointsAreFollowedExactly) {
  // A diagonal leg with rests: the curve passes through every waypoint with the given yaw.
  PaperTrajectory trajectory =
      configured({{"waypoints", "[0, 1, 2, 3, 10,  5, 1, 2, 3, 10,  15, 4, -2, 5, -80,  20, 4, -2, 5, -80]"},
                  {"gravity", "constant"}});
  const FlightTruth& truth = trajectory.truth();
  const double t[] = {0, 5, 15, 20};
  const Vec3 p[] = {{1, 2, 3}, {1, 2, 3}, {4, -2, 5}, {4, -2, 5}};
  const double yaw[] = {10, 10, -80, -80};
  for (int i = 0; i < 4; ++i) {
    const PoseSample s = truth.at(t[i]);
    EXPECT_LT((s.p_w - p[i]).norm(), 1e-12);
    EXPECT_LT(s.v_w.norm(), 1e-12);
    EXPECT_NEAR(euler_from_dcm(s.C_bw).z(), yaw[i] * kDegToRad, 1e-12);
    // At rest with constant gravity and no rotation: f_b = (0, 0, g) up to the earth-rate part (zero at rest).
    EXPECT_LT((s.f_b - Vec3(0, 0, 9.80665)).norm(), 1e-9);
  }
}

TEST(PaperTrajectoryDefaultFlight, VerticalIsTheHeightAndVerticalAccelerationOfEvaluateBitForBit) {
  // The flyability check's shortcut (WaypointCurve::vertical) must see the curve evaluate() gives the simulator:
  // every 1 ms of the default flight, its knots, and times before and after it.
  const PaperTrajectory trajectory = configured({});
  const auto& curve = trajectory.truth().curve();
  std::vector<double> times = {curve.t_first() - 1.0, curve.t_first(), curve.t_last(), curve.t_last() + 1.0};
  for (double t = curve.t_first(); t <= curve.t_last(); t += 0.001) times.push_back(t);
  for (const double t : times) {
    const FlightPoint fp = curve.evaluate(t);
    double z = 0.0, a_z = 0.0;
    curve.vertical(t, z, a_z);
    ASSERT_EQ(z, fp.p_w.z()) << "t = " << t;
    ASSERT_EQ(a_z, fp.a_w.z()) << "t = " << t;
  }
}

TEST(PaperTrajectoryDefaultFlight, ReadmeExampleLegCruisesAtExactlyOneMeterPerSecond) {
  // plugins/paper_sim/README.md "Changing the flight": ramps of 1 m in 2 s around an 8 m cruise.
  PaperTrajectory trajectory = configured(
      {{"waypoints", "[0, 0, 0, 3, 0,   5, 0, 0, 3, 0,   7, 1, 0, 3, 0,   15, 9, 0, 3, 0,   17, 10, 0, 3, 0,   "
                     "21, 10, 0, 3, 90]"}});
  const FlightTruth& truth = trajectory.truth();
  for (double t = 7.0; t <= 15.0; t += 0.01) {
    const PoseSample s = truth.at(t);
    EXPECT_NEAR(s.v_w.x(), 1.0, 1e-12) << t;
    EXPECT_NEAR(s.p_w.x(), t - 6.0, 1e-12) << t;
    EXPECT_LT(so3_log(s.C_bw).norm(), 1e-12) << t;  // constant velocity: level, yaw 0
  }
  double v_max = 0.0;
  for (double t = 0.0; t <= 21.0; t += 0.01) v_max = std::max(v_max, truth.at(t).v_w.norm());
  EXPECT_NEAR(v_max, 1.0, 1e-12);  // the ramps never overshoot the cruise speed
  EXPECT_NEAR(euler_from_dcm(truth.at(21.0).C_bw).z(), 90.0 * kDegToRad, 1e-12);
}

// ---------------------------------------------------------------------------------------------------------------
// Bad parameters: each error names the YAML key and the waypoint group.

std::string configure_error(const std::map<std::string, std::string>& overrides) {
  PaperTrajectory trajectory;
  const Status s = trajectory.configure(params_from_yaml(PaperTrajectory::kParams, yaml_text(overrides)));
  EXPECT_FALSE(s.is_ok());
  return s.message();
}

TEST(PaperTrajectoryBadParameters, DeclaredBoundsAreTheEnginesToCheck) {
  std::string errors = slvnav::testing::param_errors(PaperTrajectory::kParams, "rate_hz: 0");
  EXPECT_NE(errors.find("rate_hz = 0; violated constraint: 0.001 <= rate_hz <= 10000"), std::string::npos) << errors;
  // 1e5 Hz was allowed and ended in bad_alloc after 57 s (issue 12): refused at its key now.
  errors = slvnav::testing::param_errors(PaperTrajectory::kParams, "rate_hz: 100000");
  EXPECT_NE(errors.find("rate_hz = 100000; violated constraint: 0.001 <= rate_hz <= 10000"), std::string::npos)
      << errors;
  errors = slvnav::testing::param_errors(PaperTrajectory::kParams, "gravity: constant\ngravity_constant_m_s2: 0");
  EXPECT_NE(errors.find("gravity_constant_m_s2 = 0; violated constraint: 0 < gravity_constant_m_s2 <= 100"),
            std::string::npos)
      << errors;
}

TEST(PaperTrajectoryBadParameters, LengthNotAMultipleOfFive) {
  const std::string m = configure_error({{"waypoints", "[0, 0, 0, 1, 0, 10, 0]"}});
  EXPECT_NE(m.find("waypoints"), std::string::npos) << m;
  EXPECT_NE(m.find("7 values, not a multiple of 5"), std::string::npos) << m;
}

TEST(PaperTrajectoryBadParameters, NonIncreasingTimes) {
  const std::string m = configure_error({{"waypoints", "[0, 0, 0, 1, 0,  10, 0, 0, 1, 0,  10, 1, 0, 1, 0]"}});
  EXPECT_NE(m.find("waypoints: waypoint 2"), std::string::npos) << m;
  EXPECT_NE(m.find("strictly increase"), std::string::npos) << m;
}

TEST(PaperTrajectoryBadParameters, FirstTimeNotZero) {
  const std::string m = configure_error({{"waypoints", "[1, 0, 0, 1, 0,  10, 0, 0, 1, 0]"}});
  EXPECT_NE(m.find("waypoints: waypoint 0"), std::string::npos) << m;
  EXPECT_NE(m.find("first time must be 0"), std::string::npos) << m;
}

TEST(PaperTrajectoryBadParameters, HeightNotAboveTheFloor) {
  const std::string m = configure_error({{"waypoints", "[0, 0, 0, 1, 0,  10, 0, 0, 0, 0]"}});
  EXPECT_NE(m.find("waypoints: waypoint 1"), std::string::npos) << m;
  EXPECT_NE(m.find("> 0"), std::string::npos) << m;
}

TEST(PaperTrajectoryBadParameters, WaypointTimeBeyondTheNanosecondClock) {
  // 1e10 s is 1e19 ns, beyond int64: from_seconds() of it was undefined behaviour.
  const std::string m = configure_error({{"waypoints", "[0, 0, 0, 1, 0,  1e10, 0, 0, 1, 0]"}});
  EXPECT_NE(m.find("waypoints: waypoint 1 ("), std::string::npos) << m;
  EXPECT_NE(m.find("has time 10000000000.000000 s, beyond 1e7 s (kMaxSeconds)"), std::string::npos) << m;
}

TEST(PaperTrajectoryBadParameters, SingleWaypoint) {
  const std::string m = configure_error({{"waypoints", "[0, 0, 0, 1, 0]"}});
  EXPECT_NE(m.find("at least 2 waypoints"), std::string::npos) << m;
}

TEST(PaperTrajectoryBadParameters, DescentFasterThanFreeFall) {
  const std::string m = configure_error({{"waypoints", "[0, 0, 0, 10, 0,  1, 0, 0, 1, 0]"}});
  EXPECT_NE(m.find("waypoints: at t = "), std::string::npos) << m;
  EXPECT_NE(m.find("faster than gravity"), std::string::npos) << m;
}

}  // namespace
}  // namespace slvnav::paper_sim
