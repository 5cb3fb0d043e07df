// The plugin libraries of this build (build/plugins) for the tests that run shipped configurations: one registry
// per test process, every library loaded at the first call (so that threads running plans concurrently never load
// one lazily) and kept loaded to the process's end (results may hold objects of the libraries until then).
// slvnav_add_test() puts tests/common on every test's include path.
#pragma once

#include <slvnav/engine/plugin_registry.hpp>

#include <string>

namespace slvnav::engine::testing {

inline PluginRegistry& build_plugins() {
  static PluginRegistry* registry = [] {
    auto* r = new PluginRegistry;  // never deleted: see above
    r->add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
    r->load();
    return r;
  }();
  return *registry;
}

}  // namespace slvnav::engine::testing
