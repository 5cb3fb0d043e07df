// Helpers shared by the engine tests.
#pragma once

#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/plugin_registry.hpp>

#include <string>

namespace slvnav::engine::testing {

inline std::string plugin_dir(const std::string& name) { return std::string(SLVNAV_TEST_PLUGIN_ROOT) + "/" + name; }
inline std::string data_file(const std::string& rel) { return std::string(SLVNAV_TEST_DATA_DIR) + "/" + rel; }

/// A registry with only the engine's test plugins.
inline PluginRegistry test_registry() {
  PluginRegistry r;
  r.add_search_path(plugin_dir("good"));
  r.load();
  return r;
}

/// A registry with this build's real plugins (plugins/), loaded whole.
inline PluginRegistry real_plugins() {
  PluginRegistry r;
  r.add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
  r.load();
  return r;
}

/// The plan of a configuration given as text, named inline.yaml in its messages; throws ConfigError.
inline RunPlan plan_from_text(const std::string& yaml, const PluginRegistry& r) {
  Diagnostics d;
  const ConfigNode root = parse_config_text(yaml, "inline.yaml", d);
  if (!d.empty()) throw ConfigError(d);
  return build_plan_from_tree(root, "inline.yaml", r);
}

/// The messages of the ConfigError that plan_from_text(yaml) throws; "" when the plan builds.
inline std::string config_error(const std::string& yaml, const PluginRegistry& r) {
  try {
    plan_from_text(yaml, r);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace slvnav::engine::testing
