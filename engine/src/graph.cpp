#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/params_check.hpp>
#include <slvnav/random.hpp>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>

namespace slvnav::engine {

namespace fs = boost::filesystem;

std::uint64_t fnv1a64(const std::string& text) { return slvnav::fnv1a64(text.c_str()); }

std::uint64_t derive_seed(std::uint64_t base, const std::string& name) {
  // splitmix64 of the mixed inputs: nearby base seeds give unrelated node seeds (the SDK's stream_seed rule).
  std::uint64_t x = slvnav::stream_seed(base, name.c_str());
  return slvnav::splitmix64(x);
}

std::string RunPlan::channel_name(const ChannelRef& c) const {
  if (!c.valid()) return "(none)";
  const ScenarioNode& n = nodes[static_cast<std::size_t>(c.node)];
  return n.name + "." + n.type->output(static_cast<std::size_t>(c.port)).name;
}

namespace {

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
  return out.empty() ? "(none)" : out;
}

/// Reports every key of `map` that is not in `allowed`, with a did-you-mean.
void check_keys(const ConfigNode& map, const std::vector<std::string>& allowed, const std::string& where,
                Diagnostics& diag) {
  for (const auto& e : map.entries) {
    if (std::find(allowed.begin(), allowed.end(), e.key) != allowed.end()) continue;
    const std::string hint = closest_match(e.key, allowed);
    diag.error(e.key_mark, "unknown key '" + e.key + "' in " + where +
                               (hint.empty() ? " (allowed: " + join(allowed) + ")" : "; did you mean '" + hint + "'?"));
  }
}

const char* role_article(Role r) {
  switch (r) {
    case Role::kSource: return "a source";
    case Role::kPropagator: return "a propagator";
    case Role::kFilter: return "a filter";
    case Role::kMeasurementModel: return "a measurement model";
  }
  return "?";
}

/// Resolves `type:` of a plugin block, checking its role.
const PluginType* resolve_type(const ConfigNode& block, Role role, const std::string& where,
                               const PluginRegistry& registry, Diagnostics& diag) {
  const ConfigNode* type = block.find("type");
  if (type == nullptr) {
    diag.error(block.mark, where + ": missing 'type' (" + std::string(role_article(role)) + ": " +
                               join(registry.type_names(role)) + ")");
    return nullptr;
  }
  if (!type->is_scalar()) {
    diag.error(type->mark, where + ": 'type' must be a plugin type name");
    return nullptr;
  }
  const PluginType* t = registry.find(type->scalar);
  const auto names = registry.type_names(role);
  if (t == nullptr) {
    const std::string hint = closest_match(type->scalar, names);
    diag.error(type->mark, "unknown plugin type '" + type->scalar + "' in " + where +
                               (hint.empty() ? "" : "; did you mean '" + hint + "'?") + " (available " +
                               role_name(role) + " types: " + join(names) + ")");
    return nullptr;
  }
  if (t->role != role) {
    diag.error(type->mark, where + ": '" + type->scalar + "' is " + role_article(t->role) + ", expected " +
                               role_article(role) + " (" + join(names) + ")");
    return nullptr;
  }
  return t;
}

class PlanBuilder {
 public:
  PlanBuilder(const ConfigNode& root, const std::string& file, const PluginRegistry& registry)
      : root_(root), registry_(registry) {
    plan_.file = file;
    plan_.config_dir = fs::path(file).parent_path().string();
    char buf[17];
    std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(fnv1a64(canonical_text(root))));
    plan_.config_hash = buf;
  }

  RunPlan build() {
    if (!root_.is_map()) {
      diag_.error(root_.mark, "the configuration must be a YAML map");
      throw ConfigError(diag_);
    }
    check_keys(root_,
               {"schema_version", "seed", "duration_s", "plugin_paths", "output", "scenario", "reference", "methods",
                "description", "definitions"},
               "the top level", diag_);
    top_level();
    scenario();
    reference();
    methods();
    if (!diag_.empty()) throw ConfigError(diag_);
    return std::move(plan_);
  }

 private:
  void top_level() {
    static const ParamSpec kTop[] = {
        {"schema_version", ParamType::kInt, "", nullptr, 1, 1, 0, nullptr, "configuration format version"},
        {"duration", ParamType::kReal, "s", "0", 0, kNoMax, 0, nullptr, "crop of all streams (0 = none)"},
    };
    ConfigNode subset;
    subset.kind = ConfigNode::Kind::kMap;
    subset.mark = root_.mark;
    for (const char* k : {"schema_version", "duration_s"})
      if (const ConfigNode::Entry* e = root_.find_entry(k)) subset.entries.push_back(*e);
    const Params p = check_params(&subset, root_.mark, "the top level", kTop, std::size(kTop), plan_.config_dir, diag_);
    if (const ConfigNode* s = root_.find("seed")) read_seed(*s);
    if (p.has("duration")) plan_.duration_s = p.real("duration");
    if (const ConfigNode* out = root_.find("output")) {
      static const ParamSpec kOutput[] = {
          {"rate", ParamType::kReal, "hz", "10", 0, 1e4, 0, nullptr, "trajectory output rate (0 = every IMU sample)"}};
      const Params op = check_params(out, out->mark, "output", kOutput, 1, plan_.config_dir, diag_);
      if (op.has("rate")) plan_.output_rate_hz = op.real("rate");
    }
  }

  /// `seed`: any unsigned 64-bit value, read exactly from the text as written (not through a double or an int64,
  /// so that every seed a Monte Carlo derives can be written back into a file).
  void read_seed(const ConfigNode& node) {
    std::uint64_t v = 0;
    bool ok = node.is_scalar() && !node.scalar.empty();
    if (ok) {
      const char* begin = node.scalar.data();
      const char* end = begin + node.scalar.size();
      const auto [ptr, ec] = std::from_chars(begin, end, v, 10);
      ok = ec == std::errc() && ptr == end;
    }
    if (!ok) {
      diag_.error(node.mark, "seed must be a whole number from 0 to " +
                                 std::to_string(std::numeric_limits<std::uint64_t>::max()) + ", got " +
                                 (node.is_scalar() ? "'" + node.scalar + "'" : std::string(node.kind_name())));
      return;
    }
    plan_.seed = v;
  }

  void scenario() {
    const ConfigNode* sc = root_.find("scenario");
    if (sc == nullptr || !sc->is_map() || sc->entries.empty()) {
      diag_.error(sc ? sc->mark : root_.mark, "'scenario' must be a non-empty map of nodes (name: {type, params, inputs})");
      return;
    }
    // Pass 1: types and parameters of every node.
    std::vector<const ConfigNode::Entry*> entries;
    for (const auto& e : sc->entries) {
      ScenarioNode node;
      node.name = e.key;
      node.seed = derive_seed(plan_.seed, e.key);
      node.mark = e.key_mark;
      if (e.key.find('.') != std::string::npos) diag_.error(e.key_mark, "node name '" + e.key + "' must not contain '.'");
      if (!e.value.is_map()) {
        diag_.error(e.value.mark, "scenario node '" + e.key + "' must be a map with 'type'");
      } else {
        check_keys(e.value, {"type", "params", "inputs", "description"}, "scenario node '" + e.key + "'", diag_);
        node.type = resolve_type(e.value, Role::kSource, "scenario node '" + e.key + "'", registry_, diag_);
        if (node.type)
          node.params = check_params(e.value.find("params"), e.value.mark, node.type->type_name, node.type->params(),
                                     node.type->param_count(), plan_.config_dir, diag_);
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
        diag_.error(inputs->mark, "inputs of '" + node.name + "' must be a map (port: channel)");
        continue;
      }
      if (inputs != nullptr && inputs->is_map())
        check_keys(*inputs, ports, "the inputs of '" + node.name + "' (type " + node.type->type_name + ")", diag_);
      node.inputs.resize(ports.size());
      for (std::size_t p = 0; p < ports.size(); ++p) {
        const ConfigNode* link = inputs ? inputs->find(ports[p]) : nullptr;
        if (link == nullptr) {
          diag_.error(inputs ? inputs->mark : entries[i]->value.mark,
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
  void order_nodes(const std::vector<std::vector<int>>& deps, const std::vector<const ConfigNode::Entry*>& entries) {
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
          diag_.error(entries[v]->key_mark, "cycle in the scenario graph: " + path);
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
      plan_.nodes.push_back(std::move(node));
    }
    for (auto& kv : node_index_) kv.second = new_index[kv.second];
    ordered_ = true;
  }

  /// Resolves "node" or "node.port" to an output port; checks the sample kind when one is expected.
  ChannelRef channel(const ConfigNode& link, const std::string& what, std::optional<SampleKind> kind) {
    if (!link.is_scalar() || link.scalar.empty()) {
      diag_.error(link.mark, what + ": expected a channel name (node or node.port)");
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
      diag_.error(link.mark, what + ": no scenario node '" + node_name + "'" +
                                 (hint.empty() ? " (nodes: " + join(names) + ")" : "; did you mean '" + hint + "'?"));
      return {};
    }
    const ScenarioNode& node = ordered_ ? plan_.nodes[static_cast<std::size_t>(it->second)]
                                        : raw_nodes_[static_cast<std::size_t>(it->second)];
    if (!node.type) return {};  // already reported
    std::vector<std::string> ports;
    for (std::size_t p = 0; p < node.type->output_count(); ++p) ports.push_back(node.type->output(p).name);
    int port = -1;
    if (dot == std::string::npos) {
      // A bare node name means its one output that is not evaluation-only (a simulator's truth port beside
      // its measurement port does not make the name ambiguous) and, where the consumer says what it reads, of
      // that kind (the simulator's observations and floor_features are told apart by their kinds).
      std::vector<int> readable;
      for (std::size_t p = 0; p < ports.size(); ++p) {
        const SampleKind k = node.type->output(p).kind;
        if (!evaluation_only(k) && (!kind || k == *kind)) readable.push_back(static_cast<int>(p));
      }
      if (readable.size() == 1 && ports.size() > 1) {
        port = readable[0];
      } else if (ports.size() != 1) {
        diag_.error(link.mark, what + ": node '" + node_name + "' has outputs " + join(ports) + "; name one as " +
                                   node_name + ".<port>");
        return {};
      } else {
        port = 0;
      }
    } else {
      const std::string port_name = s.substr(dot + 1);
      for (std::size_t p = 0; p < ports.size(); ++p)
        if (ports[p] == port_name) port = static_cast<int>(p);
      if (port < 0) {
        const std::string hint = closest_match(port_name, ports);
        diag_.error(link.mark, what + ": node '" + node_name + "' has no output '" + port_name + "'" +
                                   (hint.empty() ? " (outputs: " + join(ports) + ")" : "; did you mean '" + hint + "'?"));
        return {};
      }
    }
    const SampleKind have = node.type->output(static_cast<std::size_t>(port)).kind;
    if (evaluation_only(have)) {
      // Every caller of channel() is a consumer (a node input, the reference, a method's imu, aiding or pose
      // channel): none of them may read the truth a real sensor would not give (samples.hpp, FeatureTruth).
      diag_.error(link.mark, what + ": channel '" + s + "' carries " + kind_name(have) +
                                 " samples, which are for evaluation only (the simulator's truth of what a frame "
                                 "shows); no node, model, filter or method may read them");
      return {};
    }
    if (kind && have != *kind) {
      diag_.error(link.mark, what + ": channel '" + s + "' carries " + kind_name(have) + " samples, expected " +
                                 kind_name(*kind));
      return {};
    }
    return ChannelRef{it->second, port};
  }

  void reference() {
    const ConfigNode* ref = root_.find("reference");
    if (ref == nullptr) {
      diag_.error(root_.mark, "missing 'reference': the pose channel that estimates are scored against");
      return;
    }
    if (!ordered_) return;
    plan_.reference = channel(*ref, "reference", SampleKind::kPose);
    plan_.reference_name = ref->is_scalar() ? ref->scalar : "";
  }

  /// The method's own keys merged over its `inherits:` chain.
  std::optional<ConfigNode> resolve_inheritance(const ConfigNode& methods, const ConfigNode::Entry& e,
                                                std::vector<std::string>& chain) {
    if (!e.value.is_map()) {
      diag_.error(e.value.mark, "method '" + e.key + "' must be a map");
      return std::nullopt;
    }
    if (std::find(chain.begin(), chain.end(), e.key) != chain.end()) {
      std::string path;
      for (const auto& c : chain) path += c + " -> ";
      diag_.error(e.key_mark, "inheritance cycle: " + path + e.key);
      return std::nullopt;
    }
    ConfigNode own = e.value;
    const ConfigNode::Entry* inh = own.find_entry("inherits");
    if (inh == nullptr) return own;
    if (!inh->value.is_scalar()) {
      diag_.error(inh->value.mark, "inherits: expected a method name");
      return std::nullopt;
    }
    const ConfigNode::Entry* base = methods.find_entry(inh->value.scalar);
    if (base == nullptr) {
      std::vector<std::string> names;
      for (const auto& m : methods.entries) names.push_back(m.key);
      const std::string hint = closest_match(inh->value.scalar, names);
      diag_.error(inh->value.mark, "inherits: no method '" + inh->value.scalar + "'" +
                                       (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
      return std::nullopt;
    }
    chain.push_back(e.key);
    std::optional<ConfigNode> merged_base = resolve_inheritance(methods, *base, chain);
    chain.pop_back();
    if (!merged_base) return std::nullopt;
    own.entries.erase(std::remove_if(own.entries.begin(), own.entries.end(),
                                     [](const ConfigNode::Entry& x) { return x.key == "inherits"; }),
                      own.entries.end());
    return merge_config(*merged_base, own);
  }

  void methods() {
    const ConfigNode* ms = root_.find("methods");
    if (ms == nullptr || !ms->is_map() || ms->entries.empty()) {
      diag_.error(ms ? ms->mark : root_.mark, "'methods' must be a non-empty map of methods");
      return;
    }
    for (const auto& e : ms->entries) {
      std::vector<std::string> chain;
      std::optional<ConfigNode> m = resolve_inheritance(*ms, e, chain);
      if (!m) continue;
      method(e.key, *m);
    }
  }

  void method(const std::string& name, const ConfigNode& m) {
    const std::string where = "method '" + name + "'";
    check_keys(m,
               {"pose_channel", "propagator", "imu", "initial_state", "filter", "time_update_interval_s", "aiding",
                "score_against_aiding_source", "description"},
               where, diag_);
    MethodSpec spec;
    spec.name = name;
    const ConfigNode* pose = m.find("pose_channel");
    const ConfigNode* prop = m.find("propagator");
    if ((pose != nullptr) == (prop != nullptr)) {
      diag_.error(m.mark, where + ": give either 'pose_channel' (score a scenario pose channel) or 'propagator' "
                                  "(integrate an IMU channel), not " + std::string(pose ? "both" : "neither"));
      return;
    }
    if (pose != nullptr) {
      spec.kind = MethodSpec::Kind::kPoseChannel;
      for (const char* k : {"imu", "initial_state", "filter", "aiding", "score_against_aiding_source"})
        if (const ConfigNode::Entry* x = m.find_entry(k))
          diag_.error(x->key_mark, where + ": '" + k + "' has no meaning with 'pose_channel'");
      if (ordered_) spec.pose_channel = channel(*pose, where + ": pose_channel", SampleKind::kPose);
      plan_.methods.push_back(std::move(spec));
      return;
    }
    if (!prop->is_map()) {
      diag_.error(prop->mark, where + ": 'propagator' must be a map {type, params}");
      return;
    }
    check_keys(*prop, {"type", "params"}, where + " propagator", diag_);
    spec.propagator_mark = prop->mark;
    spec.propagator = resolve_type(*prop, Role::kPropagator, where, registry_, diag_);
    if (spec.propagator)
      spec.propagator_params = check_params(prop->find("params"), prop->mark, spec.propagator->type_name,
                                            spec.propagator->params(), spec.propagator->param_count(),
                                            plan_.config_dir, diag_);
    const ConfigNode* imu = m.find("imu");
    if (imu == nullptr) diag_.error(m.mark, where + ": missing 'imu' (the IMU channel the propagator integrates)");
    else if (ordered_) spec.imu = channel(*imu, where + ": imu", SampleKind::kImu);

    initial_state(m, where, spec);

    if (const ConfigNode* tu = m.find("time_update_interval_s")) {
      static const ParamSpec kTu[] = {{"time_update_interval", ParamType::kReal, "s", "0.1", 1e-4, 3600, 0, nullptr, ""}};
      ConfigNode wrap;
      wrap.kind = ConfigNode::Kind::kMap;
      wrap.entries.push_back({"time_update_interval_s", tu->mark, *tu});
      const Params p = check_params(&wrap, m.mark, where, kTu, 1, plan_.config_dir, diag_);
      if (p.has("time_update_interval")) spec.time_update_interval_s = p.real("time_update_interval");
    }

    const ConfigNode* filter = m.find("filter");
    if (filter != nullptr) {
      if (!filter->is_map()) {
        diag_.error(filter->mark, where + ": 'filter' must be a map {type, params}");
      } else {
        check_keys(*filter, {"type", "params"}, where + " filter", diag_);
        spec.filter_mark = filter->mark;
        spec.filter = resolve_type(*filter, Role::kFilter, where, registry_, diag_);
        if (spec.filter)
          spec.filter_params = check_params(filter->find("params"), filter->mark, spec.filter->type_name,
                                            spec.filter->params(), spec.filter->param_count(), plan_.config_dir, diag_);
      }
    }
    const ConfigNode* aiding = m.find("aiding");
    if (aiding != nullptr && !aiding->is_sequence()) {
      diag_.error(aiding->mark, where + ": 'aiding' must be a list of {channel, model, latency_s}");
      aiding = nullptr;
    }
    if (aiding != nullptr) {
      for (const ConfigNode& a : aiding->items) aiding_entry(a, where, spec);
    }
    aiding_against_reference(m, where, spec);
    if (filter != nullptr && (aiding == nullptr || aiding->items.empty()))
      diag_.error(filter->mark, where + ": the filter has no measurement channel (add 'aiding:' entries, or remove "
                                        "the filter for an unaided method)");
    if (filter == nullptr && aiding != nullptr && !aiding->items.empty())
      diag_.error(aiding->mark, where + ": aiding channels need a filter to fuse them (add 'filter:')");
    plan_.methods.push_back(std::move(spec));
  }

  using ChannelKey = std::pair<int, int>;  // (node, port) of plan_.nodes

  /// The channels whose samples `c` carries, each mapped to the channel it was reached from ({-1, -1} for `c`):
  /// `c` itself and, while the channels are poses, every pose input of the node that computes it, transitively.
  /// Why poses only: see MethodSpec::fuses_reference (a pose computed from a pose is a copy of its samples; an IMU or
  /// a structured-light frame computed from a pose is a synthesised measurement).
  std::map<ChannelKey, ChannelKey> pose_lineage(const ChannelRef& c) const {
    std::map<ChannelKey, ChannelKey> from;
    if (!c.valid()) return from;
    std::vector<ChannelKey> todo{{c.node, c.port}};
    from[todo.front()] = {-1, -1};
    while (!todo.empty()) {
      const ChannelKey k = todo.back();
      todo.pop_back();
      const ScenarioNode& n = plan_.nodes[static_cast<std::size_t>(k.first)];
      if (n.type == nullptr || n.type->output(static_cast<std::size_t>(k.second)).kind != SampleKind::kPose) continue;
      for (std::size_t p = 0; p < n.inputs.size() && p < n.type->input_count(); ++p) {
        const ChannelRef& in = n.inputs[p];
        if (!in.valid() || n.type->input(p).kind != SampleKind::kPose) continue;
        const ChannelKey ik{in.node, in.port};
        if (from.emplace(ik, k).second) todo.push_back(ik);
      }
    }
    return from;
  }

  /// "'a' <- 'b' <- 'x'": the chain from the start of a lineage up to `x`.
  std::string lineage_text(const std::map<ChannelKey, ChannelKey>& from, ChannelKey x) const {
    std::vector<std::string> up;
    for (; x.first >= 0; x = from.at(x)) up.push_back("'" + plan_.channel_name(ChannelRef{x.first, x.second}) + "'");
    std::string out;
    for (auto it = up.rbegin(); it != up.rend(); ++it) out += (out.empty() ? "" : " <- ") + *it;
    return out;
  }

  /// architecture.md: the same samples are never fused and scored without the file saying so. Refuses an aiding
  /// channel that carries the reference's samples (MethodSpec::fuses_reference) unless the method sets
  /// `score_against_aiding_source: true`, and refuses that key where nothing needs it (it would mark honest scores).
  void aiding_against_reference(const ConfigNode& m, const std::string& where, MethodSpec& spec) {
    bool allowed = false;
    const ConfigNode* allow = m.find("score_against_aiding_source");
    if (allow != nullptr) {
      static const ParamSpec kAllow[] = {{"score_against_aiding_source", ParamType::kBool, "", "false", 0, 0, 0,
                                          nullptr, "score against the samples the method fuses"}};
      ConfigNode wrap;
      wrap.kind = ConfigNode::Kind::kMap;
      wrap.entries.push_back({"score_against_aiding_source", allow->mark, *allow});
      const Params p = check_params(&wrap, m.mark, where, kAllow, 1, plan_.config_dir, diag_);
      allowed = p.has("score_against_aiding_source") && p.boolean("score_against_aiding_source");
    }
    if (!ordered_ || !plan_.reference.valid()) return;
    const std::map<ChannelKey, ChannelKey> ref = pose_lineage(plan_.reference);
    const ChannelKey ref_key{plan_.reference.node, plan_.reference.port};
    const std::string ref_name = "'" + plan_.channel_name(plan_.reference) + "'";
    for (const AidingSpec& a : spec.aiding) {
      const std::map<ChannelKey, ChannelKey> mine = pose_lineage(a.channel);
      // The channel both carry: the reference itself when the aiding channel derives from it, else the first shared.
      std::optional<ChannelKey> shared;
      if (mine.count(ref_key)) shared = ref_key;
      for (auto it = mine.begin(); !shared && it != mine.end(); ++it)
        if (ref.count(it->first)) shared = it->first;
      if (!shared) continue;
      std::string how;
      if (*shared == ref_key && mine.at(ref_key).first < 0) {
        how = "it is the reference " + ref_name + " itself";
      } else if (*shared == ref_key) {
        how = "it is computed from the reference: " + lineage_text(mine, ref_key);
      } else {
        how = "it and the reference come from the same samples: " + lineage_text(mine, *shared) + " and " +
              lineage_text(ref, *shared);
      }
      if (!allowed) {
        diag_.error(a.channel_mark,
                    where + ": aiding channel '" + a.channel_name + "' carries the samples of the reference " +
                        ref_name + " (" + how + "), so its errors against the reference would measure only what "
                        "was added to those samples, not the method's accuracy; set 'score_against_aiding_source: "
                        "true' in " + where + " to score it anyway (summary.json and the table then say so), or "
                        "score against an independent reference");
        continue;
      }
      if (!spec.fuses_reference) {
        spec.fuses_reference = true;
        spec.fused_reference_lineage = "aiding channel '" + a.channel_name + "': " + how;
      }
    }
    const bool all_resolved = std::all_of(spec.aiding.begin(), spec.aiding.end(),
                                          [](const AidingSpec& a) { return a.channel.valid(); });
    if (allowed && !spec.fuses_reference && all_resolved)  // an unresolved channel is reported already
      diag_.error(allow->mark, where + ": score_against_aiding_source is true, but no aiding channel carries the "
                                       "samples of the reference " + ref_name + "; remove the key (it would mark "
                                       "independent scores as dependent)");
  }

  void initial_state(const ConfigNode& m, const std::string& where, MethodSpec& spec) {
    static const ParamSpec kInit[] = {
        {"from", ParamType::kString, "", "", 0, 0, 0, nullptr, "pose channel (default: the reference)"},
        {"attitude", ParamType::kRealVector, "deg", "", -360, 360, 3, nullptr, "explicit roll, pitch, yaw"},
        {"velocity", ParamType::kRealVector, "m_s", "", kNoMin, kNoMax, 3, nullptr, "explicit, world frame"},
        {"position", ParamType::kRealVector, "m", "", kNoMin, kNoMax, 3, nullptr, "explicit, world frame"},
        {"attitude_error", ParamType::kRealVector, "deg", "[0, 0, 0]", -180, 180, 3, nullptr, "phi, world frame"},
        {"velocity_error", ParamType::kRealVector, "m_s", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr, "world frame"},
        {"position_error", ParamType::kRealVector, "m", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr, "world frame"},
        {"bias", ParamType::kChoice, "", "zero", 0, 0, 0, "zero|reference|rest", "initial IMU bias estimate"},
        {"roll_pitch", ParamType::kChoice, "", "pose", 0, 0, 0, "pose|rest",
         "initial roll and pitch: the pose's, or levelled on the rest segment (the heading stays the pose's)"},
        {"imu_noise", ParamType::kChoice, "", "propagator", 0, 0, 0, "propagator|rest",
         "the propagator's white-noise densities, or the rest segment's"},
        // A map, checked on its own below; declared here so that a misspelt key is told about it.
        {"rest", ParamType::kString, "", "", 0, 0, 0, nullptr, "rest-segment detection parameters"},
    };
    const ConfigNode* init = m.find("initial_state");
    const ConfigNode::Entry* rest_entry = init ? init->find_entry("rest") : nullptr;
    ConfigNode init_without_rest;
    if (rest_entry != nullptr) {
      init_without_rest = *init;
      auto& en = init_without_rest.entries;
      en.erase(std::remove_if(en.begin(), en.end(), [](const ConfigNode::Entry& x) { return x.key == "rest"; }), en.end());
    }
    const Params p = check_params(rest_entry ? &init_without_rest : init, init ? init->mark : m.mark,
                                  where + " initial_state", kInit, std::size(kInit), plan_.config_dir, diag_);
    rest_options(init, rest_entry, p, where, spec);
    if (!ordered_) return;
    const ConfigNode* from = init ? init->find("from") : nullptr;
    const bool any_explicit = p.has("attitude") || p.has("velocity") || p.has("position");
    if (any_explicit) {
      // The initial state written in the YAML: all three parts, no pose channel.
      if (!(p.has("attitude") && p.has("velocity") && p.has("position")))
        diag_.error(init->mark, where + ": an explicit initial_state needs attitude_deg, velocity_m_s and position_m");
      if (from != nullptr) diag_.error(from->mark, where + ": initial_state.from has no meaning with an explicit state");
      if (p.has("bias") && p.text("bias") == "reference")
        diag_.error(init->mark, where + ": initial_state.bias 'reference' needs a pose channel, not an explicit state");
      if (p.has("attitude") && p.has("velocity") && p.has("position")) {
        spec.initial.explicit_state = true;
        const Vec3 e(p.reals("attitude").data());
        spec.initial.C_bw = dcm_from_euler(e.x(), e.y(), e.z());
        spec.initial.v_w = Vec3(p.reals("velocity").data());
        spec.initial.p_w = Vec3(p.reals("position").data());
      }
    } else if (from != nullptr) {
      spec.initial.from = channel(*from, where + ": initial_state.from", SampleKind::kPose);
    } else {
      spec.initial.from = plan_.reference;
    }
    if (p.has("attitude_error")) spec.initial.attitude_error = Vec3(p.reals("attitude_error").data());
    if (p.has("velocity_error")) spec.initial.velocity_error = Vec3(p.reals("velocity_error").data());
    if (p.has("position_error")) spec.initial.position_error = Vec3(p.reals("position_error").data());
    spec.initial.bias_from_reference = p.has("bias") && p.text("bias") == "reference";
  }

  /// The rest-segment options of initial_state (rest_init.hpp): bias / roll_pitch / imu_noise: rest and the `rest`
  /// map. What the engine will hand to or read from the propagator must be declared by its type (by name, SI):
  /// gyro_arw and accel_white (imu_noise: rest), gravity and gravity_constant (rest.gravity: rest), its gravity
  /// model (latitude, reference_height, gravity, gravity_constant; for bias: rest with rest.gravity: propagator).
  void rest_options(const ConfigNode* init, const ConfigNode::Entry* rest_entry, const Params& p,
                    const std::string& where, MethodSpec& spec) {
    static const ParamSpec kRest[] = {
        {"window", ParamType::kReal, "s", "0.25", 0.005, 60, 0, nullptr, "length of the test windows"},
        {"gyro_threshold", ParamType::kReal, "deg_s", "2", 1e-3, 1000, 0, nullptr,
         "a window whose mean rate leaves the rest's mean by more ends the rest"},
        {"accel_threshold", ParamType::kReal, "m_s2", "0.2", 1e-4, 100, 0, nullptr,
         "a window whose mean specific force leaves the rest's mean by more ends the rest"},
        {"min_duration", ParamType::kReal, "s", "1", 0, 1e6, 0, nullptr, "a shorter rest is refused"},
        {"max_duration", ParamType::kReal, "s", "0", 0, 1e6, 0, nullptr, "use at most this much (0 = all of it)"},
        {"noise_inflation", ParamType::kReal, "", "1", 0.01, 1000, 0, nullptr,
         "factor on the rest's noise densities given to the propagator (imu_noise: rest)"},
        {"gravity", ParamType::kChoice, "", "propagator", 0, 0, 0, "propagator|rest",
         "g from the propagator's model (the vertical accelerometer bias is |f| - g), or g = |f| (no vertical bias)"},
    };
    auto num = [](double v) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", v);
      return std::string(buf);
    };
    InitialStateSpec& is = spec.initial;
    is.bias_from_rest = p.has("bias") && p.text("bias") == "rest";
    is.roll_pitch_from_rest = p.has("roll_pitch") && p.text("roll_pitch") == "rest";
    is.imu_noise_from_rest = p.has("imu_noise") && p.text("imu_noise") == "rest";
    const ConfigNode* rest = rest_entry ? &rest_entry->value : nullptr;
    if (rest != nullptr && !rest->is_map() && !rest->is_null()) {
      diag_.error(rest->mark, where + ": initial_state.rest must be a map of rest-segment parameters (" +
                                  std::string(rest->kind_name()) + " given)");
      rest = nullptr;
    }
    const Params r = check_params(rest, rest ? rest->mark : (init ? init->mark : Mark{}),
                                  where + " initial_state.rest", kRest, std::size(kRest), plan_.config_dir, diag_);
    if (rest_entry != nullptr && !is.uses_rest())
      diag_.error(rest_entry->key_mark, where + ": initial_state.rest is given, but nothing uses it (set bias, "
                                                "roll_pitch or imu_noise to 'rest')");
    if (!is.uses_rest()) return;
    const Mark& rest_mark = rest ? rest->mark : init->mark;
    RestDetectionConfig& c = is.rest;
    if (r.has("window")) c.window_s = r.real("window");
    if (r.has("gyro_threshold")) c.gyro_threshold = r.real("gyro_threshold");
    if (r.has("accel_threshold")) c.accel_threshold = r.real("accel_threshold");
    if (r.has("min_duration")) c.min_duration_s = r.real("min_duration");
    if (r.has("max_duration")) c.max_duration_s = r.real("max_duration");
    if (r.has("noise_inflation")) is.noise_inflation = r.real("noise_inflation");
    is.gravity_from_rest = r.has("gravity") && r.text("gravity") == "rest";
    // The statistics need two whole windows (a scatter between windows); a rest of one window has none.
    if (c.min_duration_s < 2.0 * c.window_s - 1e-12)
      diag_.error(rest_mark, where + ": initial_state.rest: min_duration_s = " + num(c.min_duration_s) +
                                 " is shorter than two windows (window_s = " + num(c.window_s) + ")");
    if (c.max_duration_s > 0 && c.max_duration_s < c.min_duration_s)
      diag_.error(rest_mark, where + ": initial_state.rest: max_duration_s = " + num(c.max_duration_s) +
                                 " is below min_duration_s = " + num(c.min_duration_s) + " (0 = no limit)");
    const ConfigNode* where_noise = init->find("imu_noise");
    const ConfigNode* where_bias = init->find("bias");
    if (is.gravity_from_rest && !is.bias_from_rest)
      diag_.error(rest->find("gravity")->mark, where + ": initial_state.rest.gravity 'rest' takes g = |mean f|, "
                                               "which only means something with bias: rest (the bias along gravity "
                                               "is then zero); use gravity: propagator");
    if (spec.propagator == nullptr) return;  // its type is reported already
    const PluginType& prop = *spec.propagator;
    auto declares = [&](const char* name, ParamType type, const char* word = nullptr) {
      for (std::size_t i = 0; i < prop.param_count(); ++i) {
        const ParamSpec& ps = prop.params()[i];
        if (std::string(ps.name) == name && ps.type == type)
          return word == nullptr || (ps.choices != nullptr && choice_index(ps.choices, word) >= 0);
      }
      return false;
    };
    if (is.imu_noise_from_rest)
      for (const char* name : {"gyro_arw", "accel_white"})
        if (!declares(name, ParamType::kReal))
          diag_.error(where_noise->mark, where + ": initial_state.imu_noise 'rest' replaces the propagator's "
                                         "white-noise densities 'gyro_arw' and 'accel_white', but propagator type '" +
                                         prop.type_name + "' declares no real parameter '" + name + "'");
    if (is.gravity_from_rest &&
        !(declares("gravity", ParamType::kChoice, "constant") && declares("gravity_constant", ParamType::kReal)))
      diag_.error(rest->find("gravity")->mark, where + ": initial_state.rest.gravity 'rest' sets the propagator's "
                                               "'gravity' to constant and 'gravity_constant' to |mean f|, but "
                                               "propagator type '" + prop.type_name + "' declares no such parameters");
    if (is.bias_from_rest && !is.gravity_from_rest && !declares("latitude", ParamType::kReal) &&
        !declares("gravity_constant", ParamType::kReal))
      diag_.error(where_bias->mark, where + ": initial_state.bias 'rest' needs the magnitude of gravity to separate "
                                    "the accelerometer bias along it, but propagator type '" + prop.type_name +
                                    "' declares no gravity model (latitude, gravity_constant); set "
                                    "initial_state.rest.gravity: rest (g = |mean f|)");
  }

  void aiding_entry(const ConfigNode& a, const std::string& where, MethodSpec& spec) {
    if (!a.is_map()) {
      diag_.error(a.mark, where + ": each aiding entry must be a map {channel, model, latency_s}");
      return;
    }
    check_keys(a, {"channel", "model", "latency_s", "outages_s"}, where + " aiding entry", diag_);
    AidingSpec aid;
    const ConfigNode* ch = a.find("channel");
    const ConfigNode* model = a.find("model");
    if (ch == nullptr) diag_.error(a.mark, where + ": aiding entry without 'channel'");
    if (model == nullptr || !model->is_map()) {
      diag_.error(model ? model->mark : a.mark, where + ": aiding entry needs 'model: {type, params}' (measurement "
                                                        "models: " + join(registry_.type_names(Role::kMeasurementModel)) + ")");
    } else {
      check_keys(*model, {"type", "params"}, where + " aiding model", diag_);
      aid.model_mark = model->mark;
      aid.model = resolve_type(*model, Role::kMeasurementModel, where + " aiding model", registry_, diag_);
      if (aid.model)
        aid.model_params = check_params(model->find("params"), model->mark, aid.model->type_name, aid.model->params(),
                                        aid.model->param_count(), plan_.config_dir, diag_);
    }
    if (ch != nullptr && ordered_) {
      aid.channel_name = ch->is_scalar() ? ch->scalar : "";
      aid.channel_mark = ch->mark;
      std::optional<SampleKind> want;
      if (aid.model) want = aid.model->input(0).kind;
      aid.channel = channel(*ch, where + ": aiding channel", want);
    }
    if (const ConfigNode* lat = a.find("latency_s")) {
      static const ParamSpec kLat[] = {{"latency", ParamType::kReal, "s", "0", 0, 10, 0, nullptr, ""}};
      ConfigNode wrap;
      wrap.kind = ConfigNode::Kind::kMap;
      wrap.entries.push_back({"latency_s", lat->mark, *lat});
      const Params p = check_params(&wrap, a.mark, where, kLat, 1, plan_.config_dir, diag_);
      if (p.has("latency")) aid.latency_s = p.real("latency");
    }
    if (const ConfigNode* out = a.find("outages_s")) {
      static const ParamSpec kOut[] = {{"outages", ParamType::kRealVector, "s", "", 0, kNoMax, 0, nullptr, ""}};
      ConfigNode wrap;
      wrap.kind = ConfigNode::Kind::kMap;
      wrap.entries.push_back({"outages_s", out->mark, *out});
      const Params p = check_params(&wrap, a.mark, where, kOut, 1, plan_.config_dir, diag_);
      if (p.has("outages")) {
        const std::vector<double>& v = p.reals("outages");
        if (v.size() % 2 != 0) {
          diag_.error(out->mark, "outages_s: expected pairs [start, end, ...], found " + std::to_string(v.size()) + " numbers");
        } else {
          for (std::size_t i = 0; i + 1 < v.size(); i += 2) {
            if (v[i + 1] <= v[i])
              diag_.error(out->mark, "outages_s: outage " + std::to_string(i / 2) + " ends before it starts");
            aid.outages_s.emplace_back(v[i], v[i + 1]);
          }
        }
      }
    }
    spec.aiding.push_back(std::move(aid));
  }

  const ConfigNode& root_;
  const PluginRegistry& registry_;
  Diagnostics diag_;
  RunPlan plan_;
  std::vector<ScenarioNode> raw_nodes_;
  std::map<std::string, int> node_index_;
  bool ordered_ = false;
};

}  // namespace

void configure_check(const RunPlan& plan, const PluginRegistry& registry) {
  Diagnostics diag;
  auto check = [&](const PluginType* type, const Params& params, const Mark& mark, const std::string& who) {
    if (type == nullptr) return;
    try {
      std::shared_ptr<Plugin> p = registry.create(*type, who);
      const Status s = p->configure(params);
      if (!s.is_ok()) diag.error(mark, who + " (" + type->type_name + "): " + s.message());
    } catch (const std::exception& e) {
      diag.error(mark, who + " (" + type->type_name + "): configure failed: " + e.what());
    }
  };
  for (const auto& n : plan.nodes) check(n.type, n.params, n.mark, "scenario node '" + n.name + "'");
  for (const auto& m : plan.methods) {
    check(m.propagator, m.propagator_params, m.propagator_mark, "method '" + m.name + "' propagator");
    check(m.filter, m.filter_params, m.filter_mark, "method '" + m.name + "' filter");
    for (std::size_t k = 0; k < m.aiding.size(); ++k)
      check(m.aiding[k].model, m.aiding[k].model_params, m.aiding[k].model_mark,
            "method '" + m.name + "' aiding[" + std::to_string(k) + "] model");
  }
  if (!diag.empty()) throw ConfigError(diag);
}

RunPlan build_plan_from_tree(const ConfigNode& root, const std::string& file, const PluginRegistry& registry) {
  return PlanBuilder(root, file, registry).build();
}

namespace {

/// Every scalar of a configuration tree: the plugin type names it can use are among them (PluginRegistry::load_for).
void collect_scalars(const ConfigNode& node, std::set<std::string>& out) {
  if (node.is_scalar()) out.insert(node.scalar);
  for (const auto& i : node.items) collect_scalars(i, out);
  for (const auto& e : node.entries) collect_scalars(e.value, out);
}

}  // namespace

RunPlan build_plan(const std::string& path, PluginRegistry& registry) {
  Diagnostics diag;
  const ConfigNode root = load_config_file(path, diag);
  if (!diag.empty()) throw ConfigError(diag);
  const std::string dir = fs::path(path).parent_path().string();
  if (const ConfigNode* pp = root.find("plugin_paths")) {
    std::vector<const ConfigNode*> items;
    if (pp->is_scalar()) items.push_back(pp);
    else if (pp->is_sequence())
      for (const auto& i : pp->items) items.push_back(&i);
    else diag.error(pp->mark, "plugin_paths: expected a folder or a list of folders");
    std::vector<std::string> extra;
    for (const ConfigNode* i : items) {
      if (!i->is_scalar()) {
        diag.error(i->mark, "plugin_paths: expected a folder path");
        continue;
      }
      fs::path p(i->scalar);
      if (p.is_relative()) p = fs::path(dir) / p;
      if (!fs::exists(p)) diag.error(i->mark, "plugin_paths: '" + p.string() + "' does not exist");
      extra.push_back(p.lexically_normal().string());
    }
    if (!diag.empty()) throw ConfigError(diag);
    // YAML paths come first in discovery order.
    PluginRegistry reordered;
    for (const auto& e : extra) reordered.add_search_path(e);
    for (const auto& s : registry.search_paths()) reordered.add_search_path(s);
    registry = std::move(reordered);
  }
  std::set<std::string> words;
  collect_scalars(root, words);
  registry.load_for(words);
  registry.throw_if_errors();
  return build_plan_from_tree(root, path, registry);
}

}  // namespace slvnav::engine
