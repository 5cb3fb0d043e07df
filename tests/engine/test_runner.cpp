// Scheduler, runner, evaluation and outputs on the engine's test plugins.
#include "test_support.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

using testing::plan_from_text;

RunPlan basic_plan(PluginRegistry& r) {
  Diagnostics d;
  const std::string file = testing::data_file("valid/basic.yaml");
  return build_plan_from_tree(load_config_file(file, d), file, r);
}

std::string read(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Runner, DeadReckoningDriftsAsTheBiasSays) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = basic_plan(r);
  const ComparisonResult res = run_comparison(plan, r, {0}, 1);
  const Evaluation& ev = res.evaluations[0];
  ASSERT_FALSE(ev.series.empty());
  // p error = 0.5 m initial + 0.5 * 0.05 m/s^2 * t^2 along east; t ends at the 20 s crop.
  const ErrorSample& last = ev.series.back();
  const double t = to_seconds(last.t - res.scenario.t0);
  EXPECT_NEAR(t, 20.0, 0.1);
  EXPECT_NEAR(last.e[3], 0.5 + 0.5 * 0.05 * t * t, 1e-6);
  EXPECT_NEAR(last.e[4], 0.0, 1e-9);
  // Output decimated to 10 Hz: 20 s -> 201 points.
  EXPECT_EQ(res.methods[0].trajectory.size(), 201u);
}

TEST(Runner, FilterFusesFixesAtTheirExactTimes) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = basic_plan(r);
  const ComparisonResult res = run_comparison(plan, r, {}, 2);
  const MethodResult& fused = res.methods[1];
  const Stream& fixes = res.scenario.outputs[2][0];
  ASSERT_EQ(fused.updates.size(), fixes.size() - 1);  // the fix at t0 precedes the first state update
  for (std::size_t k = 0; k < fused.updates.size(); ++k) {
    EXPECT_EQ(fused.updates[k].t, fixes.time(k + 1));
    EXPECT_TRUE(fused.updates[k].result.accepted);
  }
  // The bias is estimated: the error at the end is far below dead reckoning's 10.5 m.
  EXPECT_LT(std::abs(res.evaluations[1].series.back().e[3]), 0.05);
  EXPECT_GT(res.evaluations[1].mean_nees_pos, 0.0);
  // With 5 ms latency the epochs fall between IMU samples: the engine splits the interval there.
  const MethodResult& lat = res.methods[2];
  ASSERT_FALSE(lat.updates.empty());
  EXPECT_EQ(lat.updates[0].t, fixes.time(1) - from_seconds(0.005));
  EXPECT_LT(std::abs(res.evaluations[2].series.back().e[3]), 0.1);
  // Scoring a pose channel: the fixes are truth samples, so every error is zero.
  EXPECT_EQ(res.evaluations[3].stats[3].max_abs, 0.0);
}

TEST(Runner, ExplicitInitialStateEqualsTheSameStateFromTheReference) {
  PluginRegistry r = testing::test_registry();
  const std::string head =
      "schema_version: 1\nduration_s: 5\nscenario:\n  truth: {type: test_truth}\n"
      "  imu: {type: test_imu, inputs: {truth: truth}, params: {accel_bias_m_s2: 0.05}}\nreference: truth\nmethods:\n";
  const RunPlan plan = plan_from_text(
      head +
          "  from_ref: {propagator: {type: test_propagator}, imu: imu, initial_state: {position_error_m: [0.5, 0, 0]}}\n"
          "  explicit: {propagator: {type: test_propagator}, imu: imu, initial_state: {attitude_deg: [0, 0, 0], "
          "velocity_m_s: [1, 0, 0], position_m: [0, 0, 1], position_error_m: [0.5, 0, 0]}}\n",
      r);
  ASSERT_TRUE(plan.methods[1].initial.explicit_state);
  const ComparisonResult res = run_comparison(plan, r, {}, 2);
  ASSERT_EQ(res.methods[0].trajectory.size(), res.methods[1].trajectory.size());
  for (std::size_t i = 0; i < res.methods[0].trajectory.size(); ++i)
    EXPECT_LT((res.methods[0].trajectory[i].p_w - res.methods[1].trajectory[i].p_w).norm(), 1e-12);
  // An incomplete explicit state is a configuration error.
  EXPECT_THROW(plan_from_text(head + "  m: {propagator: {type: test_propagator}, imu: imu, initial_state: "
                                     "{attitude_deg: [0, 0, 0]}}\n", r),
               ConfigError);
}

TEST(Runner, OutageDeadReckonsGrowsTheCovarianceAndRecovers) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = plan_from_text(
      "schema_version: 1\nduration_s: 20\nscenario:\n  truth: {type: test_truth, params: {duration_s: 30}}\n"
      "  imu: {type: test_imu, inputs: {truth: truth}, params: {accel_bias_m_s2: 0.05}}\n"
      "  fixes: {type: test_fix, inputs: {truth: truth}}\nreference: truth\nmethods:\n"
      "  m: {propagator: {type: test_propagator}, imu: imu, filter: {type: test_kf}, score_against_aiding_source: true,\n"
      "      aiding: [{channel: fixes, model: {type: test_position_model}, outages_s: [5, 12]}]}\n",
      r);
  const ComparisonResult res = run_comparison(plan, r, {}, 1);
  EXPECT_EQ(res.methods[0].report.counters.at("epochs_in_outage"), 70);  // 10 Hz fixes for 7 s
  auto at = [&](double t) -> const TrajectoryPoint& {
    for (const auto& p : res.methods[0].trajectory)
      if (to_seconds(p.t - res.scenario.t0) >= t - 1e-9) return p;
    return res.methods[0].trajectory.back();
  };
  const double sigma_before = std::sqrt(at(4.9).P_pos(0, 0)), sigma_end = std::sqrt(at(11.9).P_pos(0, 0));
  const double sigma_after = std::sqrt(at(19.9).P_pos(0, 0));
  EXPECT_GT(sigma_end, 5 * sigma_before);  // dead reckoning: the covariance grows
  EXPECT_LT(sigma_after, 2 * sigma_before);  // and shrinks again when the fixes return
  EXPECT_LT(std::abs(res.evaluations[0].series.back().e[3]), 0.05);
}

TEST(Runner, OutputsAreIdenticalWhateverTheThreadCount) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = basic_plan(r);
  const fs::path base = fs::temp_directory_path() / fs::unique_path("slvnav-threads-%%%%%%");
  const ComparisonResult a = run_comparison(plan, r, {}, 1);
  const ComparisonResult b = run_comparison(plan, r, {}, 3);
  write_outputs((base / "one").string(), plan, r, a, {});
  write_outputs((base / "three").string(), plan, r, b, {});
  int files = 0;
  for (fs::recursive_directory_iterator it(base / "one"), end; it != end; ++it) {
    if (!fs::is_regular_file(it->path())) continue;
    const fs::path rel = fs::relative(it->path(), base / "one");
    EXPECT_EQ(read(it->path()), read(base / "three" / rel)) << rel;
    ++files;
  }
  EXPECT_GE(files, 1 + 1 + 4 * 3);  // summary, table, per method trajectory.csv/.tum/errors.csv
  EXPECT_TRUE(fs::exists(base / "one" / "fused" / "updates.csv"));
  const std::string tum = read(base / "one" / "fused" / "trajectory.tum");
  EXPECT_EQ(tum.substr(0, 2), "# ");
  fs::remove_all(base);
}

TEST(Runner, NonFiniteAndOutOfOrderSamplesAreDroppedAndCounted) {
  PluginRegistry r = testing::test_registry();
  for (const std::string kind : {"nan", "repeat", "backwards"}) {
    const RunPlan plan = plan_from_text(
        "schema_version: 1\nscenario:\n  truth: {type: test_truth, params: {bad_index: 50, bad_kind: " + kind +
            ", duration_s: 2}}\nreference: truth\nmethods:\n  m: {pose_channel: truth}\n",
        r);
    const ComparisonResult res = run_comparison(plan, r, {}, 1);
    const auto& counters = res.scenario.reports[0].counters;
    const std::string key = kind == "nan" ? "samples_dropped_nonfinite"
                            : kind == "repeat" ? "samples_dropped_repeated" : "samples_dropped_out_of_order";
    ASSERT_EQ(counters.count(key), 1u) << kind;
    EXPECT_EQ(counters.at(key), 1) << kind;
    EXPECT_EQ(res.scenario.outputs[0][0].size(), 200u) << kind;  // 201 emitted, one dropped
    ASSERT_FALSE(res.scenario.reports[0].warnings.empty());
    EXPECT_NE(res.scenario.reports[0].warnings[0].find("truth.truth: dropped a sample"), std::string::npos);
  }
}

TEST(Runner, PluginFailuresNameTheNode) {
  PluginRegistry r = testing::test_registry();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"configure_throws", "bad: configure threw: boom in configure"},
      {"configure_error", "bad: configure: mode_key: refused on purpose"},
      {"generate_throws", "bad: generate threw: boom in generate"},
      {"wrong_port", "bad: emitted on port 3, but type 'test_failing' declares 1 output port(s)"},
      {"wrong_kind", "bad: emitted a pose sample on port 'imu', declared imu"},
  };
  for (const auto& [mode, message] : cases) {
    const RunPlan plan = plan_from_text(
        "schema_version: 1\nscenario:\n  truth: {type: test_truth}\n  bad: {type: test_failing, params: {mode: " + mode +
            "}}\nreference: truth\nmethods:\n  m: {pose_channel: truth}\n",
        r);
    try {
      run_comparison(plan, r, {}, 1);
      ADD_FAILURE() << mode << ": no error";
    } catch (const RuntimeError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << mode << ": " << e.what();
    }
  }
}

TEST(Runner, ScenarioNodesOnSeveralThreadsGiveTheSameStreamsAndTheSameFailure) {
  // truth feeds imu, a and b; c reads a. On three threads imu, a and b run at once, c once a has run.
  PluginRegistry r = testing::test_registry();
  const auto plan_with = [&](const std::string& b_params, const std::string& c_params) {
    return plan_from_text(
        "schema_version: 1\nscenario:\n  truth: {type: test_truth, params: {duration_s: 5}}\n"
        "  imu: {type: test_imu, inputs: {truth: truth}}\n"
        "  a: {type: test_fix, inputs: {truth: truth}, params: {every: 2}}\n"
        "  b: {type: test_fix, inputs: {truth: truth}, params: {every: 3" + b_params + "}}\n"
        "  c: {type: test_fix, inputs: {truth: a}, params: {every: 5" + c_params + "}}\n"
        "reference: truth\nmethods:\n  m: {pose_channel: c}\n",
        r);
  };
  const RunPlan plan = plan_with("", "");
  const ScenarioData one = run_scenario(plan, r, true, 1);
  for (const int threads : {2, 3}) {
    const ScenarioData many = run_scenario(plan, r, true, threads);
    ASSERT_EQ(many.outputs.size(), one.outputs.size());
    for (std::size_t i = 0; i < one.outputs.size(); ++i) {
      for (std::size_t p = 0; p < one.outputs[i].size(); ++p) {
        const Stream& x = one.outputs[i][p];
        const Stream& y = many.outputs[i][p];
        ASSERT_EQ(x.recorded(), y.recorded()) << plan.nodes[i].name;
        ASSERT_EQ(x.released, y.released) << plan.nodes[i].name;
        if (x.released > 0) continue;  // nothing reads it after the scenario (b's fixes)
        StreamReader rx(x), ry(y);
        for (; !rx.done(); rx.next(), ry.next()) ASSERT_EQ(rx.time(), ry.time()) << plan.nodes[i].name;
      }
    }
  }
  // The scenario of `failing` fails on `threads` threads with an error containing `expected`.
  const auto expect_failure = [&](const RunPlan& failing, int threads, const std::string& expected) {
    try {
      run_scenario(failing, r, true, threads);
      ADD_FAILURE() << threads << " threads: no error";
    } catch (const RuntimeError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << threads << " threads: " << e.what();
    }
  };
  for (const int threads : {1, 2, 3}) {
    // b fails; c (after a) may or may not have started: the error is b's, and the run stops.
    expect_failure(plan_with(", fail_at: 40", ""), threads, "b: consume: refused pose 40 on purpose");
    // Both b and c fail, c first in time on several threads: b starts before c (the lowest ready index runs
    // first), and of the failed nodes the first in the plan's order is reported.
    expect_failure(plan_with(", fail_at: 200", ", fail_at: 1"), threads, "b: consume: refused pose 200 on purpose");
  }
}

TEST(Runner, FailedWriteLeavesNoHalfWrittenFolder) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = basic_plan(r);
  const ComparisonResult res = run_comparison(plan, r, {3}, 1);
  const fs::path base = fs::temp_directory_path() / fs::unique_path("slvnav-atomic-%%%%%%");
  fs::create_directories(base);
  // A file where the output folder should go: refused, nothing else written.
  { std::ofstream(base / "taken") << "x"; }
  EXPECT_THROW(write_outputs((base / "taken").string(), plan, r, res, {3}), RuntimeError);
  // An existing result is replaced only by a complete one.
  write_outputs((base / "out").string(), plan, r, res, {3});
  EXPECT_TRUE(fs::exists(base / "out" / "summary.json"));
  write_outputs((base / "out").string(), plan, r, res, {3});
  int entries = 0;
  for (fs::directory_iterator it(base), end; it != end; ++it) ++entries;
  EXPECT_EQ(entries, 2);  // "taken" and "out": no temporary or backup folder left behind
  fs::remove_all(base);
}

}  // namespace
}  // namespace slvnav::engine

namespace slvnav::engine {
namespace {

TEST(Progress, TheLineNamesThePhaseItsCountAndTheTimeLeft) {
  // 20 % of five methods in 3 s: 12 s to go at that rate.
  EXPECT_EQ(format_progress({"methods", 1, 5, 0.2}, 3.0),
            "[########" + std::string(32, ' ') + "]  20%  methods 1/5  about 0:12 left");
  // Nothing to extrapolate from yet (under 1 s, or under 1 %); a single item has no count.
  EXPECT_EQ(format_progress({"scenario", 0, 1, 0.0}, 5.0), "[" + std::string(40, ' ') + "]   0%  scenario");
  EXPECT_EQ(format_progress({"methods", 0, 5, 0.5}, 0.5), "[" + std::string(20, '#') + std::string(20, ' ') +
                                                              "]  50%  methods 0/5");
  // Done: no time left is shown; minutes roll over.
  EXPECT_EQ(format_progress({"Monte Carlo runs", 20, 20, 1.0}, 100.0),
            "[" + std::string(40, '#') + "] 100%  Monte Carlo runs 20/20");
  EXPECT_EQ(format_progress({"Monte Carlo runs", 1, 20, 0.05}, 10.0),
            "[##" + std::string(38, ' ') + "]   5%  Monte Carlo runs 1/20  about 3:10 left");
}

}  // namespace
}  // namespace slvnav::engine
