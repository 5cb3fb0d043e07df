// Graph validation: each invalid fixture in data/invalid states (in "# expect:" lines) the messages it must
// produce, and optionally (in "# problems: N") how many; the valid graph builds.
#include "invalid_fixtures.hpp"
#include "test_support.hpp"

#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <fstream>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

TEST(Graph, ValidGraphBuildsWithInheritanceAndUnits) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = build_plan_from_tree(
      [] {
        Diagnostics d;
        return load_config_file(testing::data_file("valid/basic.yaml"), d);
      }(),
      testing::data_file("valid/basic.yaml"), r);
  ASSERT_EQ(plan.nodes.size(), 3u);
  EXPECT_EQ(plan.seed, 7u);
  EXPECT_DOUBLE_EQ(plan.duration_s, 20.0);
  ASSERT_EQ(plan.methods.size(), 4u);
  const MethodSpec& fused = plan.methods[1];
  EXPECT_EQ(fused.name, "fused");
  ASSERT_NE(fused.filter, nullptr);
  EXPECT_EQ(fused.filter->type_name, "test_kf");
  EXPECT_DOUBLE_EQ(fused.initial.position_error.x(), 0.5);  // inherited
  ASSERT_EQ(fused.aiding.size(), 1u);
  EXPECT_DOUBLE_EQ(fused.aiding[0].model_params.real("sigma"), 0.05);
  EXPECT_DOUBLE_EQ(plan.methods[2].aiding[0].latency_s, 0.005);
  EXPECT_EQ(plan.methods[3].kind, MethodSpec::Kind::kPoseChannel);
  EXPECT_EQ(plan.channel_name(plan.reference), "truth.truth");
  EXPECT_NE(plan.nodes[0].seed, plan.nodes[1].seed);
  EXPECT_EQ(plan.config_hash.size(), 16u);
  // fused (and fused_latency, inheriting it) fuse copies of the reference's samples and say so explicitly.
  EXPECT_FALSE(plan.methods[0].fuses_reference);
  EXPECT_TRUE(plan.methods[1].fuses_reference);
  EXPECT_TRUE(plan.methods[2].fuses_reference);
  EXPECT_FALSE(plan.methods[3].fuses_reference);
  EXPECT_EQ(plan.methods[1].fused_reference_lineage,
            "aiding channel 'fixes': it is computed from the reference: 'fixes.fix' <- 'truth.truth'");
}

/// A method fusing `aiding` with the reference `reference`; `extra` adds method keys after the aiding list.
std::string fusing_graph(const std::string& aiding, const std::string& reference, const std::string& extra) {
  return "schema_version: 1\nscenario:\n  truth: {type: test_truth}\n  imu: {type: test_imu, inputs: {truth: truth}}\n"
         "  fix: {type: test_fix, inputs: {truth: truth}}\n  fix2: {type: test_fix, inputs: {truth: fix}}\n"
         "  other: {type: test_fix, inputs: {truth: truth}, params: {every: 3}}\n"
         "reference: " + reference + "\nmethods:\n"
         "  m: {propagator: {type: test_propagator}, imu: imu, filter: {type: test_kf},\n"
         "      aiding: [{channel: " + aiding + ", model: {type: test_position_model}}]" + extra + "}\n";
}

RunPlan plan_of(const std::string& text) {
  PluginRegistry r = testing::test_registry();
  Diagnostics d;
  const ConfigNode root = parse_config_text(text, "ref.yaml", d);
  EXPECT_TRUE(d.empty()) << d.str();
  return build_plan_from_tree(root, "ref.yaml", r);
}

std::string refusal_of(const std::string& text) {
  try {
    (void)plan_of(text);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.diagnostics().size(), 1u) << e.diagnostics().str();
    return e.diagnostics().str();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return "";
}

// Each method of a long `inherits:` chain is merged once over its base's merge, walking (not recursing): 20000
// levels would overflow the stack of a recursive merge, and re-merging every chain from its root costs n^2 merges.
TEST(Graph, ALongInheritanceChainMergesEveryLevelOnce) {
  const int depth = 20000;
  std::string text = "schema_version: 1\nscenario:\n  truth: {type: test_truth}\n  imu: {type: test_imu, inputs: "
                     "{truth: truth}}\nreference: truth\nmethods:\n"
                     "  m0: {propagator: {type: test_propagator}, imu: imu, initial_state: {position_error_m: [0, 0, 0]}}\n";
  for (int k = 1; k <= depth; ++k) {
    text += "  m" + std::to_string(k) + ": {inherits: m" + std::to_string(k - 1);
    // Every 1000th level overrides the initial position error: the deepest method sees the last override.
    if (k % 1000 == 0) text += ", initial_state: {position_error_m: [" + std::to_string(k) + ", 0, 0]}";
    text += "}\n";
  }
  const RunPlan plan = plan_of(text);
  ASSERT_EQ(plan.methods.size(), static_cast<std::size_t>(depth + 1));
  EXPECT_DOUBLE_EQ(plan.methods[999].initial.position_error.x(), 0.0);
  EXPECT_DOUBLE_EQ(plan.methods[1000].initial.position_error.x(), 1000.0);
  EXPECT_DOUBLE_EQ(plan.methods[static_cast<std::size_t>(depth)].initial.position_error.x(), 20000.0);
  EXPECT_NE(plan.methods.back().propagator, nullptr);  // the type itself lives in plan_of's registry
}

TEST(Graph, FusingTheReferencesSamplesIsRefusedWithoutTheExplicitKey) {
  // The reference itself, a copy of it, a copy of a copy, and a sibling copy as the reference: each is the same
  // samples. Refused at the aiding channel's file:line:col (line 11, after "aiding: [{channel: "), naming the
  // method, the channel, the reference, how they are related and the key to set.
  const std::string key = "set 'score_against_aiding_source: true' in method 'm' to score it anyway";
  const std::string self = refusal_of(fusing_graph("truth", "truth", ""));
  EXPECT_NE(self.find("ref.yaml:11:26: error: method 'm': aiding channel 'truth' carries the samples of the reference "
                      "'truth.truth' (it is the reference 'truth.truth' itself)"), std::string::npos) << self;
  EXPECT_NE(self.find(key), std::string::npos) << self;
  const std::string copy = refusal_of(fusing_graph("fix2", "truth", ""));
  EXPECT_NE(copy.find("ref.yaml:11:26: error: method 'm': aiding channel 'fix2' carries the samples of the reference "
                      "'truth.truth' (it is computed from the reference: 'fix2.fix' <- 'fix.fix' <- 'truth.truth')"),
            std::string::npos) << copy;
  EXPECT_NE(copy.find(key), std::string::npos) << copy;
  const std::string sibling = refusal_of(fusing_graph("fix", "other", ""));
  EXPECT_NE(sibling.find("(it and the reference come from the same samples: 'fix.fix' <- 'truth.truth' and "
                         "'other.fix' <- 'truth.truth')"), std::string::npos) << sibling;
  // The reference derived from the aiding channel is the same samples too.
  EXPECT_NE(refusal_of(fusing_graph("truth", "fix", "")).find("carries the samples of the reference 'fix.fix'"),
            std::string::npos);
  // An explicit false is the default: still refused.
  EXPECT_NE(refusal_of(fusing_graph("fix", "truth", ", score_against_aiding_source: false")).find(key),
            std::string::npos);
}

TEST(Graph, FusingTheReferencesSamplesIsAcceptedAndMarkedWithTheKey) {
  const RunPlan plan = plan_of(fusing_graph("fix2", "truth", ", score_against_aiding_source: true"));
  ASSERT_EQ(plan.methods.size(), 1u);
  EXPECT_TRUE(plan.methods[0].fuses_reference);
  EXPECT_EQ(plan.methods[0].fused_reference_lineage,
            "aiding channel 'fix2': it is computed from the reference: 'fix2.fix' <- 'fix.fix' <- 'truth.truth'");
}

TEST(Graph, TheKeyIsRefusedWhereNothingNeedsIt) {
  // The mark would call independent scores dependent: the key must not be left on a method that needs none.
  const std::string text = "schema_version: 1\nscenario:\n  truth: {type: test_truth}\n"
                           "  imu: {type: test_imu, inputs: {truth: truth}}\nreference: truth\nmethods:\n"
                           "  m: {propagator: {type: test_propagator}, imu: imu, score_against_aiding_source: true}\n";
  const std::string msg = refusal_of(text);
  EXPECT_NE(msg.find("ref.yaml:7:83: error: method 'm': score_against_aiding_source is true, but no aiding channel "
                     "carries the samples of the reference 'truth.truth'; remove the key"),
            std::string::npos) << msg;
}

TEST(Graph, SeedsDependOnNodeNameNotOrder) {
  EXPECT_EQ(derive_seed(7, "imu"), derive_seed(7, "imu"));
  EXPECT_NE(derive_seed(7, "imu"), derive_seed(8, "imu"));
  EXPECT_NE(derive_seed(7, "imu"), derive_seed(7, "slv"));
}

/// A minimal graph with the given text after `seed:` (on line 2, so the value is at 2:7).
std::string seed_graph(const std::string& seed) {
  return "schema_version: 1\nseed: " + seed + "\nscenario:\n  truth: {type: test_truth}\nreference: truth\n"
         "methods:\n  m: {pose_channel: truth}\n";
}

TEST(Graph, SeedTakesEveryUnsigned64BitValueExactly) {
  PluginRegistry r = testing::test_registry();
  const std::pair<const char*, std::uint64_t> cases[] = {
      {"0", 0u},
      {"18446744073709551615", 18446744073709551615ull},  // 2^64 - 1: a double would round it to 2^64
      {"12345678901234567890", 12345678901234567890ull},  // above 2^63, not a multiple of a double's spacing
      {"9223372036854775809", 9223372036854775809ull},    // 2^63 + 1
  };
  for (const auto& [text, value] : cases) {
    Diagnostics d;
    const ConfigNode root = parse_config_text(seed_graph(text), "seed.yaml", d);
    ASSERT_TRUE(d.empty()) << d.str();
    const RunPlan plan = build_plan_from_tree(root, "seed.yaml", r);
    EXPECT_EQ(plan.seed, value) << text;
    EXPECT_EQ(plan.nodes[0].seed, derive_seed(value, "truth")) << text;
  }
}

TEST(Graph, BadSeedsAreRefusedSayingWhatIsAllowed) {
  PluginRegistry r = testing::test_registry();
  for (const char* text : {"-1", "1.5", "18446744073709551616", "abc", "1e3", "0x10", "[1, 2]"}) {
    Diagnostics d;
    const ConfigNode root = parse_config_text(seed_graph(text), "seed.yaml", d);
    ASSERT_TRUE(d.empty()) << d.str();
    try {
      (void)build_plan_from_tree(root, "seed.yaml", r);
      ADD_FAILURE() << "seed: " << text << " was accepted";
    } catch (const ConfigError& e) {
      const std::string msg = e.diagnostics().str();
      const std::string got = std::string(text) == "[1, 2]" ? "got a list" : "got '" + std::string(text) + "'";
      EXPECT_NE(msg.find("seed.yaml:2:7: error: seed must be a whole number from 0 to 18446744073709551615, " + got),
                std::string::npos)
          << msg;
      EXPECT_EQ(e.diagnostics().size(), 1u) << msg;
    }
  }
}

TEST(Graph, EveryInvalidFixtureProducesItsMessages) {
  const fs::path dir(testing::data_file("invalid"));
  int checked = 0;
  for (fs::directory_iterator it(dir), end; it != end; ++it) {
    const std::string path = it->path().string();
    PluginRegistry r = testing::test_registry();
    testing::expect_fixture_refused(path, testing::read_fixture_expectation(path), [&] {
      const RunPlan plan = build_plan(path, r);
      configure_check(plan, r);
    });
    ++checked;
  }
  EXPECT_GE(checked, 15);
}

// ---- evaluation-only channels (the simulator's feature_truth), with the real plugins ----

/// The real plugins of this build (as tests/paper loads them): cross_light_simulator declares the feature_truth port.
PluginRegistry real_plugins() {
  PluginRegistry r;
  r.add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
  r.load();
  return r;
}

TEST(Graph, EvaluationOnlyChannelsAreRefusedToEveryConsumer) {
  // Each fixture in data/evaluation_only wires slv_sim.feature_truth into one kind of consumer (an aiding model, a
  // scenario node's input, the reference, a method's imu, initial state and pose channel); each must be refused at
  // the file:line:col of the link, saying the channel is for evaluation only, and nothing else may be wrong.
  const fs::path dir(testing::data_file("evaluation_only"));
  int checked = 0;
  for (fs::directory_iterator it(dir), end; it != end; ++it) {
    const std::string path = it->path().string();
    const testing::FixtureExpectation want = testing::read_fixture_expectation(path);
    for (const auto& x : want.expects) EXPECT_NE(x.find("for evaluation only"), std::string::npos) << path << ": " << x;
    PluginRegistry r = real_plugins();
    ASSERT_NE(r.find("cross_light_simulator"), nullptr) << "the real plugins are not built in " SLVNAV_BINARY_DIR "/plugins";
    testing::expect_fixture_refused(path, want, [&] {
      const RunPlan plan = build_plan(path, r);
      configure_check(plan, r);
    });
    ++checked;
  }
  EXPECT_GE(checked, 4);
}

TEST(Graph, ChannelsOfAnotherKindMadeFromTheReferenceAreNotItsSamples) {
  // The paper's simulation fuses structured-light frames computed from its truth and scores against that truth:
  // synthesised measurements, not the reference's samples, so no method needs score_against_aiding_source.
  PluginRegistry r = real_plugins();
  for (const char* file : {"/config/paper/compare.yaml", "/config/consistent/compare_all.yaml"}) {
    const RunPlan plan = build_plan(std::string(SLVNAV_SOURCE_DIR) + file, r);
    int aided = 0;
    for (const MethodSpec& m : plan.methods) {
      EXPECT_FALSE(m.fuses_reference) << file << ": " << m.name;
      aided += m.aiding.empty() ? 0 : 1;
    }
    EXPECT_GE(aided, 3) << file;
  }
}

TEST(Graph, ABareSimulatorNameMeansItsObservationsNotItsTruth) {
  // config/paper/compare.yaml writes `observations: slv_sim`: with feature_truth (evaluation only) and
  // floor_features (another kind) beside observations the bare name is still the one port of the consumer's kind
  // it may read. No channel of the plan is the evaluation-only one.
  PluginRegistry r = real_plugins();
  const RunPlan plan = build_plan(std::string(SLVNAV_SOURCE_DIR) + "/config/paper/compare.yaml", r);
  int simulators = 0, solvers = 0;
  for (const ScenarioNode& node : plan.nodes) {
    if (node.type->type_name == "cross_light_simulator") {
      ++simulators;
      ASSERT_EQ(node.type->output_count(), 3u);
      EXPECT_EQ(node.type->output(0).kind, SampleKind::kCrossLight);
      EXPECT_STREQ(node.type->output(1).name, "feature_truth");
      EXPECT_TRUE(evaluation_only(node.type->output(1).kind));
      EXPECT_EQ(node.type->output(2).kind, SampleKind::kFloorFeatures);
    }
    if (node.name == "slv") {
      ++solvers;
      ASSERT_EQ(node.inputs.size(), 1u);
      EXPECT_EQ(plan.channel_name(node.inputs[0]), "slv_sim.observations");
    }
    for (const ChannelRef& in : node.inputs) {
      EXPECT_FALSE(evaluation_only(plan.nodes[static_cast<std::size_t>(in.node)].type->output(static_cast<std::size_t>(in.port)).kind))
          << node.name << " reads " << plan.channel_name(in);
    }
  }
  EXPECT_EQ(simulators, 1);
  EXPECT_EQ(solvers, 1);
  for (const MethodSpec& m : plan.methods) {
    for (const AidingSpec& a : m.aiding) EXPECT_NE(plan.channel_name(a.channel), "slv_sim.feature_truth") << m.name;
  }
}

}  // namespace
}  // namespace slvnav::engine
