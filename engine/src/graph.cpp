#include "plan_context.hpp"
#include <slvnav/random.hpp>
#include <slvnav/engine/supervisor.hpp>
#include <slvnav/engine/tune.hpp>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <limits>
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

std::vector<int> RunPlan::chosen_or_all(const std::vector<int>& chosen) const {
  if (!chosen.empty()) return chosen;
  std::vector<int> all;
  for (std::size_t i = 0; i < methods.size(); ++i) all.push_back(static_cast<int>(i));
  return all;
}

/// The plugin-type of a block's `type:`, checked for its role; nullptr when there is none (reported).
const PluginType* resolve_type(const ConfigNode& block, Role role, const std::string& where,
                               const PluginRegistry& registry, Diagnostics& diag);

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
  return out.empty() ? "(none)" : out;
}

void check_keys(const ConfigNode& map, const std::vector<std::string>& allowed, const std::string& where,
                Diagnostics& diag) {
  for (const auto& e : map.entries) {
    if (std::find(allowed.begin(), allowed.end(), e.key) != allowed.end()) continue;
    const std::string hint = closest_match(e.key, allowed);
    diag.error(e.key_mark, "unknown key '" + e.key + "' in " + where +
                               (hint.empty() ? " (allowed: " + join(allowed) + ")" : "; did you mean '" + hint + "'?"));
  }
}

Params PlanContext::params(const ConfigNode* node, const Mark& owner, const std::string& who, const ParamSpec* specs,
                           std::size_t count) {
  return check_params(node, owner, who, specs, count, plan.config_dir, diag);
}

Params PlanContext::key(const ConfigNode& parent, const ConfigNode& value, const ParamSpec& spec,
                        const std::string& where) {
  ConfigNode wrap;
  wrap.kind = ConfigNode::Kind::kMap;
  wrap.entries.push_back({param_key(spec), value.mark, value});
  return params(&wrap, parent.mark, where, &spec, 1);
}

PlanContext::TypedBlock PlanContext::typed_block(const ConfigNode& block, Role role, const std::string& where,
                                                 const std::vector<std::string>& allowed) {
  check_keys(block, allowed, where, diag);
  TypedBlock b;
  b.mark = block.mark;
  b.type = resolve_type(block, role, where, registry, diag);
  if (b.type != nullptr)
    b.params = params(block.find("params"), block.mark, b.type->type_name, b.type->params(), b.type->param_count());
  return b;
}

namespace {

const ParamSpec kOutput[] = {
    {"rate", ParamType::kReal, "hz", "10", 0, 1e4, 0, nullptr, "trajectory output rate (0 = every IMU sample)"},
    {"frame", ParamType::kString, "", "body", 0, 0, 0, nullptr,
     "the frame whose pose the trajectory files hold: body (slvnav's, x forward, y left, z up), or the sensor frame "
     "of the scenario node of that name (a node with sensor_to_body, such as imu_csv: the dataset's IMU frame)"}};
const ParamSpec kLimits[] = {
    {"max_samples", ParamType::kInt, "", "10000000", 1, 9.0e18, 0, nullptr,
     "samples all scenario streams may hold together (about 400 bytes each)"},
    {"min_reference_coverage", ParamType::kReal, "", "0.5", 0, 1, 0, nullptr,
     "share of a method's estimates inside the reference's span (scored) below which the run is refused"},
    {"imu_gap_factor", ParamType::kReal, "", "5", 1, 1e6, 0, nullptr,
     "a step of a method's IMU longer than this multiple of its median step is a gap"},
    {"imu_gaps", ParamType::kChoice, "", "warn", 0, 0, 0, "warn|refuse|split",
     "warn: count and warn the gaps of a method's IMU (each integrated in one step); refuse: fail the run at the "
     "first; split: warn, and integrate each gap in steps of the IMU's median step on rates interpolated across "
     "it"}};

const char* role_article(Role r) {
  switch (r) {
    case Role::kSource: return "a source";
    case Role::kPropagator: return "a propagator";
    case Role::kFilter: return "a filter";
    case Role::kMeasurementModel: return "a measurement model";
  }
  return "?";
}

}  // namespace

SpecList output_specs() { return {kOutput, std::size(kOutput)}; }
SpecList limits_specs() { return {kLimits, std::size(kLimits)}; }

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

namespace {

/// The top level of a configuration: seed, duration, output rate; then scenario, reference and methods.
class PlanBuilder {
 public:
  PlanBuilder(const ConfigNode& root, const std::string& file, const PluginRegistry& registry)
      : cx_(root, registry), channels_(cx_) {
    cx_.plan.file = file;
    cx_.plan.config_dir = fs::path(file).parent_path().string();
    char buf[17];
    std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(fnv1a64(canonical_text(root))));
    cx_.plan.config_hash = buf;
  }

  RunPlan build() {
    const ConfigNode& root = cx_.root;
    if (!root.is_map()) {
      cx_.diag.error(root.mark, "the configuration must be a YAML map");
      throw ConfigError(cx_.diag);
    }
    check_keys(root,
               {"schema_version", "seed", "duration_s", "plugin_paths", "output", "limits", "metrics", "scenario",
                "reference", "methods", "description", "definitions", "tune"},
               "the top level", cx_.diag);
    top_level();
    channels_.read();
    reference();
    output_frame();
    read_methods(cx_, channels_);
    // `tune:` only `slvnav tune` acts on (tune.hpp); every command checks it, against the methods read above.
    if (cx_.diag.empty()) read_tune(root, cx_.plan, cx_.registry, cx_.diag);
    if (!cx_.diag.empty()) throw ConfigError(cx_.diag);
    return std::move(cx_.plan);
  }

 private:
  void top_level() {
    static const ParamSpec kTop[] = {
        {"schema_version", ParamType::kInt, "", nullptr, 1, 1, 0, nullptr, "configuration format version"},
        {"duration", ParamType::kReal, "s", "0", 0, kMaxSeconds, 0, nullptr, "crop of all streams (0 = none)"},
    };
    const ConfigNode& root = cx_.root;
    ConfigNode subset;
    subset.kind = ConfigNode::Kind::kMap;
    subset.mark = root.mark;
    for (const char* k : {"schema_version", "duration_s"})
      if (const ConfigNode::Entry* e = root.find_entry(k)) subset.entries.push_back(*e);
    const Params p = cx_.params(&subset, root.mark, "the top level", kTop, std::size(kTop));
    if (const ConfigNode* s = root.find("seed")) read_seed(*s);
    if (p.has("duration")) cx_.plan.duration_s = p.real("duration");
    if (const ConfigNode* out = root.find("output")) {
      const Params op = cx_.params(out, out->mark, "output", kOutput, std::size(kOutput));
      if (op.has("rate")) cx_.plan.output_rate_hz = op.real("rate");
      if (op.has("frame")) cx_.plan.output_frame = op.text("frame");
    }
    if (const ConfigNode* lim = root.find("limits")) {
      const Params lp = cx_.params(lim, lim->mark, "limits", kLimits, std::size(kLimits));
      if (lp.has("max_samples")) cx_.plan.max_samples = static_cast<std::uint64_t>(lp.integer("max_samples"));
      if (lp.has("min_reference_coverage")) cx_.plan.min_reference_coverage = lp.real("min_reference_coverage");
      if (lp.has("imu_gap_factor")) cx_.plan.imu_gap_factor = lp.real("imu_gap_factor");
      if (lp.has("imu_gaps")) {
        const std::string policy = lp.text("imu_gaps");
        cx_.plan.imu_gaps = policy == "refuse"  ? RunPlan::ImuGapPolicy::kRefuse
                            : policy == "split" ? RunPlan::ImuGapPolicy::kSplit
                                                : RunPlan::ImuGapPolicy::kWarn;
      }
    }
    if (const ConfigNode* m = cx_.root.find("metrics")) read_metrics(*m);
  }

  /// `metrics:` (trajectory_metrics.hpp): the alignment list by hand (a list of words, which ParamSpec has no type
  /// for), every other key through the parameter checker like `limits:`.
  void read_metrics(const ConfigNode& block) {
    static const ParamSpec kMetrics[] = {
        {"align_first_poses", ParamType::kInt, "", "0", 0, 1e12, 0, nullptr,
         "the alignment is estimated from the first N associated poses (0 = all)"},
        {"align_first", ParamType::kReal, "s", "0", 0, kMaxSeconds, 0, nullptr,
         "the alignment is estimated from the poses within S seconds of the first (0 = all)"},
        {"rpe_lengths", ParamType::kRealVector, "m", "", 0, 1e9, 0, nullptr,
         "RPE sub-trajectory lengths of travelled distance (default: rpe_length_fractions of the path)",
         kMinExclusive},
        {"rpe_length_fractions", ParamType::kRealVector, "", "[0.1, 0.2, 0.3, 0.4, 0.5]", 0, 1, 0, nullptr,
         "RPE lengths as fractions of the reference path, truncated to centimetres", kMinExclusive}};
    TrajectoryMetricsOptions& o = cx_.plan.metrics;
    ConfigNode rest;
    rest.kind = ConfigNode::Kind::kMap;
    rest.mark = block.mark;
    if (block.is_map()) {
      for (const auto& e : block.entries)
        if (e.key == "alignment") read_alignments(e.value);
        else rest.entries.push_back(e);
    }
    const Params p = cx_.params(block.is_map() ? &rest : &block, block.mark, "metrics", kMetrics, std::size(kMetrics));
    if (p.has("align_first_poses")) o.align_first_poses = static_cast<std::size_t>(p.integer("align_first_poses"));
    if (p.has("align_first")) o.align_first_s = p.real("align_first");
    if (p.has("rpe_lengths")) o.rpe_lengths_m = p.reals("rpe_lengths");
    if (p.has("rpe_length_fractions")) o.rpe_length_fractions = p.reals("rpe_length_fractions");
  }

  void read_alignments(const ConfigNode& node) {
    std::vector<const ConfigNode*> items;
    if (node.is_scalar()) items.push_back(&node);
    for (const auto& i : node.items) items.push_back(&i);
    const std::vector<std::string> words(std::begin(kAlignmentWords), std::end(kAlignmentWords));
    if (items.empty())
      cx_.diag.error(node.mark, "metrics.alignment: expected an alignment or a list of them (" + join(words) + ")");
    std::vector<Alignment> out;
    for (const ConfigNode* i : items) {
      Alignment a;
      if (!i->is_scalar()) {
        cx_.diag.error(i->mark, std::string("metrics.alignment: expected an alignment word, got ") + i->kind_name() +
                                    " (" + join(words) + ")");
      } else if (!alignment_from_word(i->scalar, a)) {
        const std::string hint = closest_match(i->scalar, words);
        cx_.diag.error(i->mark, "metrics.alignment: unknown alignment '" + i->scalar + "'" +
                                    (hint.empty() ? "" : "; did you mean '" + hint + "'?") + " (" + join(words) + ")");
      } else if (std::find(out.begin(), out.end(), a) != out.end()) {
        cx_.diag.error(i->mark, "metrics.alignment: '" + i->scalar + "' is listed twice");
      } else {
        out.push_back(a);
      }
    }
    if (!out.empty()) cx_.plan.metrics.alignments = out;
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
      cx_.diag.error(node.mark, "seed must be a whole number from 0 to " +
                                    std::to_string(std::numeric_limits<std::uint64_t>::max()) + ", got " +
                                    (node.is_scalar() ? "'" + node.scalar + "'" : std::string(node.kind_name())));
      return;
    }
    cx_.plan.seed = v;
  }

  void reference() {
    const ConfigNode* ref = cx_.root.find("reference");
    if (ref == nullptr) {
      cx_.diag.error(cx_.root.mark, "missing 'reference': the pose channel that estimates are scored against");
      return;
    }
    if (!channels_.ordered()) return;
    cx_.plan.reference = channels_.channel(*ref, "reference", SampleKind::kPose);
    cx_.plan.reference_name = ref->is_scalar() ? ref->scalar : "";
  }

  /// output.frame naming a node: its sensor_to_body (v_b = C_sb v_s) turns the body's pose into the sensor's.
  void output_frame() {
    RunPlan& plan = cx_.plan;
    if (plan.output_frame == "body" || !channels_.ordered()) return;
    const ConfigNode* at = cx_.root.find("output") ? cx_.root.find("output")->find("frame") : nullptr;
    const Mark mark = at ? at->mark : cx_.root.mark;
    std::vector<std::string> names;
    for (const ScenarioNode& n : plan.nodes) {
      names.push_back(n.name);
      if (n.name != plan.output_frame) continue;
      if (n.type == nullptr || !n.params.has("sensor_to_body") || n.params.reals("sensor_to_body").size() != 9) {
        cx_.diag.error(mark, "output.frame '" + plan.output_frame + "': node '" + n.name + "' (type " +
                                 (n.type ? n.type->type_name : std::string("?")) +
                                 ") has no sensor_to_body parameter (a 3x3 rotation) that defines a frame; use body "
                                 "or a node such as imu_csv or mocap_csv");
        return;
      }
      const std::vector<double>& r = n.params.reals("sensor_to_body");
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) plan.output_C_sb(i, j) = r[static_cast<std::size_t>(3 * i + j)];
      return;
    }
    const std::string hint = closest_match(plan.output_frame, names);
    cx_.diag.error(mark, "output.frame '" + plan.output_frame + "': no scenario node of that name" +
                             (hint.empty() ? "" : "; did you mean '" + hint + "'?") + " (body, or one of: " +
                             join(names) + ")");
  }

  PlanContext cx_;
  ScenarioReader channels_;
};

}  // namespace

void configure_check(const RunPlan& plan, const PluginRegistry& registry) {
  Diagnostics diag;
  // `label` is the node's name as the runners give it (scenario.cpp, method_runner.cpp), for the supervisor.
  auto check = [&](const PluginType* type, const Params& params, const Mark& mark, const std::string& who,
                   const std::string& label) {
    if (type == nullptr) return;
    try {
      std::shared_ptr<Plugin> p = registry.create(*type, label);
      Status s = Status::ok();
      {
        const PluginCallScope scope(type->identity, label, "configure");
        s = p->configure(params);
      }
      if (!s.is_ok()) diag.error(mark, who + " (" + type->type_name + "): " + s.message());
    } catch (const std::exception& e) {
      diag.error(mark, who + " (" + type->type_name + "): configure failed: " + e.what());
    }
  };
  for (const auto& n : plan.nodes) check(n.type, n.params, n.mark, "scenario node '" + n.name + "'", n.name);
  for (const auto& m : plan.methods) {
    check(m.propagator, m.propagator_params, m.propagator_mark, "method '" + m.name + "' propagator",
          m.name + " propagator");
    check(m.filter, m.filter_params, m.filter_mark, "method '" + m.name + "' filter", m.name + " filter");
    for (std::size_t k = 0; k < m.aiding.size(); ++k)
      check(m.aiding[k].model, m.aiding[k].model_params, m.aiding[k].model_mark,
            "method '" + m.name + "' aiding[" + std::to_string(k) + "] model",
            m.name + " aiding[" + std::to_string(k) + "] (" + m.aiding[k].channel_name + ")");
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

/// Loads the plugin libraries whose types the tree can name, then builds the plan.
RunPlan load_and_build(const ConfigNode& root, const std::string& file, PluginRegistry& registry) {
  std::set<std::string> words;
  collect_scalars(root, words);
  registry.load_for(words);
  registry.throw_if_errors();
  return build_plan_from_tree(root, file, registry);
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
  return load_and_build(root, path, registry);
}

RunPlan build_plan_from_text(const std::string& text, const std::string& name, PluginRegistry& registry) {
  Diagnostics diag;
  const ConfigNode root = parse_config_text(text, name, diag);
  if (!diag.empty()) throw ConfigError(diag);
  return load_and_build(root, name, registry);
}

}  // namespace slvnav::engine
