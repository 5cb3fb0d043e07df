// The three registered filter types: declared defaults, how beta is read, cross-parameter errors naming the
// YAML key, and the counters and lock-out warning reported through the RunContext's Reporter.
#include <slvnav_filters/filter_plugins.hpp>

#include <slvnav/testing.hpp>

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <string>
#include <vector>

namespace slvnav::filters {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;
using FakeReporter = slvnav::testing::RecordingReporter;

TEST(FilterPlugins, DefaultsConfigureAndSetBetaPerKind) {
  KalmanFilterPlugin kf;
  ASSERT_TRUE(kf.configure(params_from_yaml(kKalmanFilterParams)).is_ok());
  for (double b : kf.core().config().noise.beta) EXPECT_EQ(b, 0.0);
  EXPECT_DOUBLE_EQ(kf.core().config().gate_probability, 0.999);
  EXPECT_EQ(kf.core().config().noise.mode, EstimatorMode::kRobust);
  EXPECT_EQ(kf.core().config().gate_order, GateOrder::kAfterAdapt);

  SageHusaFilterPlugin sh;
  ASSERT_TRUE(sh.configure(params_from_yaml(kSageHusaFilterParams)).is_ok());
  for (double b : sh.core().config().noise.beta) EXPECT_DOUBLE_EQ(b, 0.1);

  AdaptiveSageHusaFilterPlugin ash;
  ASSERT_TRUE(ash.configure(params_from_yaml(kAdaptiveSageHusaFilterParams)).is_ok());
  // paper §4.2 / docs/math.md §7; rows past the sixth (pixel-space measurements) take the sixth's.
  ChannelArray paper;
  paper.fill(0.1);
  paper[3] = paper[4] = 0.0;
  EXPECT_EQ(ash.core().config().noise.beta, paper);
  EXPECT_DOUBLE_EQ(ash.core().gate_threshold(6), chi_square_quantile(6, 0.999));
}

TEST(FilterPlugins, CrossParameterErrorsNameTheKey) {
  // Declared (u_min_factor's rule): the engine refuses it with the file position and both keys.
  const std::string e = param_errors(kSageHusaFilterParams, "u_min_factor: 10\nu_max_factor: 2");
  EXPECT_NE(e.find("<test params>:1:15: error: u_min_factor = 10 and u_max_factor = 2; violated constraint: "
                   "u_min_factor <= u_max_factor"),
            std::string::npos)
      << e;
  EXPECT_EQ(param_errors(kSageHusaFilterParams, "u_min_factor: 2\nu_max_factor: 2"), "");

  // Not declarable (0 means "unused"): the plugin checks it and names the key.
  const Params q = params_from_yaml(kAdaptiveSageHusaFilterParams,
                                    "noise_floor_sigma: [0, 0, 0.5, 0, 0, 0]\nnoise_ceiling_sigma: [0, 0, 0.1, 0, 0, 0]");
  AdaptiveSageHusaFilterPlugin ash;
  const Status t = ash.configure(q);
  ASSERT_FALSE(t.is_ok());
  EXPECT_NE(t.message().find("noise_floor_sigma[2]"), std::string::npos) << t.message();
}

TEST(FilterPlugins, GateOffMeansNoThreshold) {
  const Params p = params_from_yaml(kKalmanFilterParams, "gate_probability: 1");
  KalmanFilterPlugin kf;
  ASSERT_TRUE(kf.configure(p).is_ok());
  EXPECT_TRUE(std::isinf(kf.core().gate_threshold(6)));
}

TEST(FilterPlugins, LockoutIsWarnedAndCountersAreReported) {
  const Params p = params_from_yaml(kSageHusaFilterParams, "gate_order: before_adapt");
  SageHusaFilterPlugin sh;
  ASSERT_TRUE(sh.configure(p).is_ok());
  FakeReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(sh.start(ctx).is_ok());
  ErrorMatrix P0 = 1e-6 * ErrorMatrix::Identity();
  ASSERT_TRUE(sh.initialize(P0).is_ok());
  Linearization lin;
  lin.dim = 3;
  lin.H.block<3, 3>(0, 0).setIdentity();
  lin.R.diagonal().head(3).setConstant(1e-8);  // U0 std 1e-4 against a true noise of 1e-2
  std::mt19937 gen(1);
  std::normal_distribution<double> n(0.0, 1e-2);
  ErrorTransition still;
  for (int k = 0; k < 120; ++k) {
    sh.predict(still);
    for (int i = 0; i < 3; ++i) lin.z(i) = n(gen);
    ErrorVector dx;
    sh.update(lin, dx);
  }
  sh.stop();
  ASSERT_EQ(rep.warnings.size(), 1u);
  EXPECT_NE(rep.warnings[0].find("docs/math.md §10.1"), std::string::npos);
  EXPECT_EQ(rep.counters["updates"], 120);
  EXPECT_EQ(rep.counters["updates_rejected_gate"], sh.core().stats().rejected_gate);
  EXPECT_GE(rep.counters["updates_rejected_gate"], 115);
  EXPECT_EQ(rep.counters["updates_accepted"] + rep.counters["updates_rejected_gate"], 120);
}

TEST(FilterPlugins, PaperSettingsReportThePdGuardAndNoSafeguard) {
  // The paper's Sage-Husa filter (estimator: paper, no gate) started with P0 far above U0 (docs/math.md §6.1, high-risk
  // situation 1): eq 44 loses definiteness at the first epoch, the PD guard fires and summary.json counts it; no
  // gate rejection, floor, ceiling or warm-up hold is ever reported.
  const Params p = params_from_yaml(kSageHusaFilterParams, "estimator: paper\ngate_probability: 1");
  SageHusaFilterPlugin sh;
  ASSERT_TRUE(sh.configure(p).is_ok());
  FakeReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(sh.start(ctx).is_ok());
  ASSERT_TRUE(sh.initialize(1e-2 * ErrorMatrix::Identity()).is_ok());  // HPH = 1e-2 >> 9 U0 = 9e-6
  Linearization lin;
  lin.dim = 3;
  lin.H.block<3, 3>(0, 0).setIdentity();
  lin.R.diagonal().head(3).setConstant(1e-6);
  std::mt19937 gen(3);
  std::normal_distribution<double> n(0.0, 1e-3);
  ErrorTransition still;
  for (int k = 0; k < 50; ++k) {
    sh.predict(still);
    for (int i = 0; i < 3; ++i) lin.z(i) = (k == 0 ? 1e-4 : n(gen));  // a small first innovation
    ErrorVector dx;
    EXPECT_TRUE(sh.update(lin, dx).accepted) << k;
  }
  sh.stop();
  EXPECT_GE(rep.counters["noise_eq44_pd_guard"], 1);
  EXPECT_EQ(rep.counters["noise_eq44_pd_guard"], sh.core().stats().eq44_pd_guard);
  EXPECT_GE(rep.counters["noise_eq44_pd_guard_eigenvalues"], rep.counters["noise_eq44_pd_guard"]);
  EXPECT_EQ(rep.counters["updates_accepted"], 50);
  for (const char* c : {"updates_rejected_gate", "noise_clamped_floor", "noise_clamped_ceiling", "noise_held_warmup"})
    EXPECT_EQ(rep.counters[c], 0) << c;
  EXPECT_TRUE(rep.warnings.empty());
}

}  // namespace
}  // namespace slvnav::filters
