// Tests of `imu_simulator` (plugins/paper_sim): error statistics over long runs with fixed seeds against the
// configured values (chi-square / normal bounds at about 5.5 sigma, so a correct implementation fails with
// probability < 1e-7 per check and the fixed seeds make the outcome reproducible), exact discretisation of the
// Markov processes, exact pass-through of an ideal IMU, byte-reproducibility and independence of the streams.
#include <slvnav_paper_sim/imu_simulator.hpp>
#include <slvnav_paper_sim/paper_trajectory.hpp>

#include "sim_test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace slvnav::paper_sim {
namespace {

using sim_test::yaml_text;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;

constexpr double kDegH = kDegToRad / 3600.0;  // 1 deg/h in rad/s
constexpr double kMg = 9.80665e-3;           // 1 mg in m/s^2
constexpr double kZ = 5.5;                   // bound in standard deviations of the estimator

// Every configurable error off: overrides for the YAML keys.
std::map<std::string, std::string> all_off() {
  return {{"gyro_bias_sigma_deg_h", "0"},  {"gyro_markov_sigma_deg_h", "0"}, {"gyro_arw_deg_sqrt_h", "0"},
          {"accel_bias_sigma_mg", "0"},    {"accel_markov_sigma_mg", "0"},   {"accel_white_ug_sqrt_hz", "0"}};
}
std::map<std::string, std::string> with(std::map<std::string, std::string> base,
                                        const std::map<std::string, std::string>& extra) {
  for (const auto& kv : extra) base[kv.first] = kv.second;
  return base;
}

// A synthetic truth at 50 Hz with rates that change every sample, so that pass-through is not trivially constant.
std::vector<PoseSample> synthetic_truth(int n, double rate_hz = 50.0) {
  std::vector<PoseSample> truth(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    PoseSample& s = truth[static_cast<std::size_t>(k)];
    s.t = static_cast<Timestamp>(std::llround(k * 1e9 / rate_hz));
    const double t = to_seconds(s.t);
    s.omega_b = Vec3(0.1 * std::sin(t), -0.2, 0.3 * std::cos(0.5 * t));
    s.f_b = Vec3(0.01 * t, 0.2 * std::sin(t), 9.78);
    s.flags = PoseSample::kHasVelocity | PoseSample::kHasRates;
  }
  return truth;
}

std::vector<ImuSample> run(const std::map<std::string, std::string>& overrides, const std::vector<PoseSample>& truth,
                           std::uint64_t seed) {
  ImuSimulator sim;
  const Status c = sim.configure(params_from_yaml(ImuSimulator::kParams, yaml_text(overrides)));
  EXPECT_TRUE(c.is_ok()) << c.message();
  RecordingReporter reporter;
  RunContext context;
  context.seed = seed;
  context.reporter = &reporter;
  EXPECT_TRUE(sim.start(context).is_ok());
  RecordingEmitter out;
  for (const PoseSample& s : truth) {
    const Status st = sim.consume(0, s, out);
    EXPECT_TRUE(st.is_ok()) << st.message();
  }
  EXPECT_TRUE(sim.finish(out).is_ok());
  sim.stop();
  for (const auto& [port, sample] : out.samples) {
    EXPECT_EQ(port, 0);
    EXPECT_TRUE(std::holds_alternative<ImuSample>(sample));
  }
  return out.of<ImuSample>();
}

struct Errors {
  std::vector<Vec3> gyro, accel;
};
Errors errors_of(const std::vector<ImuSample>& imu, const std::vector<PoseSample>& truth) {
  Errors e;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    e.gyro.push_back(imu[k].gyro - truth[k].omega_b);
    e.accel.push_back(imu[k].accel - truth[k].f_b);
  }
  return e;
}

double mean_axis(const std::vector<Vec3>& x, int axis) {
  double m = 0.0;
  for (const Vec3& v : x) m += v(axis);
  return m / static_cast<double>(x.size());
}
double variance_axis(const std::vector<Vec3>& x, int axis) {
  const double m = mean_axis(x, axis);
  double s = 0.0;
  for (const Vec3& v : x) s += (v(axis) - m) * (v(axis) - m);
  return s / static_cast<double>(x.size() - 1);
}
// (n-1) s^2 / sigma^2 ~ chi2(n-1): for large n, s^2 / sigma^2 ~ N(1, 2 / (n-1)).
void expect_variance(const std::vector<Vec3>& x, double sigma, double effective_n, const char* what) {
  for (int a = 0; a < 3; ++a) {
    const double ratio = variance_axis(x, a) / (sigma * sigma);
    EXPECT_NEAR(ratio, 1.0, kZ * std::sqrt(2.0 / (effective_n - 1.0))) << what << " axis " << a;
  }
}
double lag1_autocorrelation(const std::vector<Vec3>& x, int axis) {
  const double m = mean_axis(x, axis);
  double num = 0.0, den = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    den += (x[k](axis) - m) * (x[k](axis) - m);
    if (k + 1 < x.size()) num += (x[k](axis) - m) * (x[k + 1](axis) - m);
  }
  return num / den;
}

TEST(ImuSimulatorStatistics, WhiteNoiseHasTheConfiguredDiscreteStd) {
  constexpr int n = 200'000;  // 4000 s at 50 Hz
  const auto truth = synthetic_truth(n);
  const auto imu = run(with(all_off(), {{"gyro_arw_deg_sqrt_h", "0.05"}, {"accel_white_ug_sqrt_hz", "100"}}), truth, 7);
  ASSERT_EQ(imu.size(), truth.size());
  const Errors e = errors_of(imu, truth);
  const double dt = 0.02;
  const double sigma_g = 0.05 * kDegToRad / 60.0 / std::sqrt(dt);  // ARW [rad/sqrt(s)] / sqrt(dt)
  const double sigma_a = 100e-6 * 9.80665 / std::sqrt(dt);
  expect_variance(e.gyro, sigma_g, n, "gyro white");
  expect_variance(e.accel, sigma_a, n, "accel white");
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(mean_axis(e.gyro, a), 0.0, kZ * sigma_g / std::sqrt(n));
    EXPECT_NEAR(lag1_autocorrelation(e.gyro, a), 0.0, kZ / std::sqrt(n));  // white: uncorrelated in time
  }
}

TEST(ImuSimulatorStatistics, MarkovLag1AutocorrelationIsExpMinusDtOverTau) {
  // tau = 1 s so that a 4000 s run holds thousands of correlation times; rho = e^{-0.02} = 0.98020.
  constexpr int n = 200'000;
  const auto truth = synthetic_truth(n);
  const auto imu = run(with(all_off(), {{"gyro_markov_sigma_deg_h", "1"}, {"gyro_markov_tau_s", "1"},
                                        {"accel_markov_sigma_mg", "1"}, {"accel_markov_tau_s", "1"}}),
                       truth, 11);
  const Errors e = errors_of(imu, truth);
  const double rho = std::exp(-0.02 / 1.0);
  const double rho_sd = std::sqrt((1.0 - rho * rho) / n);  // asymptotic std of the lag-1 estimator for AR(1)
  const double n_eff = n * (1.0 - rho * rho) / (1.0 + rho * rho);  // for the variance of an AR(1) sample
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(lag1_autocorrelation(e.gyro, a), rho, kZ * rho_sd) << "axis " << a;
    EXPECT_NEAR(lag1_autocorrelation(e.accel, a), rho, kZ * rho_sd) << "axis " << a;
  }
  expect_variance(e.gyro, 1.0 * kDegH, n_eff, "gyro markov stationary");
  expect_variance(e.accel, 1.0 * kMg, n_eff, "accel markov stationary");
}

TEST(ImuSimulatorStatistics, MarkovInnovationsAtThePapersTauAreExact) {
  // At T = 300 s a run is too short to see the stationary variance, but the discrete innovations
  // x_k+1 - e^{-dt/T} x_k must be white with std sigma sqrt(1 - e^{-2 dt/T}) (exact AR(1), not Euler).
  ImuErrorConfig config;
  config.gyro_markov_sigma = 1.0 * kDegH;
  config.gyro_markov_tau = 300.0;
  config.accel_markov_sigma = 1.0 * kMg;
  config.accel_markov_tau = 300.0;
  ImuErrorModel model;
  model.reset(config, 99);
  const double dt = 0.02, rho = std::exp(-dt / 300.0);
  std::vector<Vec3> innov_g, innov_a;
  model.step(dt);
  Vec3 prev_g = model.gyro_markov(), prev_a = model.accel_markov();
  constexpr int n = 100'000;
  for (int k = 0; k < n; ++k) {
    model.step(dt);
    innov_g.push_back(model.gyro_markov() - rho * prev_g);
    innov_a.push_back(model.accel_markov() - rho * prev_a);
    prev_g = model.gyro_markov();
    prev_a = model.accel_markov();
    EXPECT_EQ(model.gyro_white(), Vec3::Zero());
  }
  expect_variance(innov_g, 1.0 * kDegH * std::sqrt(1.0 - rho * rho), n, "gyro markov innovation");
  expect_variance(innov_a, 1.0 * kMg * std::sqrt(1.0 - rho * rho), n, "accel markov innovation");
}

TEST(ImuSimulatorStatistics, MarkovInitialStateIsStationaryAcrossSeeds) {
  ImuErrorConfig config;
  config.gyro_markov_sigma = 1.0 * kDegH;
  std::vector<Vec3> first;
  for (std::uint64_t seed = 0; seed < 4000; ++seed) {
    ImuErrorModel model;
    model.reset(config, seed);
    model.step(0.02);
    first.push_back(model.gyro_markov());
  }
  expect_variance(first, 1.0 * kDegH, 4000, "gyro markov at t = 0");
}

TEST(ImuSimulatorStatistics, ConstantBiasIsConstantOverTheRunAndHasTheConfiguredSigmaOverSeeds) {
  const auto truth = synthetic_truth(3000);
  const auto overrides = with(all_off(), {{"gyro_bias_sigma_deg_h", "1"}, {"accel_bias_sigma_mg", "2"},
                                          {"gyro_bias_fixed_deg_h", "[10, 0, -5]"}});
  const auto imu = run(overrides, truth, 5);
  const Errors e = errors_of(imu, truth);
  for (std::size_t k = 1; k < e.gyro.size(); ++k) {
    // Equal to rounding of the additions onto the varying truth (|truth| < 10, so < 4 ulp of 10).
    EXPECT_LT((e.gyro[k] - e.gyro[0]).norm(), 1e-14);
    EXPECT_LT((e.accel[k] - e.accel[0]).norm(), 1e-14);
  }
  // Across seeds: the random part is N(0, sigma^2) per axis, the fixed part is added as given.
  std::vector<Vec3> gyro_draws, accel_draws;
  ImuErrorConfig config;
  config.gyro_bias_sigma = 1.0 * kDegH;
  config.gyro_bias_fixed = Vec3(10.0, 0.0, -5.0) * kDegH;
  config.accel_bias_sigma = 2.0 * kMg;
  for (std::uint64_t seed = 1000; seed < 5000; ++seed) {
    ImuErrorModel model;
    model.reset(config, seed);
    gyro_draws.push_back(model.gyro_bias() - config.gyro_bias_fixed);
    accel_draws.push_back(model.accel_bias());
  }
  expect_variance(gyro_draws, 1.0 * kDegH, 4000, "gyro bias over seeds");
  expect_variance(accel_draws, 2.0 * kMg, 4000, "accel bias over seeds");
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(mean_axis(gyro_draws, a), 0.0, kZ * kDegH / std::sqrt(4000.0));
}

TEST(ImuSimulatorExactness, ZeroSigmasAndIdealReproduceTheTruthExactly) {
  const auto truth = synthetic_truth(1000);
  for (const auto& overrides : {all_off(), std::map<std::string, std::string>{{"ideal", "true"}}}) {
    const auto imu = run(overrides, truth, 3);
    ASSERT_EQ(imu.size(), truth.size());
    for (std::size_t k = 0; k < imu.size(); ++k) {
      EXPECT_EQ(imu[k].t, truth[k].t);
      EXPECT_EQ(imu[k].gyro, truth[k].omega_b);
      EXPECT_EQ(imu[k].accel, truth[k].f_b);
    }
  }
}

TEST(ImuSimulatorExactness, DefaultsOnThePaperFlightAreThePapersErrorLevels) {
  PaperTrajectory trajectory;
  ASSERT_TRUE(trajectory.configure(params_from_yaml(PaperTrajectory::kParams)).is_ok());
  RunContext context;
  context.t_end = 300 * kNanosPerSecond;
  ASSERT_TRUE(trajectory.start(context).is_ok());
  RecordingEmitter truth_out;
  ASSERT_TRUE(trajectory.generate(truth_out).is_ok());
  const auto truth = truth_out.of<PoseSample>();
  ASSERT_EQ(truth.size(), truth_out.samples.size());
  const auto imu = run({}, truth, 2019);
  ASSERT_EQ(imu.size(), truth.size());
  const Errors e = errors_of(imu, truth);
  // Gyro: constant (1 deg/h) + Markov (1 deg/h) -> the 300 s mean is within a few deg/h; the white part has
  // std 0.05 deg/sqrt(h) / sqrt(0.02 s) = 21 deg/h per sample.
  for (int a = 0; a < 3; ++a) {
    EXPECT_LT(std::abs(mean_axis(e.gyro, a)), 6.0 * kDegH);
    EXPECT_LT(std::abs(mean_axis(e.accel, a)), 6.0 * kMg);
  }
  // Accelerometer: Markov only by default (accel_white 0, accel_bias_sigma 0): sample-to-sample changes are the
  // AR(1) innovations, std 1 mg sqrt(1 - e^{-2 dt/T}) = 1.1e-5 mg, plus rounding onto |f_b| ~ 10 m/s^2.
  const double innovation_sd = kMg * std::sqrt(-std::expm1(-2.0 * 0.02 / 300.0));
  double max_step = 0.0;
  for (std::size_t k = 1; k < e.accel.size(); ++k) {
    max_step = std::max(max_step, (e.accel[k] - e.accel[k - 1]).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_step, kZ * innovation_sd + 1e-14);
  EXPECT_GT(max_step, innovation_sd);
  expect_variance(e.gyro, 0.05 * kDegToRad / 60.0 / std::sqrt(0.02), 15001, "default gyro white");
}

TEST(ImuSimulatorReproducibility, SameSeedGivesIdenticalBytesAndAnotherSeedDoesNot) {
  const auto truth = synthetic_truth(5000);
  const auto overrides = with(all_off(), {{"gyro_bias_sigma_deg_h", "1"}, {"gyro_markov_sigma_deg_h", "1"},
                                          {"gyro_arw_deg_sqrt_h", "0.05"}, {"accel_markov_sigma_mg", "1"},
                                          {"accel_white_ug_sqrt_hz", "50"}, {"accel_bias_sigma_mg", "1"}});
  const auto a = run(overrides, truth, 42), b = run(overrides, truth, 42), c = run(overrides, truth, 43);
  ASSERT_EQ(a.size(), b.size());
  bool any_differs = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(std::memcmp(a[k].gyro.data(), b[k].gyro.data(), sizeof(double) * 3), 0);
    EXPECT_EQ(std::memcmp(a[k].accel.data(), b[k].accel.data(), sizeof(double) * 3), 0);
    any_differs = any_differs || a[k].gyro != c[k].gyro || a[k].accel != c[k].accel;
  }
  EXPECT_TRUE(any_differs);
}

TEST(ImuSimulatorReproducibility, GeneratorIsSplitmixSeededAndNormalsAreStandard) {
  // splitmix64 against its published first output for state 0 (0xE220A8397B1DCDAF), and the polar method's
  // moments against N(0, 1).
  std::uint64_t state = 0;
  EXPECT_EQ(splitmix64(state), 0xE220A8397B1DCDAFull);
  // The polar method must produce exactly N(0, 1): over 1e6 draws, mean ~ 0, variance ~ 1, kurtosis ~ 3.
  NormalStream s(stream_seed(123, "gyro_white"));
  double m1 = 0, m2 = 0, m4 = 0;
  constexpr int n = 1'000'000;
  for (int i = 0; i < n; ++i) {
    const double x = s.next();
    m1 += x;
    m2 += x * x;
    m4 += x * x * x * x;
  }
  m1 /= n;
  m2 /= n;
  m4 /= n;
  EXPECT_NEAR(m1, 0.0, kZ / std::sqrt(n));
  EXPECT_NEAR(m2, 1.0, kZ * std::sqrt(2.0 / n));
  EXPECT_NEAR(m4, 3.0, kZ * std::sqrt(96.0 / n));  // Var(x^4) = 105 - 9 = 96
}

TEST(ImuSimulatorReproducibility, EachErrorSourceHasItsOwnStream) {
  const auto truth = synthetic_truth(5000);
  const auto markov_only = errors_of(run(with(all_off(), {{"gyro_markov_sigma_deg_h", "1"}}), truth, 8), truth);
  const auto white_only = errors_of(run(with(all_off(), {{"gyro_arw_deg_sqrt_h", "0.05"}}), truth, 8), truth);
  const auto both = errors_of(
      run(with(all_off(), {{"gyro_markov_sigma_deg_h", "1"}, {"gyro_arw_deg_sqrt_h", "0.05"}}), truth, 8), truth);
  // Enabling the ARW does not change the Markov numbers (and vice versa): the errors simply add.
  for (std::size_t k = 0; k < truth.size(); ++k) {
    EXPECT_LT((both.gyro[k] - markov_only.gyro[k] - white_only.gyro[k]).norm(), 1e-15) << k;
  }
  // Doubling one sigma doubles exactly that source, and leaves the accelerometer's bytes untouched.
  const auto base = with(all_off(), {{"gyro_arw_deg_sqrt_h", "0.05"}, {"accel_markov_sigma_mg", "1"},
                                     {"accel_white_ug_sqrt_hz", "50"}, {"gyro_bias_sigma_deg_h", "1"}});
  const auto a = run(base, truth, 9);
  const auto b = run(with(base, {{"gyro_arw_deg_sqrt_h", "0.1"}}), truth, 9);
  const auto c = run(with(base, {{"gyro_bias_sigma_deg_h", "0"}}), truth, 9);
  const auto ea = errors_of(a, truth), eb = errors_of(b, truth), ec = errors_of(c, truth);
  const Vec3 bias = ea.gyro[0] - ec.gyro[0];  // the constant bias alone
  for (std::size_t k = 0; k < truth.size(); ++k) {
    EXPECT_EQ(std::memcmp(a[k].accel.data(), b[k].accel.data(), sizeof(double) * 3), 0);
    EXPECT_EQ(std::memcmp(a[k].accel.data(), c[k].accel.data(), sizeof(double) * 3), 0);
    EXPECT_LT((eb.gyro[k] - bias - 2.0 * (ea.gyro[k] - bias)).norm(), 1e-14);
    EXPECT_LT((ea.gyro[k] - ec.gyro[k] - bias).norm(), 1e-15);  // removing the bias leaves the white noise as is
  }
}

TEST(ImuSimulatorInterface, DecimationKeepsEveryNthSample) {
  const auto truth = synthetic_truth(1001);
  const auto imu = run(with(all_off(), {{"decimation", "5"}}), truth, 1);
  ASSERT_EQ(imu.size(), 201u);
  for (std::size_t k = 0; k < imu.size(); ++k) {
    EXPECT_EQ(imu[k].t, truth[5 * k].t);
    EXPECT_EQ(imu[k].gyro, truth[5 * k].omega_b);
  }
  // White noise scales with the decimated interval (0.1 s): std = ARW / sqrt(0.1).
  const auto long_truth = synthetic_truth(500'000);
  const auto noisy = run(with(all_off(), {{"decimation", "5"}, {"gyro_arw_deg_sqrt_h", "0.05"}}), long_truth, 1);
  std::vector<Vec3> err;
  for (std::size_t k = 0; k < noisy.size(); ++k) err.push_back(noisy[k].gyro - long_truth[5 * k].omega_b);
  expect_variance(err, 0.05 * kDegToRad / 60.0 / std::sqrt(0.1), static_cast<double>(err.size()), "decimated");
}

TEST(ImuSimulatorInterface, TheDeclarationRefusesWhatTheSimulatorCannotRun) {
  // Checked by the engine when it reads the node (the simulator re-checks nothing declared): each message names the
  // key and the violated bound.
  struct Case {
    const char* yaml;
    const char* message;
  };
  const Case cases[] = {
      {"decimation: 0", "decimation = 0; violated constraint: 1 <= decimation <= 1000000"},
      {"gyro_markov_tau_s: 0", "gyro_markov_tau_s = 0; violated constraint: gyro_markov_tau_s >= 1e-06"},
      {"accel_markov_tau_s: 0", "accel_markov_tau_s = 0; violated constraint: accel_markov_tau_s >= 1e-06"},
      {"gyro_bias_fixed_deg_h: [1, 2]", "gyro_bias_fixed_deg_h: expected 3 numbers, found 2"},
  };
  for (const Case& c : cases) {
    const std::string errors = slvnav::testing::param_errors(ImuSimulator::kParams, c.yaml);
    EXPECT_NE(errors.find(c.message), std::string::npos) << c.yaml << ": " << errors;
  }
  EXPECT_EQ(slvnav::testing::param_errors(ImuSimulator::kParams, yaml_text(all_off())), "");
}

TEST(ImuSimulatorInterface, TruthWithoutRatesIsAClearError) {
  ImuSimulator sim;
  ASSERT_TRUE(sim.configure(params_from_yaml(ImuSimulator::kParams)).is_ok());
  RunContext context;
  ASSERT_TRUE(sim.start(context).is_ok());
  PoseSample pose;
  pose.t = Timestamp{123} * 20'000'000;
  pose.flags = PoseSample::kHasVelocity;  // a motion-capture pose: no rates
  RecordingEmitter out;
  const Status s = sim.consume(0, pose, out);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("input 'truth'"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("kHasRates"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("2.46"), std::string::npos) << s.message();  // names the sample's time
  EXPECT_TRUE(out.samples.empty());

  ImuSample wrong_kind;
  const Status k = sim.consume(0, wrong_kind, out);
  ASSERT_FALSE(k.is_ok());
  EXPECT_NE(k.message().find("'imu'"), std::string::npos) << k.message();
}

TEST(ImuSimulatorInterface, OutOfOrderTruthIsAClearError) {
  ImuSimulator sim;
  ASSERT_TRUE(sim.configure(params_from_yaml(ImuSimulator::kParams)).is_ok());
  ASSERT_TRUE(sim.start(RunContext{}).is_ok());
  auto truth = synthetic_truth(3);
  RecordingEmitter out;
  ASSERT_TRUE(sim.consume(0, truth[1], out).is_ok());
  const Status s = sim.consume(0, truth[0], out);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("not after the previous"), std::string::npos) << s.message();
}

TEST(ImuSimulatorInterface, SingleTruthSampleIsEmittedWithAWarning) {
  const auto truth = synthetic_truth(1);
  ImuSimulator sim;
  ASSERT_TRUE(sim.configure(params_from_yaml(ImuSimulator::kParams)).is_ok());
  RecordingReporter reporter;
  RunContext context;
  context.reporter = &reporter;
  ASSERT_TRUE(sim.start(context).is_ok());
  RecordingEmitter out;
  ASSERT_TRUE(sim.consume(0, truth[0], out).is_ok());
  EXPECT_TRUE(out.samples.empty());  // waits for the interval
  ASSERT_TRUE(sim.finish(out).is_ok());
  ASSERT_EQ(out.samples.size(), 1u);
  EXPECT_EQ(reporter.warnings.size(), 1u);
}

}  // namespace
}  // namespace slvnav::paper_sim
