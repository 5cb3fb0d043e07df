// Motion capture as an aiding source end to end, with the real plugins on EuRoC V1_01 (shipped in config/euroc):
// the shipped configuration config/euroc/v1_01_mocap_aided.yaml accepted with its explicit key and refused without
// it; a fixture refused and accepted the same way; and on the first 40 s, the aided method far below INS only, and
// an injected 50 ms latency compensated exactly (the compensated run is the no-latency run, sample for sample),
// while the same latency left uncompensated gives several times the error and an inconsistent NIS, or, with the
// configuration's gate, a lock-out.
#include "build_plugins.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace slvnav::engine {
namespace {

const std::string kConfig = std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/v1_01_mocap_aided.yaml";
const std::string kFixture = std::string(SLVNAV_TEST_DATA_DIR) + "/fused_without_flag.yaml";

PluginRegistry& registry() { return testing::build_plugins(); }

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

/// `text` with `from` replaced once (it must occur exactly once).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not found";
  if (at == std::string::npos) return text;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "'" << from << "' occurs more than once";
  return text.replace(at, from.size(), to);
}

/// A plan from text read as if it were the file `as_file` (relative data paths resolve against its folder).
RunPlan plan_of(const std::string& text, const std::string& as_file) {
  Diagnostics d;
  const ConfigNode root = parse_config_text(text, as_file, d);
  if (!d.empty()) throw ConfigError(d);
  RunPlan plan = build_plan_from_tree(root, as_file, registry());
  configure_check(plan, registry());
  return plan;
}

std::string refusal(const std::string& text, const std::string& as_file) {
  try {
    (void)plan_of(text, as_file);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.diagnostics().size(), 1u) << e.diagnostics().str();
    return e.diagnostics().str();
  }
  ADD_FAILURE() << as_file << " was accepted without score_against_aiding_source";
  return "";
}

/// "file:line:col" (1-based) of the first occurrence of `value` after `after` in `text`.
std::string position_of(const std::string& text, const std::string& file, const std::string& after,
                        const std::string& value) {
  const std::size_t at = text.find(value, text.find(after));
  const std::size_t line_start = text.rfind('\n', at) + 1;
  const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
  return file + ":" + std::to_string(line) + ":" + std::to_string(at - line_start + 1);
}

const MethodSpec& method(const RunPlan& plan, const std::string& name) {
  for (const MethodSpec& m : plan.methods)
    if (m.name == name) return m;
  throw std::runtime_error("no method " + name);
}

TEST(MocapAided, TheShippedConfigurationSaysItScoresAgainstWhatItFusesAndIsRefusedWithoutTheKey) {
  const RunPlan plan = build_plan(kConfig, registry());
  configure_check(plan, registry());
  EXPECT_FALSE(method(plan, "ins_only").fuses_reference);
  EXPECT_TRUE(method(plan, "mocap_aided").fuses_reference);
  EXPECT_EQ(method(plan, "mocap_aided").fused_reference_lineage,
            "aiding channel 'mocap_link': it is computed from the reference: 'mocap_link.pose' <- 'mocap.pose'");

  const std::string without = replaced(read(kConfig), "    score_against_aiding_source: true\n", "");
  const std::string msg = refusal(without, kConfig);
  EXPECT_NE(msg.find(position_of(without, kConfig, "  mocap_aided:", "mocap_link") +
                     ": error: method 'mocap_aided': aiding channel 'mocap_link' carries the samples of the reference "
                     "'mocap.pose' (it is computed from the reference: 'mocap_link.pose' <- 'mocap.pose')"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("set 'score_against_aiding_source: true' in method 'mocap_aided'"), std::string::npos) << msg;
}

TEST(MocapAided, TheFixtureIsRefusedWithoutTheKeyAndAcceptedWithIt) {
  // data/fused_without_flag.yaml states the message it must produce in its "# expect:" line.
  const std::string text = read(kFixture);
  const std::size_t e = text.find("# expect: ");
  ASSERT_NE(e, std::string::npos);
  const std::string expect = text.substr(e + 10, text.find('\n', e) - e - 10);
  const std::string msg = refusal(text, kFixture);
  EXPECT_NE(msg.find(expect), std::string::npos) << "expected: " << expect << "\ngot: " << msg;
  const RunPlan plan = plan_of(replaced(text, "    filter: {type: kalman_filter}\n",
                                        "    filter: {type: kalman_filter}\n    score_against_aiding_source: true\n"),
                               kFixture);
  EXPECT_TRUE(method(plan, "aided").fuses_reference);
}

/// The shipped configuration on its first 40 s with the link's latency set to `latency_s`, and two more methods:
/// the same filter without compensation (latency_s: 0), with the configuration's gate and with none.
RunPlan latency_plan(const std::string& latency_s) {
  std::string text = replaced(read(kConfig), "schema_version: 1\n", "schema_version: 1\nduration_s: 40\n");
  text = replaced(text, "&mocap_latency_s 0.02", "&mocap_latency_s " + latency_s);
  // Windows beyond the 40 s are warned about (they drop nothing); keep the one inside.
  text = replaced(text, "dropout_windows_s: [30, 31, 75, 75.5, 110, 112]", "dropout_windows_s: [30, 31]");
  text += R"(
  uncompensated:
    inherits: mocap_aided
    aiding:
      - channel: mocap_link
        model:
          type: absolute_pose
          params: {attitude_sigma_deg: *mocap_attitude_noise_deg, position_sigma_mm: *mocap_position_noise_mm}
        latency_s: 0
  uncompensated_no_gate:
    inherits: uncompensated
    filter: {params: {gate_probability: 1}}
)";
  return plan_of(text, kConfig);
}

class MocapLatency : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    late_ = new RunPlan(latency_plan("0.05"));
    on_time_ = new RunPlan(latency_plan("0"));
    late_result_ = new ComparisonResult(run_comparison(*late_, registry(), {}, 2));
    on_time_result_ = new ComparisonResult(run_comparison(*on_time_, registry(), {}, 2));
  }
  static void TearDownTestSuite() {
    delete late_result_;
    delete on_time_result_;
    delete late_;
    delete on_time_;
  }
  static std::size_t index(const std::string& name) {
    for (std::size_t i = 0; i < late_->methods.size(); ++i)
      if (late_->methods[i].name == name) return i;
    ADD_FAILURE() << "no method " << name;
    return 0;
  }
  static double rmse(const std::string& m, int channel) {
    return late_result_->evaluations[index(m)].stats[static_cast<std::size_t>(channel)].rmse;
  }
  static double horizontal(const std::string& m) { return std::hypot(rmse(m, 3), rmse(m, 4)); }
  static double attitude(const std::string& m) { return std::sqrt(rmse(m, 0) * rmse(m, 0) + rmse(m, 1) * rmse(m, 1) + rmse(m, 2) * rmse(m, 2)); }
  static double mean_nis(const std::string& m) {
    double sum = 0.0;
    int n = 0;
    for (const auto& u : late_result_->methods[index(m)].updates) {
      if (!u.formed) continue;
      sum += u.result.nis;
      ++n;
    }
    return n ? sum / n : 0.0;
  }
  static double accepted_share(const std::string& m) {
    std::size_t formed = 0, accepted = 0;
    for (const auto& u : late_result_->methods[index(m)].updates) {
      formed += u.formed;
      accepted += u.result.accepted;
    }
    return formed ? static_cast<double>(accepted) / static_cast<double>(formed) : 0.0;
  }
  static RunPlan* late_;
  static RunPlan* on_time_;
  static ComparisonResult* late_result_;
  static ComparisonResult* on_time_result_;
};
RunPlan* MocapLatency::late_ = nullptr;
RunPlan* MocapLatency::on_time_ = nullptr;
ComparisonResult* MocapLatency::late_result_ = nullptr;
ComparisonResult* MocapLatency::on_time_result_ = nullptr;

TEST_F(MocapLatency, TheLinkDegradesTheStreamAsConfigured) {
  // 40 s of 20 Hz vicon2gt: 801 samples, every second one selected (401), the 1 s window drops 10 of them, about
  // 5 % of the rest are lost at random; the 50 ms latency moves the last selected sample (40.0 s) out of the crop.
  std::size_t node = 0;
  while (late_->nodes[node].name != "mocap_link") ++node;
  const auto& c = late_result_->scenario.reports[node].counters;
  std::printf("mocap_link: in %lld, decimated %lld, window %lld, random %lld, out %lld, recorded %zu\n",
              static_cast<long long>(c.at("samples_in")), static_cast<long long>(c.at("samples_decimated")),
              static_cast<long long>(c.at("dropouts_window")), static_cast<long long>(c.at("dropouts_random")),
              static_cast<long long>(c.at("samples_out")), late_result_->scenario.outputs[node][0].size());
  EXPECT_EQ(c.at("samples_in"), 801);
  EXPECT_EQ(c.at("samples_decimated"), 400);
  EXPECT_EQ(c.at("dropouts_window"), 10);
  EXPECT_GE(c.at("dropouts_random"), 5);  // Binomial(391, 0.05): mean 19.6, sd 4.3
  EXPECT_LE(c.at("dropouts_random"), 40);
  EXPECT_EQ(c.at("samples_out"), 401 - 10 - c.at("dropouts_random"));
  const auto& stream = late_result_->scenario.outputs[node][0];
  EXPECT_EQ(static_cast<std::int64_t>(stream.size()), c.at("samples_out") - 1);
}

TEST_F(MocapLatency, CompensatedTheAidedMethodIsFarBelowInsOnlyAndConsistent) {
  EXPECT_EQ(accepted_share("mocap_aided"), 1.0);
  for (int k = 0; k < 3; ++k) EXPECT_LT(rmse("mocap_aided", k), 0.1) << k;     // deg; measured 0.04-0.07
  for (int k = 3; k < 6; ++k) EXPECT_LT(rmse("mocap_aided", k), 0.005) << k;   // m; measured 1.6-3.1 mm
  EXPECT_LT(horizontal("mocap_aided"), 1e-3 * horizontal("ins_only"));         // INS only: 30 m after 40 s
  const Evaluation& ev = late_result_->evaluations[index("mocap_aided")];
  EXPECT_GT(ev.mean_nees_att, 1.5);  // 3 dof; measured 3.7 and 4.8
  EXPECT_LT(ev.mean_nees_att, 6.0);
  EXPECT_LT(ev.mean_nees_pos, 7.0);
  std::printf("mocap_aided: mean NEES attitude %.2f, position %.2f\n", ev.mean_nees_att, ev.mean_nees_pos);
  EXPECT_GT(mean_nis("mocap_aided"), 4.5);  // 6 rows; measured 6.5
  EXPECT_LT(mean_nis("mocap_aided"), 8.0);
}

TEST_F(MocapLatency, CompensationIsExactTheCompensatedRunIsTheRunWithoutLatency) {
  // The engine fuses each fix at its timestamp minus latency_s with the INS propagated exactly there: with the
  // link's latency fully compensated, every epoch and every output before the last fix equals the on-time run.
  const std::size_t m = index("mocap_aided");
  const MethodResult& late = late_result_->methods[m];
  const MethodResult& on_time = on_time_result_->methods[m];
  ASSERT_GT(late.updates.size(), 300u);
  ASSERT_EQ(on_time.updates.size(), late.updates.size() + 1);  // the fix at 40.0 s arrives after the crop
  for (std::size_t k = 0; k < late.updates.size(); ++k) {
    ASSERT_EQ(late.updates[k].t, on_time.updates[k].t) << k;
    EXPECT_EQ(late.updates[k].result.nis, on_time.updates[k].result.nis) << k;
  }
  const Timestamp last = late.updates.back().t;
  int compared = 0;
  for (std::size_t i = 0; i < late.trajectory.size() && late.trajectory[i].t <= last; ++i) {
    EXPECT_EQ(late.trajectory[i].p_w, on_time.trajectory[i].p_w) << i;
    EXPECT_EQ(late.trajectory[i].C_bw, on_time.trajectory[i].C_bw) << i;
    ++compared;
  }
  EXPECT_GT(compared, 700);
}

TEST_F(MocapLatency, UncompensatedTheSameLatencyGivesSeveralTimesTheErrorAndAnInconsistentFilter) {
  // Without a gate every fix is fused 50 ms late: at this flight's ~0.5 m/s and ~30 deg/s the fixes are off by
  // centimetres and a degree, several times their noise. Measured: horizontal 17 mm vs 3.1 mm, attitude 0.79 vs
  // 0.10 deg (mostly heading), mean NIS 43 vs 6.5 on 6 rows.
  for (const char* m : {"mocap_aided", "uncompensated_no_gate", "uncompensated"}) {
    std::printf("%-22s RMSE roll %.4f pitch %.4f heading %.4f deg, east %.4f north %.4f height %.4f m; "
                "mean NIS %.2f, accepted %.0f %%\n", m, rmse(m, 0), rmse(m, 1), rmse(m, 2), rmse(m, 3), rmse(m, 4),
                rmse(m, 5), mean_nis(m), 100.0 * accepted_share(m));
  }
  EXPECT_EQ(accepted_share("uncompensated_no_gate"), 1.0);
  EXPECT_GT(horizontal("uncompensated_no_gate"), 3.0 * horizontal("mocap_aided"));
  EXPECT_GT(attitude("uncompensated_no_gate"), 3.0 * attitude("mocap_aided"));
  EXPECT_GT(rmse("uncompensated_no_gate", 5), 2.0 * rmse("mocap_aided", 5));
  EXPECT_GT(mean_nis("uncompensated_no_gate"), 4.0 * mean_nis("mocap_aided"));
  // With the configuration's gate the late fixes fail it and the filter locks itself out: metres, not millimetres.
  EXPECT_LT(accepted_share("uncompensated"), 0.5);
  EXPECT_GT(horizontal("uncompensated"), 100.0 * horizontal("mocap_aided"));
}

}  // namespace
}  // namespace slvnav::engine
