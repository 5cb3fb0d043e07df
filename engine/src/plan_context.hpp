// Private to the engine's reading of a configuration into a RunPlan (graph.hpp): graph.cpp reads the top level and
// calls, in this order, ScenarioReader::read (plan_scenario.cpp), then read_methods (plan_method.cpp), which calls
// read_initial_state (plan_initial_state.cpp) for each method. All of them report into one PlanContext::diag, so
// that a user sees every problem of a file at once; build_plan throws when it is not empty at the end.
#pragma once

#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/params_check.hpp>
#include <slvnav/engine/plugin_registry.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace slvnav::engine {

/// "a, b, c".
std::string join(const std::vector<std::string>& v);

/// Reports every key of `map` that is not in `allowed` (with a did-you-mean), as "unknown key ... in `where`".
void check_keys(const ConfigNode& map, const std::vector<std::string>& allowed, const std::string& where,
                Diagnostics& diag);

/// What the readers of one configuration share: the tree, the plugin types, the messages, the plan being built.
struct PlanContext {
  PlanContext(const ConfigNode& root_node, const PluginRegistry& plugin_types)
      : root(root_node), registry(plugin_types) {}

  const ConfigNode& root;
  const PluginRegistry& registry;
  Diagnostics diag;
  RunPlan plan;

  /// check_params with this file's folder and messages.
  Params params(const ConfigNode* node, const Mark& owner, const std::string& who, const ParamSpec* specs,
                std::size_t count);

  /// One key of `parent` that is not a plugin parameter (latency_s, time_update_interval_s, ...), checked against
  /// one declaration as if it were; the YAML key is the declaration's name with its unit suffix.
  Params key(const ConfigNode& parent, const ConfigNode& value, const ParamSpec& spec, const std::string& where);

  /// A `{type, params}` block (`allowed` its keys) naming a plugin type of `role`: the type (nullptr when it could
  /// not be resolved; reported) and its checked parameters.
  struct TypedBlock {
    const PluginType* type = nullptr;
    Params params;
    Mark mark;
  };
  TypedBlock typed_block(const ConfigNode& block, Role role, const std::string& where,
                         const std::vector<std::string>& allowed);
};

/// The `scenario:` map: its nodes, checked and put into dependency order in plan.nodes, and the resolution of
/// "node" / "node.port" links to output channels for everything that reads a channel.
class ScenarioReader {
 public:
  explicit ScenarioReader(PlanContext& cx) : cx_(cx) {}

  /// Reads `scenario:`, fills cx.plan.nodes (inputs resolved, in dependency order); reports cycles with their path.
  void read();

  /// False when the nodes could not be ordered (a cycle or no scenario): channels of methods are not resolved then
  /// (every message would be a consequence of the first).
  bool ordered() const { return ordered_; }

  /// Resolves "node" or "node.port" to an output port of a consumer `what`; checks the sample kind when one is
  /// expected and refuses evaluation-only channels. An invalid ChannelRef when it could not (reported).
  ChannelRef channel(const ConfigNode& link, const std::string& what, std::optional<SampleKind> kind);

 private:
  void order_nodes(const std::vector<std::vector<int>>& deps, const std::vector<const ConfigNode::Entry*>& entries);
  const ScenarioNode& node_at(int index) const;

  PlanContext& cx_;
  std::vector<ScenarioNode> raw_nodes_;  // file order, before order_nodes
  std::map<std::string, int> node_index_;
  bool ordered_ = false;
};

/// The `methods:` map's `inherits:` chains: each method's own keys deep-merged over the method it names, up to a
/// method without `inherits:` (the merge keeps every value's file:line:col; `inherits` itself is dropped). Used by
/// read_methods and by `slvnav config` (effective_config.hpp), so that both see one inheritance.
class MethodInheritance {
 public:
  MethodInheritance(const ConfigNode& methods, Diagnostics& diag);
  /// The merged method of entry `e` of `methods`; nullopt when its chain is broken (reported into diag once).
  /// The chain is walked, not recursed, and every method's merge is kept: a long chain costs one merge per method.
  const std::optional<ConfigNode>& resolved(const ConfigNode::Entry& e);

 private:
  const ConfigNode::Entry* base_of(const ConfigNode::Entry& inh);

  const ConfigNode& methods_;
  Diagnostics& diag_;
  std::map<std::string, const ConfigNode::Entry*> by_name_;
  std::map<std::string, std::optional<ConfigNode>> merged_;
};

/// The `methods:` map, each merged over its `inherits:` chain, into cx.plan.methods.
void read_methods(PlanContext& cx, ScenarioReader& channels);

/// The engine's own declarations that `slvnav config` fills defaults from (the readers check against the same).
struct SpecList {
  const ParamSpec* specs = nullptr;
  std::size_t count = 0;
};
SpecList output_specs();         ///< `output:` (graph.cpp)
SpecList limits_specs();         ///< `limits:` (graph.cpp)
SpecList initial_state_specs();  ///< a method's `initial_state:` (plan_initial_state.cpp)
SpecList rest_specs();           ///< its `rest:` (plan_initial_state.cpp)

/// A method's `initial_state:` (with its `rest:` options) into spec.initial; `spec.propagator` is already read.
void read_initial_state(PlanContext& cx, ScenarioReader& channels, const ConfigNode& method, const std::string& where,
                        MethodSpec& spec);

}  // namespace slvnav::engine
