// The paper's comparison end to end (config/paper/compare.yaml, real plugins): the paper's methods as published
// (no innovation gate, eq 44, fixed R) with margins that a broken filter, sensor or INS cannot pass; beside them our
// safeguarded variants (config/consistent/compare_all.yaml), where the gated fixed-R KF's lock-out is made visible;
// and invalid variants of the configuration, each with the message it must produce.
#include "invalid_fixtures.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

PluginRegistry registry() {
  PluginRegistry r;
  r.add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
  return r;
}

class PaperComparison : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    reg_ = new PluginRegistry(registry());
    plan_ = new RunPlan(build_plan(std::string(SLVNAV_SOURCE_DIR) + "/config/paper/compare.yaml", *reg_));
    result_ = new ComparisonResult(run_comparison(*plan_, *reg_, {}, 2));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete plan_;
    delete reg_;
  }
  static std::size_t index(const std::string& name) {
    for (std::size_t i = 0; i < plan_->methods.size(); ++i)
      if (plan_->methods[i].name == name) return i;
    ADD_FAILURE() << "no method " << name;
    return 0;
  }
  static const ChannelStats& stat(const std::string& method, int channel) {
    return result_->evaluations[index(method)].stats[static_cast<std::size_t>(channel)];
  }
  static double horizontal_rmse(const std::string& m) { return std::hypot(stat(m, 3).rmse, stat(m, 4).rmse); }
  static double accepted_fraction(const std::string& m) {
    const auto& ups = result_->methods[index(m)].updates;
    std::size_t formed = 0, accepted = 0;
    for (const auto& u : ups) {
      formed += u.formed;
      accepted += u.result.accepted;
    }
    return formed ? static_cast<double>(accepted) / static_cast<double>(formed) : 0.0;
  }
  static PluginRegistry* reg_;
  static RunPlan* plan_;
  static ComparisonResult* result_;
};
PluginRegistry* PaperComparison::reg_ = nullptr;
RunPlan* PaperComparison::plan_ = nullptr;
ComparisonResult* PaperComparison::result_ = nullptr;

TEST_F(PaperComparison, InsOnlyPositionDiverges) {
  EXPECT_GT(horizontal_rmse("ins_only"), 50.0);
  EXPECT_GT(stat("ins_only", 5).max_abs, 20.0);  // height
  EXPECT_LT(stat("ins_only", 0).rmse, 0.5);       // while its tilt stays small
}

TEST_F(PaperComparison, SlvOnlyAttitudeWandersButHeightIsAbsolute) {
  EXPECT_GT(std::max(stat("slv_only", 0).rmse, stat("slv_only", 1).rmse), 5.0);
  EXPECT_LT(stat("slv_only", 5).rmse, 0.3);
}

TEST_F(PaperComparison, AdaptiveFilterBeatsBothSingleSystems) {
  // beta = 0.1 on all channels, eq 44 as published (no gate): far better than INS only in position and than SLV
  // only in attitude, with a bounded height while INS-only height diverges.
  EXPECT_LT(horizontal_rmse("beta_0_1"), horizontal_rmse("ins_only") / 3.0);
  for (int c = 0; c < 2; ++c) EXPECT_LT(stat("beta_0_1", c).rmse, stat("slv_only", c).rmse / 20.0) << c;
  EXPECT_LT(stat("beta_0_1", 5).rmse, 0.2);
  EXPECT_LT(stat("beta_0_1", 5).max_abs, 1.0);
  EXPECT_GT(accepted_fraction("beta_0_1"), 0.6);
}

TEST_F(PaperComparison, PaperMethodsAreAsPublished) {
  // The paper's filters have no innovation gate, fixed R0 = the paper's R and eq 44 itself (docs/math.md §7, §11).
  for (const char* m : {"kf", "beta_0_1", "beta_matrix"}) {
    const Params& p = plan_->methods[index(m)].filter_params;
    EXPECT_EQ(p.real("gate_probability"), 1.0) << m;
    EXPECT_EQ(p.real("r_scale"), 1.0) << m;
    if (std::string(m) != "kf") {
      EXPECT_EQ(p.text("estimator"), "paper") << m;
    }
  }
}

TEST_F(PaperComparison, NoGateMeansEveryFormedEpochIsFusedAndThatIsVisible) {
  // Without the gate nothing is rejected: every formed SLV measurement is fused, and the counters say so.
  for (const char* m : {"kf", "beta_0_1", "beta_matrix"}) {
    EXPECT_EQ(accepted_fraction(m), 1.0) << m;
    const auto& counters = result_->methods[index(m)].report.counters;
    ASSERT_TRUE(counters.count("updates_rejected_gate")) << m;
    EXPECT_EQ(counters.at("updates_rejected_gate"), 0) << m;
    EXPECT_GT(counters.at("updates_accepted"), 2000) << m;
    // None of the robust estimator's rules (ours) acts in the paper's methods.
    for (const char* c : {"noise_clamped_floor", "noise_clamped_ceiling", "noise_held_warmup"}) {
      ASSERT_TRUE(counters.count(c)) << m << " " << c;
      EXPECT_EQ(counters.at(c), 0) << m << " " << c;
    }
  }
}

TEST_F(PaperComparison, FixedPaperNoiseWithoutGateWrecksTheAttitude) {
  // The paper's fixed R is far below the real relative-motion noise (docs/math.md §2.9, §10.2): fused without a gate,
  // the KF's tilt error grows an order of magnitude above INS only and its heading error far above the initial
  // 0.5 deg; the beta matrix (horizontal channels fixed at 3 mm, eq 44 on the others) diverges outright.
  EXPECT_GT(std::max(stat("kf", 0).rmse, stat("kf", 1).rmse), 10.0 * stat("ins_only", 0).rmse);
  EXPECT_GT(stat("kf", 2).rmse, 5.0);
  EXPECT_GT(stat("beta_matrix", 0).rmse, 10.0);
  EXPECT_GT(horizontal_rmse("beta_matrix"), horizontal_rmse("ins_only"));
  // beta = 0.1 adapts all six channels to the real noise and is the one of the three that works.
  EXPECT_LT(stat("beta_0_1", 0).rmse, stat("kf", 0).rmse / 10.0);
  EXPECT_LT(stat("beta_0_1", 2).rmse, 1.0);
}

TEST_F(PaperComparison, Eq44PdGuardIsCountedAndRare) {
  // The one addition to eq 44: the PD guard fires only when eq 44's U is not positive definite. It does at
  // start-up, where P0 (e.g. 0.1 m position) dwarfs the paper's U0 (3-7 mm): HPH_ii > (1-beta)/beta U_ii
  // (docs/math.md §6.1, high-risk situation 1). It must stay the exception, not the method.
  const auto& counters = result_->methods[index("beta_0_1")].report.counters;
  ASSERT_TRUE(counters.count("noise_eq44_pd_guard"));
  EXPECT_GE(counters.at("noise_eq44_pd_guard"), 1);
  EXPECT_LT(counters.at("noise_eq44_pd_guard"), counters.at("updates") / 100);
  EXPECT_GE(counters.at("noise_eq44_pd_guard_eigenvalues"), counters.at("noise_eq44_pd_guard"));
  EXPECT_EQ(result_->methods[index("kf")].report.counters.at("noise_eq44_pd_guard"), 0);  // beta = 0: no eq 44
}

// Our safeguards beside the paper's methods (config/consistent/compare_all.yaml): with the chi-square gate, the
// fixed-R KF and the beta matrix (horizontal channels fixed at 3 mm) reject most epochs and lock out, and the
// summary shows it; the robust beta = 0.1 adapts and accepts nearly all.
TEST(SafeguardedVariants, GatedFixedNoiseLocksOutAndThatIsVisible) {
  PluginRegistry r = registry();
  const RunPlan plan = build_plan(std::string(SLVNAV_SOURCE_DIR) + "/config/consistent/compare_all.yaml", r);
  std::map<std::string, int> idx;
  for (std::size_t i = 0; i < plan.methods.size(); ++i) idx[plan.methods[i].name] = static_cast<int>(i);
  for (const char* m : {"kf_gated", "beta_0_1_safeguarded", "beta_matrix_safeguarded"}) {
    ASSERT_TRUE(idx.count(m)) << m;
    const Params& p = plan.methods[static_cast<std::size_t>(idx[m])].filter_params;
    EXPECT_LT(p.real("gate_probability"), 1.0) << m;
    if (std::string(m) != "kf_gated") {
      EXPECT_EQ(p.text("estimator"), "robust") << m;
    }
  }
  const ComparisonResult res =
      run_comparison(plan, r, {idx["kf_gated"], idx["beta_0_1_safeguarded"], idx["beta_matrix_safeguarded"]}, 2);
  const auto accepted = [&](std::size_t k) {
    std::size_t formed = 0, ok = 0;
    for (const auto& u : res.methods[k].updates) {
      formed += u.formed;
      ok += u.result.accepted;
    }
    return formed ? static_cast<double>(ok) / static_cast<double>(formed) : 0.0;
  };
  ASSERT_EQ(res.methods.size(), 3u);
  EXPECT_EQ(res.methods[0].name, "kf_gated");
  EXPECT_LT(accepted(0), 0.1);
  EXPECT_GT(accepted(1), 0.6);
  EXPECT_LT(accepted(2), 0.2);
  const auto& counters = res.methods[0].report.counters;
  ASSERT_TRUE(counters.count("epochs_rejected_gate"));
  EXPECT_GT(counters.at("epochs_rejected_gate"), 1000);
}

TEST_F(PaperComparison, ConsistencyIsReportedForEveryFilteredMethod) {
  for (const char* m : {"kf", "beta_0_1", "beta_matrix"}) {
    EXPECT_GT(result_->evaluations[index(m)].mean_nees_att, 0.0) << m;
    EXPECT_GT(result_->evaluations[index(m)].mean_nees_pos, 0.0) << m;
  }
  // The paper's model treats relative data as absolute (docs/math.md §5.4): its position NEES is far above 3.
  EXPECT_GT(result_->evaluations[index("beta_0_1")].mean_nees_pos, 30.0);
}

TEST_F(PaperComparison, SameSeedSameNumbersAndAnotherSeedOthers) {
  const ComparisonResult again = run_comparison(*plan_, *reg_, {static_cast<int>(index("beta_0_1"))}, 1);
  const auto& a = result_->methods[index("beta_0_1")].trajectory;
  const auto& b = again.methods[0].trajectory;
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i].p_w, b[i].p_w) << i;
  const ComparisonResult other = run_comparison(with_seed(*plan_, 7), *reg_, {static_cast<int>(index("beta_0_1"))}, 1);
  EXPECT_NE(other.methods[0].trajectory.back().p_w, a.back().p_w);
}

TEST(PaperDropout, AdaptiveFilterDeadReckonsThroughAnOutageAndRecovers) {
  // A 30 s SLV outage in the middle of the flight (aiding outages_s): the filter dead-reckons, its covariance
  // grows, and the height is pulled back within the first seconds after the measurements return.
  PluginRegistry r = registry();
  const fs::path cfg = fs::temp_directory_path() / fs::unique_path("slvnav-outage-%%%%%%.yaml");
  {
    std::ofstream out(cfg.string());
    out << "include: " << SLVNAV_SOURCE_DIR << "/config/paper/compare.yaml\nmethods:\n  beta_0_1:\n    aiding:\n"
        << "      - {channel: slv, model: {type: relative_pose_paper}, outages_s: [100, 130]}\n";
  }
  const RunPlan plan = build_plan(cfg.string(), r);
  fs::remove(cfg);
  int idx = -1;
  for (std::size_t i = 0; i < plan.methods.size(); ++i)
    if (plan.methods[i].name == "beta_0_1") idx = static_cast<int>(i);
  ASSERT_GE(idx, 0);
  const ComparisonResult res = run_comparison(plan, r, {idx}, 1);
  const MethodResult& m = res.methods[0];
  EXPECT_GT(m.report.counters.at("epochs_in_outage"), 250);
  auto point = [&](double t) -> const TrajectoryPoint& {
    for (const auto& p : m.trajectory)
      if (to_seconds(p.t - res.scenario.t0) >= t) return p;
    return m.trajectory.back();
  };
  const auto err = [&](double t) {
    for (const auto& e : res.evaluations[0].series)
      if (to_seconds(e.t - res.scenario.t0) >= t) return e.e;
    return res.evaluations[0].series.back().e;
  };
  const double sz_before = std::sqrt(point(99.0).P_pos(2, 2)), sz_end = std::sqrt(point(129.9).P_pos(2, 2));
  EXPECT_GT(sz_end, 3.0 * sz_before);                     // the covariance grows while dead reckoning
  EXPECT_LT(std::sqrt(point(140.0).P_pos(2, 2)), sz_end);  // and shrinks when the SLV returns
  EXPECT_LT(std::abs(err(140.0)[5]), 0.3);                 // the height error is pulled back
  for (const auto& u : m.updates) {
    const double t = to_seconds(u.t - res.scenario.t0);
    EXPECT_FALSE(t >= 100.0 && t < 130.0) << "an epoch inside the outage was fused at " << t;
  }
}

TEST(PaperConfig, ConsistentComparisonKeepsThePaperScenarioAndMethods) {
  // config/consistent/compare_all.yaml copies the paper's scenario and five methods (YAML anchors cannot cross an
  // include): the copy must stay identical.
  Diagnostics d;
  const ConfigNode paper = load_config_file(std::string(SLVNAV_SOURCE_DIR) + "/config/paper/compare.yaml", d);
  const ConfigNode all = load_config_file(std::string(SLVNAV_SOURCE_DIR) + "/config/consistent/compare_all.yaml", d);
  ASSERT_TRUE(d.empty()) << d.str();
  for (const char* key : {"schema_version", "seed", "duration_s", "output", "scenario", "reference"})
    EXPECT_EQ(canonical_text(*paper.find(key)), canonical_text(*all.find(key))) << key;
  int methods = 0;
  for (const auto& m : paper.find("methods")->entries) {
    const ConfigNode* copy = all.find("methods")->find(m.key);
    ASSERT_NE(copy, nullptr) << m.key;
    EXPECT_EQ(canonical_text(m.value), canonical_text(*copy)) << m.key;
    ++methods;
  }
  EXPECT_EQ(methods, 5);  // the paper's five, as published
}

TEST(PaperConfig, InvalidVariantsProduceTheirMessages) {
  const fs::path dir = fs::path(SLVNAV_TEST_DATA_DIR) / "invalid";
  int checked = 0;
  for (fs::directory_iterator it(dir), end; it != end; ++it) {
    const std::string path = it->path().string();
    PluginRegistry r = registry();
    testing::expect_fixture_refused(path, testing::read_fixture_expectation(path), [&] {
      const RunPlan plan = build_plan(path, r);
      configure_check(plan, r);
    });
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

}  // namespace
}  // namespace slvnav::engine
