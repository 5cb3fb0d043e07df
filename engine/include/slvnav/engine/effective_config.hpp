// slvnav engine: the effective configuration, as `slvnav config FILE` prints it: the file with its includes merged,
// YAML anchors, aliases and merge keys expanded, every method's `inherits:` chain merged in, and the defaults of
// every declared parameter filled in, each value with its origin (the file:line:col where it is written, or
// "default").
//
// Filled with defaults: the parameters of every plugin block (scenario nodes, propagator, filter, aiding models),
// a method's `initial_state` (and its `rest:` when given), `output` and `limits`. The engine's single keys of a
// method or an aiding entry (`latency_s`, `time_update_interval_s`, ...) appear as written. Paths are absolute
// (resolved against the file they are written in), so the printed YAML means the same wherever it is saved:
// `slvnav config FILE > effective.yaml` builds the same plan as FILE (a test checks this on the shipped configs).
// `definitions:` is left out: its anchors are expanded where they are used.
#pragma once

#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/plugin_registry.hpp>

#include <string>

namespace slvnav::engine {

/// Caller: `slvnav config`, after build_plan() accepted `root` (the loaded file) with `registry`: the effective
/// tree. `config_dir` is the file's folder (for paths whose file is unknown). Throws ConfigError on a tree that
/// build_plan() would refuse (a broken inheritance chain).
ConfigNode effective_config(const ConfigNode& root, const PluginRegistry& registry, const std::string& config_dir);

/// The tree as block YAML, each scalar or list of scalars followed by `# <origin>`; `title` opens it as comments.
std::string effective_config_yaml(const ConfigNode& tree, const std::string& title);

}  // namespace slvnav::engine
