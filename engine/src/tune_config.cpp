// The `tune:` block (tune.hpp): its checks, and the tuned method's node that both the evaluations and tuned.yaml
// use.
#include "plan_context.hpp"

#include <slvnav/engine/effective_config.hpp>
#include <slvnav/engine/tune.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <set>

namespace slvnav::engine {

double TuneParameter::value_at(double u) const {
  u = std::clamp(u, 0.0, 1.0);
  if (u == 0.0) return lo;  // the bounds exactly, not exp(log(lo)) one ulp away
  if (u == 1.0) return hi;
  if (log_scale) return std::exp(std::log(lo) + u * (std::log(hi) - std::log(lo)));
  return lo + u * (hi - lo);
}

double TuneParameter::unit_of(double value) const {
  if (log_scale) return std::clamp((std::log(value) - std::log(lo)) / (std::log(hi) - std::log(lo)), 0.0, 1.0);
  return std::clamp((value - lo) / (hi - lo), 0.0, 1.0);
}

namespace {

const ParamSpec kTuneTop[] = {
    {"method", ParamType::kString, "", nullptr, 0, 0, 0, nullptr, "the method to tune"},
    {"name", ParamType::kString, "", "", 0, 0, 0, nullptr, "the tuned method's name (default <method>_tuned)"},
    {"tune_seeds", ParamType::kInt, "", "3", 1, 100000, 0, nullptr, "Monte Carlo seeds the search evaluates"},
    {"held_out_seeds", ParamType::kInt, "", "3", 0, 100000, 0, nullptr,
     "Monte Carlo seeds disjoint from them, for the check of start and tuned values (0 = none)"},
    {"landscape_points", ParamType::kInt, "", "5", 0, 1000, 0, nullptr,
     "points per parameter of the 1-D sweep through the optimum (0 = none; else at least 2)"}};
const ParamSpec kTuneParameter[] = {
    {"path", ParamType::kString, "", nullptr, 0, 0, 0, nullptr, "path into the method's configuration"},
    {"bounds", ParamType::kRealVector, "", nullptr, kNoMin, kNoMax, 2, nullptr, "[lo, hi]"},
    {"scale", ParamType::kChoice, "", "linear", 0, 0, 0, "linear|log", "searched in the value or its log"}};
const ParamSpec kTuneStart[] = {
    {"start", ParamType::kReal, "", "0", kNoMin, kNoMax, 0, nullptr, "the search's first point"}};
const ParamSpec kWeights[] = {
    {"roll", ParamType::kReal, "", "0", 0, 1e12, 0, nullptr, "weight, per deg"},
    {"pitch", ParamType::kReal, "", "0", 0, 1e12, 0, nullptr, "weight, per deg"},
    {"heading", ParamType::kReal, "", "0", 0, 1e12, 0, nullptr, "weight, per deg"},
    {"east", ParamType::kReal, "", "0", 0, 1e12, 0, nullptr, "weight, per m"},
    {"north", ParamType::kReal, "", "0", 0, 1e12, 0, nullptr, "weight, per m"},
    {"height", ParamType::kReal, "", "0", 0, 1e12, 0, nullptr, "weight, per m"}};
const ParamSpec kNees[] = {
    {"attitude", ParamType::kReal, "", "0", 0, 1e12, 0, nullptr, "weight of |ln(NEES_att / 3)|"},
    {"position", ParamType::kReal, "", "0", 0, 1e12, 0, nullptr, "weight of |ln(NEES_pos / 3)|"}};
const ParamSpec kObjective[] = {
    {"over_seeds", ParamType::kChoice, "", "median", 0, 0, 0, "median|mean", "how the seeds' J combine"}};
const ParamSpec kOptimizer[] = {
    {"algorithm", ParamType::kChoice, "", "bobyqa", 0, 0, 0, "bobyqa|neldermead|grid", "the search"},
    {"max_evaluations", ParamType::kInt, "", "40", 1, 100000, 0, nullptr, "bobyqa, neldermead: calls at most"},
    {"grid_points", ParamType::kInt, "", "5", 2, 1000, 0, nullptr, "grid: points per parameter"},
    {"tolerance", ParamType::kReal, "", "0.001", 0, 0.5, kMinExclusive, nullptr,
     "bobyqa, neldermead: stop at steps below this, on the parameters scaled to [0, 1]"}};

/// The entries of `map` named in `keys`, as a map of their own (check_params then sees only them).
ConfigNode subset(const ConfigNode& map, std::initializer_list<const char*> keys) {
  ConfigNode s;
  s.kind = ConfigNode::Kind::kMap;
  s.mark = map.mark;
  for (const char* k : keys)
    if (const ConfigNode::Entry* e = map.find_entry(k)) s.entries.push_back(*e);
  return s;
}

/// "filter.params.beta[2]" -> filter, params, beta, [2]; false (with `why`) when it is not of that form.
bool parse_path(const std::string& text, std::vector<TunePathStep>& steps, std::string& why) {
  std::size_t i = 0;
  const auto ident = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; };
  while (i < text.size()) {
    std::size_t j = i;
    while (j < text.size() && ident(text[j])) ++j;
    if (j == i) {
      why = "expected a key at character " + std::to_string(i + 1);
      return false;
    }
    steps.push_back({text.substr(i, j - i), -1});
    i = j;
    while (i < text.size() && text[i] == '[') {
      std::size_t k = i + 1;
      while (k < text.size() && std::isdigit(static_cast<unsigned char>(text[k]))) ++k;
      if (k == i + 1 || k >= text.size() || text[k] != ']') {
        why = "expected [index] at character " + std::to_string(i + 1);
        return false;
      }
      steps.push_back({"", std::atoi(text.substr(i + 1, k - i - 1).c_str())});
      i = k + 1;
    }
    if (i < text.size()) {
      if (text[i] != '.' || i + 1 == text.size()) {
        why = "expected '.' at character " + std::to_string(i + 1);
        return false;
      }
      ++i;
    }
  }
  if (steps.empty()) why = "it is empty";
  return !steps.empty();
}

/// The node at `steps` inside `method`, or nullptr with `why` (the keys there, the closest one).
const ConfigNode* walk(const ConfigNode& method, const std::vector<TunePathStep>& steps, std::string& why) {
  const ConfigNode* n = &method;
  std::string at = "the method";
  for (const TunePathStep& s : steps) {
    if (s.index < 0) {
      if (!n->is_map()) {
        why = at + " is " + n->kind_name() + ", not a map with '" + s.key + "'";
        return nullptr;
      }
      const ConfigNode* child = n->find(s.key);
      if (child == nullptr) {
        std::vector<std::string> keys;
        for (const auto& e : n->entries) keys.push_back(e.key);
        const std::string hint = closest_match(s.key, keys);
        why = at + " has no key '" + s.key + "'" + (hint.empty() ? " (it has: " + join(keys) + ")"
                                                                 : "; did you mean '" + hint + "'?");
        return nullptr;
      }
      at = at == "the method" ? s.key : at + "." + s.key;
      n = child;
    } else {
      if (!n->is_sequence() || static_cast<std::size_t>(s.index) >= n->items.size()) {
        why = at + (n->is_sequence() ? " has " + std::to_string(n->items.size()) + " elements, no [" +
                                           std::to_string(s.index) + "]"
                                     : " is not a list");
        return nullptr;
      }
      at += "[" + std::to_string(s.index) + "]";
      n = &n->items[static_cast<std::size_t>(s.index)];
    }
  }
  return n;
}

bool parse_real(const std::string& s, double& v) {
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, v);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(v);
}

/// The shortest text that reads back as `v`: tuned.yaml's values are the evaluated ones exactly.
std::string real_text(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

ConfigNode scalar(const std::string& text, const Mark& mark) {
  ConfigNode n;
  n.kind = ConfigNode::Kind::kScalar;
  n.scalar = text;
  n.mark = mark;
  return n;
}

ConfigNode empty_map(const Mark& mark) {
  ConfigNode n;
  n.kind = ConfigNode::Kind::kMap;
  n.mark = mark;
  return n;
}

/// The effective configuration of method `name` (inherits merged, defaults filled); nullptr when it has none.
const ConfigNode* effective_method_of(const ConfigNode& effective_root, const std::string& name) {
  const ConfigNode* methods = effective_root.find("methods");
  return methods != nullptr ? methods->find(name) : nullptr;
}

}  // namespace

Mark tune_mark() {
  static const auto name = std::make_shared<const std::string>("slvnav tune");
  Mark m;
  m.file = name;
  return m;
}

ConfigNode tuned_method_node(const TuneSpec& spec, const ConfigNode& effective, const std::vector<double>& values) {
  ConfigNode out = empty_map(tune_mark());
  out.set("inherits", tune_mark(), scalar(spec.method, tune_mark()));
  for (std::size_t p = 0; p < spec.parameters.size(); ++p) {
    const TuneParameter& par = spec.parameters[p];
    ConfigNode* cur = &out;
    const ConfigNode* eff = &effective;
    for (std::size_t k = 0; k < par.steps.size(); ++k) {
      const TunePathStep& s = par.steps[k];
      const bool last = k + 1 == par.steps.size();
      if (s.index < 0) {
        const ConfigNode* eff_child = eff->find(s.key);
        if (last) {
          cur->set(s.key, par.mark, scalar(real_text(values[p]), par.mark));
          break;
        }
        if (cur->find(s.key) == nullptr) {
          // A map merges key by key over the inherited one; a list is replaced whole, so it is copied whole.
          const bool next_is_index = par.steps[k + 1].index >= 0;
          cur->set(s.key, par.mark, next_is_index ? *eff_child : empty_map(par.mark));
        }
        cur = &std::find_if(cur->entries.begin(), cur->entries.end(),
                            [&](const ConfigNode::Entry& e) { return e.key == s.key; })->value;
        eff = eff_child;
      } else {
        ConfigNode& item = cur->items[static_cast<std::size_t>(s.index)];
        if (last) {
          item = scalar(real_text(values[p]), par.mark);
          break;
        }
        cur = &item;
        eff = &eff->items[static_cast<std::size_t>(s.index)];
      }
    }
  }
  return out;
}

ConfigNode tune_evaluation_tree(const ConfigNode& root, const TuneSpec& spec, const ConfigNode& effective,
                                const std::vector<double>& values) {
  ConfigNode tree = root;
  // Without tune: the evaluation's plan is not a tuning file (and graph.cpp would check the block again).
  tree.entries.erase(std::remove_if(tree.entries.begin(), tree.entries.end(),
                                    [](const ConfigNode::Entry& e) { return e.key == "tune"; }),
                     tree.entries.end());
  for (ConfigNode::Entry& e : tree.entries)
    if (e.key == "methods") e.value.set(spec.tuned_name, Mark{}, tuned_method_node(spec, effective, values));
  return tree;
}

std::optional<TuneSpec> read_tune(const ConfigNode& root, const RunPlan& plan, const PluginRegistry& registry,
                                  Diagnostics& diag, bool for_tuning) {
  const ConfigNode* block = root.find("tune");
  if (block == nullptr) return std::nullopt;
  const std::size_t errors_before = diag.size();
  if (!block->is_map()) {
    diag.error(block->mark, "tune: expected a map (method, parameters, objective, ...), found " +
                                std::string(block->kind_name()));
    return std::nullopt;
  }
  check_keys(*block,
             {"method", "name", "parameters", "objective", "tune_seeds", "held_out_seeds", "optimizer",
              "landscape_points"},
             "tune", diag);
  TuneSpec spec;
  const ConfigNode top = subset(*block, {"method", "name", "tune_seeds", "held_out_seeds", "landscape_points"});
  const Params tp = check_params(&top, block->mark, "tune", kTuneTop, std::size(kTuneTop), plan.config_dir, diag);
  if (tp.has("tune_seeds")) spec.tune_seeds = static_cast<int>(tp.integer("tune_seeds"));
  if (tp.has("held_out_seeds")) spec.held_out_seeds = static_cast<int>(tp.integer("held_out_seeds"));
  if (tp.has("landscape_points")) {
    spec.landscape_points = static_cast<int>(tp.integer("landscape_points"));
    if (spec.landscape_points == 1)
      diag.error(block->find("landscape_points")->mark, "tune.landscape_points: 0 (none) or at least 2, got 1");
  }
  const ConfigNode* method_node = block->find("method");
  if (tp.has("method")) {
    spec.method = tp.text("method");
    std::vector<std::string> names;
    for (const MethodSpec& m : plan.methods) names.push_back(m.name);
    if (std::find(names.begin(), names.end(), spec.method) == names.end()) {
      const std::string hint = closest_match(spec.method, names);
      diag.error(method_node->mark, "tune.method: no method '" + spec.method + "'" +
                                        (hint.empty() ? " (methods: " + join(names) + ")"
                                                      : "; did you mean '" + hint + "'?"));
    } else {
      const MethodSpec& m = *std::find_if(plan.methods.begin(), plan.methods.end(),
                                          [&](const MethodSpec& x) { return x.name == spec.method; });
      if (m.kind != MethodSpec::Kind::kInertial)
        diag.error(method_node->mark, "tune.method: '" + spec.method +
                                          "' scores a pose channel; it has no parameters of its own to tune");
    }
  }
  spec.tuned_name = tp.has("name") && !tp.text("name").empty() ? tp.text("name") : spec.method + "_tuned";

  // objective
  const ConfigNode* obj = block->find("objective");
  if (obj == nullptr) {
    diag.error(block->mark, "tune: missing 'objective' (e.g. {rmse: {roll: 1, pitch: 1, heading: 1}})");
  } else if (!obj->is_map()) {
    diag.error(obj->mark, "tune.objective: expected a map (rmse, max_abs, nees, over_seeds), found " +
                              std::string(obj->kind_name()));
  } else {
    check_keys(*obj, {"rmse", "max_abs", "nees", "over_seeds"}, "tune.objective", diag);
    const ConfigNode rest = subset(*obj, {"over_seeds"});
    const Params op = check_params(&rest, obj->mark, "tune.objective", kObjective, std::size(kObjective),
                                   plan.config_dir, diag);
    if (const ConfigNode* nees = obj->find("nees")) {
      const Params np = check_params(nees, obj->mark, "tune.objective.nees", kNees, std::size(kNees),
                                     plan.config_dir, diag);
      if (np.has("attitude")) spec.objective.nees_attitude_weight = np.real("attitude");
      if (np.has("position")) spec.objective.nees_position_weight = np.real("position");
    }
    if (op.has("over_seeds")) spec.objective.median = op.text("over_seeds") == "median";
    for (const auto& [key, weights] : {std::pair{"rmse", &spec.objective.rmse_weight},
                                       std::pair{"max_abs", &spec.objective.max_abs_weight}}) {
      const ConfigNode* w = obj->find(key);
      if (w == nullptr) continue;
      const Params wp = check_params(w, obj->mark, std::string("tune.objective.") + key, kWeights,
                                     std::size(kWeights), plan.config_dir, diag);
      for (int c = 0; c < kNumErrorChannels; ++c)
        if (wp.has(kErrorChannelNames[c])) (*weights)[static_cast<std::size_t>(c)] = wp.real(kErrorChannelNames[c]);
    }
    double total = spec.objective.nees_attitude_weight + spec.objective.nees_position_weight;
    for (int c = 0; c < kNumErrorChannels; ++c)
      total += spec.objective.rmse_weight[static_cast<std::size_t>(c)] +
               spec.objective.max_abs_weight[static_cast<std::size_t>(c)];
    if (total <= 0.0 && diag.size() == errors_before)
      diag.error(obj->mark, "tune.objective: every weight is 0; give at least one (rmse, max_abs or nees)");
  }

  // optimizer
  if (const ConfigNode* opt = block->find("optimizer")) {
    const Params op = check_params(opt, block->mark, "tune.optimizer", kOptimizer, std::size(kOptimizer),
                                   plan.config_dir, diag);
    if (op.has("algorithm")) {
      const std::string a = op.text("algorithm");
      spec.algorithm = a == "bobyqa" ? TuneSpec::Algorithm::kBobyqa
                       : a == "neldermead" ? TuneSpec::Algorithm::kNelderMead
                                           : TuneSpec::Algorithm::kGrid;
    }
    if (op.has("max_evaluations")) spec.max_evaluations = static_cast<int>(op.integer("max_evaluations"));
    if (op.has("grid_points")) spec.grid_points = static_cast<int>(op.integer("grid_points"));
    if (op.has("tolerance")) spec.tolerance = op.real("tolerance");
  }

  // parameters
  const ConfigNode* params = block->find("parameters");
  if (params == nullptr) {
    diag.error(block->mark, "tune: missing 'parameters' (a list of {path, bounds})");
  } else if (!params->is_sequence() || params->items.empty() || params->items.size() > 8) {
    diag.error(params->mark, "tune.parameters: expected a list of 1 to 8 entries {path, bounds}, found " +
                                 (params->is_sequence() ? std::to_string(params->items.size()) + " entries"
                                                        : std::string(params->kind_name())));
  } else {
    for (std::size_t i = 0; i < params->items.size(); ++i) {
      const ConfigNode& item = params->items[i];
      const std::string where = "tune.parameters[" + std::to_string(i) + "]";
      if (!item.is_map()) {
        diag.error(item.mark, where + ": expected a map {path, bounds, scale, start}");
        continue;
      }
      check_keys(item, {"path", "bounds", "scale", "start"}, where, diag);
      const std::size_t before = diag.size();
      const ConfigNode own = subset(item, {"path", "bounds", "scale"});
      const Params pp = check_params(&own, item.mark, where, kTuneParameter, std::size(kTuneParameter),
                                     plan.config_dir, diag);
      TuneParameter par;
      if (pp.has("path")) {
        par.path = pp.text("path");
        par.mark = item.find("path")->mark;
        std::string why;
        if (!parse_path(par.path, par.steps, why)) diag.error(par.mark, where + ".path: '" + par.path + "': " + why);
        for (const TuneParameter& other : spec.parameters)
          if (other.path == par.path) diag.error(par.mark, where + ".path: '" + par.path + "' is tuned twice");
      }
      if (pp.has("bounds")) {
        const std::vector<double>& b = pp.reals("bounds");
        par.lo = b[0];
        par.hi = b[1];
        if (!(par.lo < par.hi))
          diag.error(item.find("bounds")->mark, where + ".bounds: lo < hi needed, got [" + real_text(par.lo) + ", " +
                                                    real_text(par.hi) + "]");
      }
      par.log_scale = pp.has("scale") && pp.text("scale") == "log";
      if (par.log_scale && par.lo <= 0.0)
        diag.error(item.find("scale")->mark, where + ".scale: log needs bounds above 0, got lo = " + real_text(par.lo));
      if (const ConfigNode* s = item.find("start")) {
        const ConfigNode one = subset(item, {"start"});
        const Params sp = check_params(&one, item.mark, where, kTuneStart, 1, plan.config_dir, diag);
        if (sp.has("start")) par.start = sp.real("start");
        if (sp.has("start") && (par.start < par.lo || par.start > par.hi) && par.lo < par.hi)
          diag.error(s->mark, where + ".start: " + real_text(par.start) + " lies outside the bounds [" +
                                  real_text(par.lo) + ", " + real_text(par.hi) + "]");
      }
      if (diag.size() == before) spec.parameters.push_back(par);
    }
  }
  if (spec.algorithm == TuneSpec::Algorithm::kGrid && !spec.parameters.empty()) {
    double points = 1.0;
    for (std::size_t i = 0; i < spec.parameters.size(); ++i) points *= spec.grid_points;
    if (points > 100000)
      diag.error(block->find("optimizer")->mark, "tune.optimizer: the grid has " + real_text(points) +
                                                     " points (grid_points ^ parameters); at most 100000");
  }
  if (diag.size() != errors_before) return std::nullopt;

  // Each path against the method's effective configuration, the start from it when not given, and both bounds
  // through the plan's checks (a bound the plugin refuses is reported at the bounds, before any run).
  const ConfigNode effective = effective_config(root, registry, plan.config_dir);
  const ConfigNode* method = effective_method_of(effective, spec.method);
  if (method == nullptr) return std::nullopt;  // reported above
  for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
    TuneParameter& par = spec.parameters[i];
    const std::string where = "tune.parameters[" + std::to_string(i) + "].path";
    std::string why;
    const ConfigNode* at = walk(*method, par.steps, why);
    if (at == nullptr) {
      diag.error(par.mark, where + ": '" + par.path + "' is not in method '" + spec.method + "': " + why +
                               " (see `slvnav config` for its keys)");
      continue;
    }
    double current = 0.0;
    if (at->is_sequence()) {
      diag.error(par.mark, where + ": '" + par.path + "' is a list of " + std::to_string(at->items.size()) +
                               " values; tune one element as " + par.path + "[i]");
      continue;
    }
    if (!at->is_scalar() || !parse_real(at->scalar, current)) {
      diag.error(par.mark, where + ": '" + par.path + "' is " +
                               (at->is_scalar() ? "'" + at->scalar + "'" : std::string(at->kind_name())) +
                               ", not a number");
      continue;
    }
    const ConfigNode* item = &block->find("parameters")->items[i];
    if (item->find("start") == nullptr) {
      if (current < par.lo || current > par.hi) {
        diag.error(item->find("bounds")->mark,
                   where + ": the method's value " + real_text(current) + " lies outside the bounds [" +
                       real_text(par.lo) + ", " + real_text(par.hi) + "]; widen them or give a start");
        continue;
      }
      par.start = current;
    }
  }
  if (diag.size() != errors_before) return std::nullopt;
  for (const MethodSpec& m : plan.methods)
    if (for_tuning && m.name == spec.tuned_name) {
      // tuned.yaml includes this file and defines the tuned method: a method of that name here would be replaced.
      const ConfigNode* name = block->find("name");
      diag.error(name != nullptr ? name->mark : method_node->mark,
                 "tune: the tuned method's name '" + spec.tuned_name + "' is a method of the file already" +
                     (name != nullptr ? "" : "; choose another with tune.name"));
      return std::nullopt;
    }
  for (int side = 0; side < 2; ++side) {
    std::vector<double> values;
    for (const TuneParameter& par : spec.parameters) values.push_back(side == 0 ? par.lo : par.hi);
    try {
      build_plan_from_tree(tune_evaluation_tree(root, spec, *method, values), plan.file, registry);
    } catch (const ConfigError& e) {
      for (const auto& d : e.diagnostics().items())
        diag.error(d.mark, std::string("tune: with every parameter at its ") + (side == 0 ? "lower" : "upper") +
                               " bound: " + d.message);
    }
  }
  if (diag.size() != errors_before) return std::nullopt;
  return spec;
}

}  // namespace slvnav::engine
