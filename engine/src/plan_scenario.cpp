// The `scenario:` map of a configuration: its nodes and the channels that link them (plan_context.hpp).
#include "plan_context.hpp"

#include <algorithm>
#include <functional>

namespace slvnav::engine {

void ScenarioReader::read() {
  const ConfigNode* sc = cx_.root.find("scenario");
  if (sc == nullptr || !sc->is_map() || sc->entries.empty()) {
    cx_.diag.error(sc ? sc->mark : cx_.root.mark,
                   "'scenario' must be a non-empty map of nodes (name: {type, params, inputs})");
    return;
  }
  // Pass 1: types and parameters of every node.
  std::vector<const ConfigNode::Entry*> entries;
  for (const auto& e : sc->entries) {
    ScenarioNode node;
    node.name = e.key;
    node.seed = derive_seed(cx_.plan.seed, e.key);
    node.mark = e.key_mark;
    if (e.key.find('.') != std::string::npos)
      cx_.diag.error(e.key_mark, "node name '" + e.key + "' must not contain '.'");
    if (!e.value.is_map()) {
      cx_.diag.error(e.value.mark, "scenario node '" + e.key + "' must be a map with 'type'");
    } else {
      PlanContext::TypedBlock b = cx_.typed_block(e.value, Role::kSource, "scenario node '" + e.key + "'",
                                                  {"type", "params", "inputs", "description"});
      node.type = b.type;
      node.params = std::move(b.params);
    }
    node_index_[e.key] = static_cast<int>(raw_nodes_.size());
    raw_nodes_.push_back(std::move(node));
    entries.push_back(&e);
  }
  // Pass 2: inputs, now that every node's outputs are known.
  std::vector<std::vector<int>> deps(raw_nodes_.size());
  for (std::size_t i = 0; i < raw_nodes_.size(); ++i) {
    ScenarioNode& node = raw_nodes_[i];
    if (!node.type) continue;
    const ConfigNode* inputs = entries[i]->value.find("inputs");
    std::vector<std::string> ports;
    for (std::size_t p = 0; p < node.type->input_count(); ++p) ports.push_back(node.type->input(p).name);
    if (inputs != nullptr && !inputs->is_map() && !inputs->is_null()) {
      cx_.diag.error(inputs->mark, "inputs of '" + node.name + "' must be a map (port: channel)");
      continue;
    }
    if (inputs != nullptr && inputs->is_map())
      check_keys(*inputs, ports, "the inputs of '" + node.name + "' (type " + node.type->type_name + ")", cx_.diag);
    node.inputs.resize(ports.size());
    for (std::size_t p = 0; p < ports.size(); ++p) {
      const ConfigNode* link = inputs ? inputs->find(ports[p]) : nullptr;
      if (link == nullptr) {
        cx_.diag.error(inputs ? inputs->mark : entries[i]->value.mark,
                       "missing input '" + ports[p] + "' of node '" + node.name + "' (type " + node.type->type_name +
                           " needs a " + kind_name(node.type->input(p).kind) + " channel)");
        continue;
      }
      node.inputs[p] = channel(*link, "input '" + ports[p] + "' of '" + node.name + "'", node.type->input(p).kind);
      if (node.inputs[p].valid()) deps[i].push_back(node.inputs[p].node);
    }
  }
  order_nodes(deps, entries);
}

/// Topological order (file order among independent nodes); reports cycles with their path.
void ScenarioReader::order_nodes(const std::vector<std::vector<int>>& deps,
                                 const std::vector<const ConfigNode::Entry*>& entries) {
  const std::size_t n = raw_nodes_.size();
  std::vector<int> state(n, 0), order;  // 0 new, 1 on stack, 2 done
  std::vector<int> stack;
  bool cycle = false;
  std::function<void(int)> visit = [&](int v) {
    state[v] = 1;
    stack.push_back(v);
    for (int d : deps[v]) {
      if (state[d] == 1 && !cycle) {
        std::string path;
        auto it = std::find(stack.begin(), stack.end(), d);
        for (; it != stack.end(); ++it) path += raw_nodes_[*it].name + " -> ";
        path += raw_nodes_[d].name;
        cx_.diag.error(entries[v]->key_mark, "cycle in the scenario graph: " + path);
        cycle = true;
      } else if (state[d] == 0) {
        visit(d);
      }
    }
    stack.pop_back();
    state[v] = 2;
    order.push_back(v);
  };
  for (std::size_t i = 0; i < n; ++i)
    if (state[i] == 0) visit(static_cast<int>(i));
  if (cycle) return;
  std::vector<int> new_index(n);
  for (std::size_t k = 0; k < order.size(); ++k) new_index[order[k]] = static_cast<int>(k);
  for (int v : order) {
    ScenarioNode node = raw_nodes_[v];
    for (auto& in : node.inputs)
      if (in.valid()) in.node = new_index[in.node];
    cx_.plan.nodes.push_back(std::move(node));
  }
  for (auto& kv : node_index_) kv.second = new_index[kv.second];
  ordered_ = true;
}

const ScenarioNode& ScenarioReader::node_at(int index) const {
  const auto i = static_cast<std::size_t>(index);
  return ordered_ ? cx_.plan.nodes[i] : raw_nodes_[i];
}

namespace {

/// The port a bare node name means: its one output that is not evaluation-only (a simulator's truth port beside
/// its measurement port does not make the name ambiguous) and, where the consumer says what it reads, of that kind
/// (the simulator's observations and floor_features are told apart by their kinds). -1 when there is none or more.
int bare_port(const PluginType& type, std::optional<SampleKind> kind) {
  if (type.output_count() == 1) return 0;
  int found = -1;
  for (std::size_t p = 0; p < type.output_count(); ++p) {
    const SampleKind k = type.output(p).kind;
    if (evaluation_only(k) || (kind && k != *kind)) continue;
    if (found >= 0) return -1;
    found = static_cast<int>(p);
  }
  return found;
}

}  // namespace

ChannelRef ScenarioReader::channel(const ConfigNode& link, const std::string& what, std::optional<SampleKind> kind) {
  if (!link.is_scalar() || link.scalar.empty()) {
    cx_.diag.error(link.mark, what + ": expected a channel name (node or node.port)");
    return {};
  }
  const std::string& s = link.scalar;
  const std::size_t dot = s.find('.');
  const std::string node_name = s.substr(0, dot);
  auto it = node_index_.find(node_name);
  if (it == node_index_.end()) {
    std::vector<std::string> names;
    for (const auto& kv : node_index_) names.push_back(kv.first);
    const std::string hint = closest_match(node_name, names);
    cx_.diag.error(link.mark, what + ": no scenario node '" + node_name + "'" +
                                  (hint.empty() ? " (nodes: " + join(names) + ")" : "; did you mean '" + hint + "'?"));
    return {};
  }
  const ScenarioNode& node = node_at(it->second);
  if (!node.type) return {};  // already reported
  std::vector<std::string> ports;
  for (std::size_t p = 0; p < node.type->output_count(); ++p) ports.push_back(node.type->output(p).name);
  int port = -1;
  if (dot == std::string::npos) {
    port = bare_port(*node.type, kind);
    if (port < 0) {
      cx_.diag.error(link.mark, what + ": node '" + node_name + "' has outputs " + join(ports) + "; name one as " +
                                    node_name + ".<port>");
      return {};
    }
  } else {
    const std::string port_name = s.substr(dot + 1);
    const auto p = std::find(ports.begin(), ports.end(), port_name);
    if (p == ports.end()) {
      const std::string hint = closest_match(port_name, ports);
      cx_.diag.error(link.mark, what + ": node '" + node_name + "' has no output '" + port_name + "'" +
                                    (hint.empty() ? " (outputs: " + join(ports) + ")" : "; did you mean '" + hint + "'?"));
      return {};
    }
    port = static_cast<int>(p - ports.begin());
  }
  const SampleKind have = node.type->output(static_cast<std::size_t>(port)).kind;
  if (evaluation_only(have)) {
    // Every caller of channel() is a consumer (a node input, the reference, a method's imu, aiding or pose
    // channel): none of them may read the truth a real sensor would not give (samples.hpp, FeatureTruth).
    cx_.diag.error(link.mark, what + ": channel '" + s + "' carries " + kind_name(have) +
                                  " samples, which are for evaluation only (the simulator's truth of what a frame "
                                  "shows); no node, model, filter or method may read them");
    return {};
  }
  if (kind && have != *kind) {
    cx_.diag.error(link.mark, what + ": channel '" + s + "' carries " + kind_name(have) + " samples, expected " +
                                  kind_name(*kind));
    return {};
  }
  return ChannelRef{it->second, port};
}

}  // namespace slvnav::engine
