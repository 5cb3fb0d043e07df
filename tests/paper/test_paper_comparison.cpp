// The paper's comparison end to end (config/paper/compare.yaml, real plugins): orderings with margins that a
// broken filter, sensor or INS cannot pass, the lock-out of the fixed-R KF made visible, and invalid variants of
// the configuration, each with the message it must produce.
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <fstream>
#include <map>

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
  // beta = 0.1 on all channels, robust estimator (the default): far better than INS only in position and than SLV
  // only in attitude, with a bounded height while INS-only height diverges.
  EXPECT_LT(horizontal_rmse("beta_0_1"), horizontal_rmse("ins_only") / 3.0);
  for (int c = 0; c < 2; ++c) EXPECT_LT(stat("beta_0_1", c).rmse, stat("slv_only", c).rmse / 20.0) << c;
  EXPECT_LT(stat("beta_0_1", 5).rmse, 0.2);
  EXPECT_LT(stat("beta_0_1", 5).max_abs, 1.0);
  EXPECT_GT(accepted_fraction("beta_0_1"), 0.6);
}

TEST_F(PaperComparison, FixedPaperNoiseLocksTheGateAndThatIsVisible) {
  // The paper's fixed R is far below the real relative-motion noise (math.md §2.9, §10.1-10.2): the KF and the
  // beta matrix (horizontal channels fixed at 3 mm) reject most epochs. The summary must show it.
  EXPECT_LT(accepted_fraction("kf"), 0.1);
  EXPECT_LT(accepted_fraction("beta_matrix"), 0.2);
  const auto& counters = result_->methods[index("kf")].report.counters;
  ASSERT_TRUE(counters.count("epochs_rejected_gate"));
  EXPECT_GT(counters.at("epochs_rejected_gate"), 1000);
}

TEST_F(PaperComparison, ConsistencyIsReportedForEveryFilteredMethod) {
  for (const char* m : {"kf", "beta_0_1", "beta_matrix"}) {
    EXPECT_GT(result_->evaluations[index(m)].mean_nees_att, 0.0) << m;
    EXPECT_GT(result_->evaluations[index(m)].mean_nees_pos, 0.0) << m;
  }
  // The paper's model treats relative data as absolute (math.md §5.4): its position NEES is far above 3.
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

TEST(PaperConfig, InvalidVariantsProduceTheirMessages) {
  const fs::path dir = fs::path(SLVNAV_TEST_DATA_DIR) / "invalid";
  int checked = 0;
  for (fs::directory_iterator it(dir), end; it != end; ++it) {
    const std::string path = it->path().string();
    std::ifstream in(path);
    std::vector<std::string> expects;
    for (std::string line; std::getline(in, line);)
      if (line.rfind("# expect: ", 0) == 0) expects.push_back(line.substr(10));
    PluginRegistry r = registry();
    try {
      const RunPlan plan = build_plan(path, r);
      configure_check(plan, r);
      ADD_FAILURE() << path << ": accepted";
    } catch (const ConfigError& e) {
      const std::string text = e.diagnostics().str();
      for (const auto& x : expects) EXPECT_NE(text.find(x), std::string::npos) << path << "\nexpected: " << x << "\ngot:\n" << text;
    }
    ++checked;
  }
  EXPECT_GE(checked, 7);
}

}  // namespace
}  // namespace slvnav::engine
