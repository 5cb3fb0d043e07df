// Helpers shared by the engine tests.
#pragma once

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

}  // namespace slvnav::engine::testing
