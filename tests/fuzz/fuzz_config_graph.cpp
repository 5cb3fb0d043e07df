// libFuzzer target: YAML text -> the engine's config tree (parse_config_text) -> the validated run plan
// (build_plan_from_tree), what `slvnav validate FILE` does with a file, from memory. Every outcome but a ConfigError
// (the engine's "this file is wrong", exit 2) is a finding: a crash, a sanitizer report, or any other exception
// escaping (the program would exit 1 without a location).
//
// Left out on purpose: `include:` (parse_config_text reads no files) and configure_check() (it runs plugin code and
// reads the data files a configuration names; the plugins' readers have their own targets).
#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/plugin_registry.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace slvnav::engine;

namespace {

const PluginRegistry* registry = nullptr;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // The build's own plugins, loaded once: the graph checks types, ports and parameters against their manifests.
  static PluginRegistry plugins;
  plugins.add_search_path(SLVNAV_FUZZ_PLUGIN_DIR);
  plugins.load();
  if (!plugins.errors().empty() || plugins.types().empty()) {
    std::fprintf(stderr, "fuzz_config_graph: cannot load the plugins of %s\n", SLVNAV_FUZZ_PLUGIN_DIR);
    for (const auto& e : plugins.errors()) std::fprintf(stderr, "  %s\n", e.c_str());
    std::abort();
  }
  registry = &plugins;
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Diagnostics diag;
  const ConfigNode root = parse_config_text(text, "fuzz.yaml", diag);
  (void)canonical_text(root);  // hashed into config_hash and written to summary.json for every run
  if (!diag.empty() || !root.is_map()) return 0;
  try {
    (void)build_plan_from_tree(root, "fuzz.yaml", *registry);
  } catch (const ConfigError&) {
  }
  return 0;
}
