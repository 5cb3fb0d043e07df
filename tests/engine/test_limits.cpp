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
            "gap (limits.imu_gaps: refuse fails the run)");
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
  const std::string e = config_error(gap_config("limits: {imu_gaps: split}\n"), r);
  EXPECT_NE(e.find("imu_gaps"), std::string::npos) << e;
}

}  // namespace
}  // namespace slvnav::engine
