// `slvnav config` (effective_config.hpp): the printed configuration builds the same plan as the file it came from,
// on every shipped configuration, and each value names where it came from.
#include "test_support.hpp"
#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/effective_config.hpp>
#include <slvnav/engine/graph.hpp>

#include <boost/filesystem.hpp>
#include "cli_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

using testing::real_plugins;

std::string text(const Params& p) {
  std::ostringstream out;
  out.precision(17);
  for (const auto& [name, v] : p.values()) {
    out << name << "=";
    if (const double* d = std::get_if<double>(&v)) out << *d;
    if (const std::int64_t* i = std::get_if<std::int64_t>(&v)) out << *i;
    if (const bool* b = std::get_if<bool>(&v)) out << *b;
    if (const std::string* s = std::get_if<std::string>(&v)) out << *s;
    if (const auto* c = std::get_if<ChoiceValue>(&v)) out << c->word << "#" << c->index;
    if (const auto* r = std::get_if<std::vector<double>>(&v))
      for (double x : *r) out << x << ",";
    out << ";";
  }
  return out.str();
}

std::string vec(const Vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g", v.x(), v.y(), v.z());
  return buf;
}

/// Everything of a plan that the configuration decides, as text (plugin types by name, parameters in SI).
std::string plan_text(const RunPlan& plan) {
  std::ostringstream out;
  out.precision(17);
  out << "seed " << plan.seed << " duration " << plan.duration_s << " rate " << plan.output_rate_hz << " limits "
      << plan.max_samples << "," << plan.min_reference_coverage << "," << plan.imu_gap_factor << ","
      << static_cast<int>(plan.imu_gaps) << " reference " << plan.reference_name << "\n";
  for (const ScenarioNode& n : plan.nodes) {
    out << "node " << n.name << " " << n.type->type_name << " " << text(n.params) << " seed " << n.seed << " in";
    for (const ChannelRef& c : n.inputs) out << " " << plan.channel_name(c);
    out << "\n";
  }
  for (const MethodSpec& m : plan.methods) {
    out << "method " << m.name << " label '" << m.label << "' kind " << static_cast<int>(m.kind);
    if (m.kind == MethodSpec::Kind::kPoseChannel) {
      out << " pose " << plan.channel_name(m.pose_channel) << "\n";
      continue;
    }
    const InitialStateSpec& i = m.initial;
    out << " propagator " << m.propagator->type_name << " " << text(m.propagator_params) << " imu "
        << plan.channel_name(m.imu) << " tu " << m.time_update_interval_s << " fuses " << m.fuses_reference;
    if (m.filter) out << " filter " << m.filter->type_name << " " << text(m.filter_params);
    out << "\n  initial explicit " << i.explicit_state << " from "
        << (i.explicit_state ? std::string("-") : plan.channel_name(i.from)) << " errors " << vec(i.attitude_error)
        << " " << vec(i.velocity_error) << " " << vec(i.position_error) << " bias ref " << i.bias_from_reference
        << " given " << i.bias_given << " " << vec(i.gyro_bias) << " " << vec(i.accel_bias) << " rest "
        << i.bias_from_rest << i.roll_pitch_from_rest << i.imu_noise_from_rest << i.gravity_from_rest << " "
        << i.noise_inflation << " file " << (i.imu_noise_file ? i.imu_noise_file->path : "-") << "\n";
    for (const AidingSpec& a : m.aiding) {
      out << "  aiding " << plan.channel_name(a.channel) << " " << a.model->type_name << " " << text(a.model_params)
          << " latency " << a.latency_s << " outages";
      for (const auto& o : a.outages_s) out << " " << o.first << "-" << o.second;
      out << "\n";
    }
  }
  return out.str();
}

std::vector<std::string> shipped_configs() {
  std::vector<std::string> out;
  for (fs::recursive_directory_iterator it(std::string(SLVNAV_SOURCE_DIR) + "/config"), end; it != end; ++it)
    // Hidden files are not shipped: test_readme_examples writes its .readme-example-*.yaml beside the files it
    // includes, and removes them while this test may be listing the folder (ctest -j).
    if (it->path().extension() == ".yaml" && it->path().filename().string().front() != '.' &&
        it->path().parent_path().filename() != "V1_01_easy")
      out.push_back(it->path().string());
  std::sort(out.begin(), out.end());
  return out;
}

/// The effective text of `file`, written into the temporary folder (paths in it are absolute).
std::string effective(const std::string& file, PluginRegistry& r, std::string* yaml = nullptr) {
  build_plan(file, r);
  Diagnostics diag;
  const ConfigNode root = load_config_file(file, diag);
  EXPECT_TRUE(diag.empty()) << file;
  const std::string text = effective_config_yaml(effective_config(root, r, fs::path(file).parent_path().string()),
                                                 "test");
  if (yaml) *yaml = text;
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-effective-%%%%%%%%.yaml");
  std::ofstream(out.string()) << text;
  return out.string();
}

TEST(EffectiveConfig, EveryShippedConfigurationBuildsTheSamePlanFromItsEffectiveForm) {
  PluginRegistry r = real_plugins();
  ASSERT_NE(r.find("ins_error_model"), nullptr) << "plugins not built in " SLVNAV_BINARY_DIR "/plugins";
  const std::vector<std::string> files = shipped_configs();
  ASSERT_GE(files.size(), 8u);
  for (const std::string& file : files) {
    const std::string original = plan_text(build_plan(file, r));
    const std::string copy = effective(file, r);
    std::string again;
    try {
      again = plan_text(build_plan(copy, r));
    } catch (const std::exception& e) {
      ADD_FAILURE() << file << ": its effective form does not build: " << e.what();
    }
    fs::remove(copy);
    if (again != original) {
      std::istringstream a(original), b(again);
      std::string la, lb;
      while (std::getline(a, la) && std::getline(b, lb) && la == lb) {
      }
      ADD_FAILURE() << file << ": the effective form builds another plan; first difference:\n  file:      " << la
                    << "\n  effective: " << lb;
    }
    ASSERT_NE(original.find("method "), std::string::npos) << file;  // the comparison compared something
  }
}

TEST(EffectiveConfig, EachValueNamesItsOrigin) {
  PluginRegistry r = real_plugins();
  ASSERT_NE(r.find("ins_error_model"), nullptr);
  const std::string file = std::string(SLVNAV_SOURCE_DIR) + "/config/paper/compare.yaml";
  std::string yaml;
  fs::remove(effective(file, r, &yaml));
  // Written through an anchor: the anchor's line (the sensor block, line 24), not the alias's.
  EXPECT_NE(yaml.find("      hfov_deg: 60  # " + file + ":24:15\n"), std::string::npos) << yaml;
  // Not written anywhere: the declaration's default.
  EXPECT_NE(yaml.find("      gravity_constant_m_s2: 9.80665  # default\n"), std::string::npos) << yaml;
  // Inherited: beta_0_1 inherits kf, which inherits ins_only; its aiding model is kf's line, its filter its own.
  const std::size_t beta = yaml.find("\n  beta_0_1:\n");
  ASSERT_NE(beta, std::string::npos) << yaml;
  const std::string block = yaml.substr(beta, yaml.find("\n  beta_matrix:\n") - beta);
  EXPECT_NE(block.find("type: sage_husa_filter  # " + file + ":"), std::string::npos) << block;
  EXPECT_NE(block.find("type: relative_pose_paper  # " + file + ":"), std::string::npos) << block;
  EXPECT_EQ(block.find("inherits"), std::string::npos) << block;
  // Its own label, not kf's: a label is not inherited.
  EXPECT_NE(block.find("    label: beta = 0.1  # " + file + ":"), std::string::npos) << block;
  EXPECT_EQ(block.find("label: KF"), std::string::npos) << block;
  // initial_state with the keys nobody wrote.
  EXPECT_NE(block.find("      bias: zero  # default\n"), std::string::npos) << block;
  EXPECT_EQ(yaml.find("definitions:"), std::string::npos);
  EXPECT_NE(yaml.find("\nlimits:\n  max_samples: 10000000  # default\n"), std::string::npos) << yaml;
}

TEST(EffectiveConfig, TheCommandPrintsItAndRefusesWhatValidateRefuses) {
  const std::string file = std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/v1_01_ins_only.yaml";
  const testing::Outcome ok = testing::run_slvnav("", "config " + file);
  EXPECT_EQ(ok.code, 0) << ok.output;
  // The file's relative path, absolute in the effective form.
  EXPECT_NE(ok.output.find("path: " + std::string(SLVNAV_SOURCE_DIR) + "/config/euroc/V1_01_easy/imu0.csv  # "),
            std::string::npos) << ok.output;
  const fs::path bad = fs::temp_directory_path() / fs::unique_path("slvnav-config-%%%%%%%%.yaml");
  std::ofstream(bad.string()) << "include: " << file << "\nmethods:\n  ins_only:\n    imu: imuu\n";
  const testing::Outcome refused = testing::run_slvnav("", "config " + bad.string());
  fs::remove(bad);
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find(bad.string() + ":4:10: error:"), std::string::npos) << refused.output;
}

// Console (main.cpp): a method's warnings are one-line notes under the tables, not alarms before them; the data's
// warnings still come first. literal_eq44's gated beta matrix locks itself out (docs/math.md §10.1).
TEST(Console, MethodWarningsAreOneLineNotesUnderTheTables) {
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-notes-%%%%%%%%");
  const testing::Outcome o = testing::run_slvnav(
      "", "compare " + std::string(SLVNAV_SOURCE_DIR) + "/config/paper/literal_eq44.yaml --out " + out.string());
  fs::remove_all(out);
  ASSERT_EQ(o.code, 0) << o.output;
  const std::size_t table = o.output.find("RMSE"), notes = o.output.find("\nnotes (each method's first warning");
  ASSERT_NE(table, std::string::npos) << o.output;
  ASSERT_NE(notes, std::string::npos) << o.output;
  EXPECT_LT(table, notes);
  EXPECT_EQ(o.output.find("warning: beta_matrix_eq44_gated"), std::string::npos) << o.output;
  const std::size_t line = o.output.find("\n  beta_matrix_eq44_gated: 50 consecutive measurement updates rejected", notes);
  ASSERT_NE(line, std::string::npos) << o.output;
  const std::string text = o.output.substr(line + 1, o.output.find('\n', line + 1) - line - 1);
  EXPECT_LT(text.size(), 140u) << text;
  EXPECT_NE(text.find(" more)"), std::string::npos) << text;
}

}  // namespace
}  // namespace slvnav::engine
