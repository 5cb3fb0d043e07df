// Limits that keep a run's clock and memory sane (issue 12 item 5): duration_s within the int64 nanosecond clock,
// the samples a scenario may hold (limits.max_samples), and a reference that covers too little of a method
// (limits.min_reference_coverage). Each is refused naming the file:line:col, the node or the method.
#include "test_support.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/evaluation.hpp>
#include <slvnav/engine/graph.hpp>

#include <gtest/gtest.h>

namespace slvnav::engine {
namespace {

using testing::config_error;
using testing::plan_from_text;

const char* kScenario = "scenario:\n  truth: {type: test_truth}\nreference: truth\nmethods:\n  m: {pose_channel: truth}\n";

TEST(Limits, DurationBeyondTheNanosecondClockIsRefusedAtItsKey) {
  PluginRegistry r = testing::test_registry();
  // 1e10 s is 1e19 ns: from_seconds() overflowed int64 (undefined behaviour), then a misleading message.
  const std::string e = config_error(std::string("schema_version: 1\nduration_s: 1e10\n") + kScenario, r);
  EXPECT_NE(e.find("inline.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("inline.yaml:2:13: error: duration_s = 1e+10; violated constraint: 0 <= duration_s <= 10000000"), std::string::npos) << e;
  EXPECT_NO_THROW(plan_from_text(std::string("schema_version: 1\nduration_s: 1e7\n") + kScenario, r));
}

TEST(Limits, LimitsBlockIsCheckedLikeParameters) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = plan_from_text(std::string("schema_version: 1\n") + kScenario, r);
  EXPECT_EQ(plan.max_samples, 10'000'000u);  // the defaults
  EXPECT_EQ(plan.min_reference_coverage, 0.5);
  const RunPlan set = plan_from_text(
      std::string("schema_version: 1\nlimits: {max_samples: 1234, min_reference_coverage: 0.25}\n") + kScenario, r);
  EXPECT_EQ(set.max_samples, 1234u);
  EXPECT_EQ(set.min_reference_coverage, 0.25);
  std::string e = config_error(std::string("schema_version: 1\nlimits: {max_samples: 0}\n") + kScenario, r);
  EXPECT_NE(e.find("inline.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("max_samples"), std::string::npos) << e;
  e = config_error(std::string("schema_version: 1\nlimits: {min_reference_coverage: 1.5}\n") + kScenario, r);
  EXPECT_NE(e.find("min_reference_coverage = 1.5"), std::string::npos) << e;
  e = config_error(std::string("schema_version: 1\nlimits: {max_sample: 5}\n") + kScenario, r);
  EXPECT_NE(e.find("max_sample"), std::string::npos) << e;
}

TEST(Limits, ScenarioHoldingMoreThanMaxSamplesFailsNamingTheNode) {
  PluginRegistry r = testing::test_registry();
  // test_truth: 100 Hz for 10 s = 1001 samples.
  const RunPlan plan =
      plan_from_text(std::string("schema_version: 1\nlimits: {max_samples: 1000}\n") + kScenario, r);
  try {
    run_comparison(plan, r, {}, 1);
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_EQ(std::string(e.what()),
              "truth.truth: the scenario's streams would hold more than 1000 samples (at t=10000000000 ns; about "
              "400 bytes each), the limit limits.max_samples: lower the node's rate or the run's duration_s, or "
              "raise the limit");
  }
  const RunPlan enough =
      plan_from_text(std::string("schema_version: 1\nlimits: {max_samples: 1001}\n") + kScenario, r);
  EXPECT_NO_THROW(run_comparison(enough, r, {}, 1));
}

// The reference is a second truth that ends after 3 s: it covers 301 of the method's 1001 estimates (a pose
// channel is scored at each of its samples).
const char* kShortReference =
    "scenario:\n  truth: {type: test_truth}\n  ref: {type: test_truth, params: {duration_s: 3}}\n"
    "reference: ref\nmethods:\n  m: {pose_channel: truth}\n";

TEST(Limits, ReferenceCoveringTooLittleOfAMethodIsRefused) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = plan_from_text(std::string("schema_version: 1\n") + kShortReference, r);
  try {
    run_comparison(plan, r, {}, 1);
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_EQ(std::string(e.what()),
              "method 'm': the reference covers only 30.1 % (301 of 1001 estimates; 700 outside the reference's span), "
              "below limits.min_reference_coverage = 0.5: its errors would describe a sliver of the run; give a "
              "reference over the whole run (or lower the limit)");
  }
  // Allowed with a lower limit: scored and warned with the share (on the reference's node).
  const RunPlan lower =
      plan_from_text(std::string("schema_version: 1\nlimits: {min_reference_coverage: 0.3}\n") + kShortReference, r);
  const ComparisonResult res = run_comparison(lower, r, {}, 1);
  EXPECT_EQ(res.evaluations[0].series.size(), 301u);
  EXPECT_EQ(res.evaluations[0].unscored, 700u);
  const auto& warnings = res.scenario.reports[1].warnings;
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("covers only 30 % of method 'm'"), std::string::npos) << warnings[0];
}

TEST(Limits, CoverageCheckJudgesTheEstimatesScored) {
  MethodResult result;
  result.name = "m";
  result.points = 2912;
  Evaluation ev;  // a reference of one row: one estimate scored (RMSE 0.0), 2911 outside
  ev.scored = 1;
  ev.unscored = 2911;
  try {
    check_reference_coverage(result, ev, 0.5);
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("covers only 0.0 % (1 of 2912 estimates; 2911 outside"), std::string::npos)
        << e.what();
  }
  ev.scored = 1456;  // exactly half
  EXPECT_NO_THROW(check_reference_coverage(result, ev, 0.5));
  EXPECT_NO_THROW(check_reference_coverage(result, ev, 0.0));
  EXPECT_NO_THROW(check_reference_coverage(MethodResult{}, Evaluation{}, 0.5));  // no estimates: nothing to judge
}

// An IMU with a 1 s hole (test_truth's samples 300..399 missing at 100 Hz, so its IMU's too).
std::string gap_config(const std::string& limits) {
  return "schema_version: 1\n" + limits +
         "scenario:\n  truth: {type: test_truth, params: {bad_index: 300, bad_kind: gap}}\n"
         "  imu: {type: test_imu, inputs: {truth: truth}}\nreference: truth\nmethods:\n"
         "  m: {propagator: {type: test_propagator}, imu: imu}\n  n: {propagator: {type: test_propagator}, imu: imu}\n";
}

TEST(Limits, ImuGapIsCountedAndWarnedOnceWithItsTime) {
  PluginRegistry r = testing::test_registry();
  const ComparisonResult res = run_comparison(plan_from_text(gap_config(""), r), r, {}, 1);
  const Report& imu = res.scenario.reports[1];
  EXPECT_EQ(imu.counters.at("imu_gaps"), 1);
  ASSERT_EQ(imu.warnings.size(), 1u);  // one channel, two methods: judged once
  EXPECT_EQ(imu.warnings[0],
            "the IMU 'imu.imu' of method 'm': 1 gap(s) longer than 5 times the median step (10.000 ms); the first: "
            "1.010 s before sample 300 (t = 4.000 s into the run); the propagator integrates straight across a "
            "gap (limits.imu_gaps: split integrates it in steps, refuse fails the run)");
  // A factor above the gap's 101 steps calls it none.
  const ComparisonResult wide = run_comparison(plan_from_text(gap_config("limits: {imu_gap_factor: 200}\n"), r), r, {}, 1);
  EXPECT_EQ(wide.scenario.reports[1].counters.count("imu_gaps"), 0u);
  EXPECT_TRUE(wide.scenario.reports[1].warnings.empty());
}

TEST(Limits, ImuGapIsRefusedOnRequest) {
  PluginRegistry r = testing::test_registry();
  try {
    run_comparison(plan_from_text(gap_config("limits: {imu_gaps: refuse}\n"), r), r, {}, 1);
    ADD_FAILURE() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_EQ(std::string(e.what()),
              "the IMU 'imu.imu' of method 'm': 1 gap(s) longer than 5 times the median step (10.000 ms); the first: "
              "1.010 s before sample 300 (t = 4.000 s into the run); refused (limits.imu_gaps: refuse), a "
              "propagator would integrate straight across it");
  }
  const std::string e = config_error(gap_config("limits: {imu_gaps: skip}\n"), r);
  EXPECT_NE(e.find("imu_gaps"), std::string::npos) << e;
  EXPECT_NE(e.find("split"), std::string::npos) << e;  // the choices are listed
}

// The output rows (10 Hz) of method m whose times lie strictly inside the gap (3.0 s, 4.0 s) of test_truth's IMU.
std::size_t rows_inside_gap(const ComparisonResult& res) {
  std::size_t n = 0;
  for (const TrajectoryPoint& p : res.methods[0].trajectory) {
    const double t = to_seconds(p.t - res.scenario.t0);
    n += t > 3.0 + 1e-6 && t < 4.0 - 1e-6;
  }
  return n;
}

TEST(Limits, ImuGapIsSplitIntoMedianStepsOnRequest) {
  PluginRegistry r = testing::test_registry();
  const ComparisonResult split = run_comparison(plan_from_text(gap_config("limits: {imu_gaps: split}\n"), r), r, {}, 1);
  const Report& imu = split.scenario.reports[1];
  EXPECT_EQ(imu.counters.at("imu_gaps"), 1);
  ASSERT_EQ(imu.warnings.size(), 1u);
  EXPECT_NE(imu.warnings[0].find("; split (limits.imu_gaps: split): each gap is integrated in steps of the median "
                                 "step on rates interpolated across it"),
            std::string::npos)
      << imu.warnings[0];
  for (const MethodResult& m : split.methods) {
    EXPECT_EQ(m.report.counters.at("imu_gaps_split"), 1) << m.name;
    EXPECT_EQ(m.report.counters.at("imu_gap_steps"), 101) << m.name;  // 1.010 s in 10 ms steps
  }
  // Integrated in steps, the gap has its output rows (every 0.1 s); straight across, it has none.
  EXPECT_EQ(rows_inside_gap(split), 9u);
  const ComparisonResult warn = run_comparison(plan_from_text(gap_config(""), r), r, {}, 1);
  EXPECT_EQ(rows_inside_gap(warn), 0u);
  EXPECT_EQ(warn.methods[0].report.counters.count("imu_gaps_split"), 0u);
  // Both end the same flight at the same state: the test IMU is ideal and its rates are the same on both sides.
  EXPECT_LT((split.methods[0].trajectory.back().p_w - warn.methods[0].trajectory.back().p_w).norm(), 1e-9);
}

// The position covariance at the first output row after test_truth's gap (t = 4 s), for a method with `propagator`
// and `filter`, no aiding used (an outage over the whole flight), with or without the gap, under `limits`.
Vec3 p_pos_after_gap(const PluginRegistry& r, const std::string& propagator, const std::string& filter,
                     bool gap, const std::string& limits) {
  const std::string yaml =
      "schema_version: 1\n" + limits + "scenario:\n  truth: {type: test_truth" +
      (gap ? ", params: {bad_index: 300, bad_kind: gap}" : "") +
      "}\n  imu: {type: test_imu, inputs: {truth: truth}}\n  fixes: {type: test_fix, inputs: {truth: truth}}\n"
      "reference: truth\nmethods:\n  m:\n    propagator: " + propagator + "\n    imu: imu\n    filter: " + filter +
      "\n    score_against_aiding_source: true\n"
      "    aiding: [{channel: fixes, model: {type: test_position_model}, outages_s: [0, 100]}]\n";
  const ComparisonResult res = run_comparison(plan_from_text(yaml, r), r, {}, 1);
  for (const TrajectoryPoint& p : res.methods[0].trajectory)
    if (to_seconds(p.t - res.scenario.t0) >= 4.0 - 1e-6) return p.P_pos.diagonal();
  ADD_FAILURE() << "no output row after the gap";
  return Vec3::Zero();
}

// test_propagator adds its velocity noise q dt at the end of each step (a first-order Q_d, as many propagators
// do), so over one step of T it misses the noise's growth into position, q T^3 / 3 per axis. Split, the gap's
// steps are the 10 ms steps of the flight without the gap (same grid, same rates on a straight line), so its
// covariance is that flight's.
TEST(Limits, SplitGapGivesAFirstOrderPropagatorTheCovarianceOfTheFlightWithoutAGap) {
  PluginRegistry r = testing::test_registry();
  const std::string prop = "{type: test_propagator}", kf = "{type: test_kf}";
  const Vec3 whole = p_pos_after_gap(r, prop, kf, false, "");
  const Vec3 split = p_pos_after_gap(r, prop, kf, true, "limits: {imu_gaps: split}\n");
  const Vec3 across = p_pos_after_gap(r, prop, kf, true, "");
  const double q = 1e-4, T = 1.01;  // test_propagator's velocity noise density (m^2/s^3) and the gap's length
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(split[i], whole[i], 1e-12 * whole[i]) << i;
    EXPECT_NEAR(whole[i] - across[i], q * T * T * T / 3.0, 0.02 * q * T * T * T / 3.0) << i;
  }
}

// ins_error_model's accumulation is exact for a constant error dynamics F (Taylor series of expm(F T) and Van Loan's
// Q_d; to 2.5e-8 relative in height over the 1.01 s step), so on a straight line one step across the gap gives the covariance of the flight without it, and split
// changes nothing there; it matters where the attitude or the specific force change across the gap, and for the
// gap's output rows and time updates.
TEST(Limits, InsErrorModelIntegratesAConstantDynamicsGapExactlyEitherWay) {
  PluginRegistry r;
  r.add_search_path(testing::plugin_dir("good"));
  r.add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
  r.load();
  ASSERT_NE(r.find("ins_error_model"), nullptr) << "plugins not built in " SLVNAV_BINARY_DIR "/plugins";
  const std::string prop = "{type: ins_error_model, params: {initial_attitude_sigma_deg: [1, 1, 1]}}";
  const std::string kf = "{type: kalman_filter}";
  const Vec3 whole = p_pos_after_gap(r, prop, kf, false, "");
  const Vec3 split = p_pos_after_gap(r, prop, kf, true, "limits: {imu_gaps: split}\n");
  const Vec3 across = p_pos_after_gap(r, prop, kf, true, "");
  // East and north grow with the tilt errors through gravity, (g phi t^2 / 2)^2 = 1.88 m^2 for 1 deg at 4 s.
  EXPECT_GT(whole[0], 1.5);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(split[i], whole[i], 1e-9 * whole[i]) << i;
    EXPECT_NEAR(across[i], whole[i], 1e-7 * whole[i]) << i;  // height: 2.5e-8 (the series' truncation)
  }
}

// The engine's check of what a filter holds (method_runner.cpp check_covariance): test_kf made indefinite at its
// 20th predict is counted at each output point and accepted update from then on and warned once with the time;
// the same filter left alone (not symmetrised, as a third-party filter may be) is not.
TEST(Limits, AFilterWhoseCovarianceIsNoCovarianceIsCountedAndWarnedOnce) {
  PluginRegistry r = testing::test_registry();
  auto run = [&](int after) {
    const std::string yaml =
        "schema_version: 1\nscenario:\n  truth: {type: test_truth}\n  imu: {type: test_imu, inputs: {truth: truth}}\n"
        "  fixes: {type: test_fix, inputs: {truth: truth}}\nreference: truth\nmethods:\n"
        "  m: {propagator: {type: test_propagator}, imu: imu, score_against_aiding_source: true,\n"
        "      filter: {type: test_kf, params: {indefinite_after_predicts: " + std::to_string(after) + "}},\n"
        "      aiding: [{channel: fixes, model: {type: test_position_model}}]}\n";
    return run_comparison(plan_from_text(yaml, r), r, {}, 1).methods[0].report;
  };
  const Report fine = run(0);
  EXPECT_EQ(fine.counters.count("covariance_not_positive_definite"), 0u);
  EXPECT_TRUE(fine.warnings.empty());
  const Report broken = run(20);
  ASSERT_EQ(broken.counters.count("covariance_not_positive_definite"), 1u);
  EXPECT_GT(broken.counters.at("covariance_not_positive_definite"), 1);
  ASSERT_EQ(broken.warnings.size(), 1u);
  EXPECT_EQ(broken.warnings[0].rfind("the filter's covariance is not a covariance (non-finite, asymmetric or not "
                                     "positive definite) ", 0), 0u) << broken.warnings[0];
  EXPECT_NE(broken.warnings[0].find(" at t = "), std::string::npos) << broken.warnings[0];
}

}  // namespace
}  // namespace slvnav::engine
