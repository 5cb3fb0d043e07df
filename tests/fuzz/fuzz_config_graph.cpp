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

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace slvnav::engine;

namespace {

const PluginRegistry* registry = nullptr;

// Issue 12 item 1, fixed in config_tree.cpp by another change that is not merged here yet: the config tree
// converts yaml-cpp's node graph by recursion with no limit, so a self-referencing alias (`a: &x [*x]`) recurses
// until the stack overflows, and an alias bomb expands exponentially. Until that merge this target skips inputs
// whose node graph has a cycle or expands to more than kNodeBudget nodes (so that the fuzzer looks for other
// faults); remove known_alias_problem() with the merge, and the fuzzer then checks the fix.
constexpr long kNodeBudget = 100000;

bool expands_badly(const YAML::Node& node, std::vector<YAML::Node>& path, long& budget) {
  if (--budget < 0) return true;
  for (const YAML::Node& open : path)
    if (open.is(node)) return true;  // an alias of a node that contains it
  if (!node.IsSequence() && !node.IsMap()) return false;
  path.push_back(node);
  bool bad = false;
  for (auto it = node.begin(); it != node.end() && !bad; ++it) {
    if (node.IsSequence()) {
      bad = expands_badly(*it, path, budget);
    } else {
      bad = expands_badly(it->first, path, budget) || expands_badly(it->second, path, budget);
    }
  }
  path.pop_back();
  return bad;
}

bool known_alias_problem(const std::string& text) {
  try {
    const YAML::Node root = YAML::Load(text);
    std::vector<YAML::Node> path;
    long budget = kNodeBudget;
    return expands_badly(root, path, budget);
  } catch (const YAML::Exception&) {
    return false;  // a syntax error: the config tree reports it, nothing to expand
  }
}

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
  if (known_alias_problem(text)) return -1;  // -1: not added to the corpus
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
