#include <slvnav/engine/effective_config.hpp>

#include "plan_context.hpp"

#include <algorithm>
#include <sstream>

namespace slvnav::engine {

namespace {

/// `block` (a `{type, params}` map) with its plugin's parameters filled in; unchanged when the type is unknown.
ConfigNode typed(const ConfigNode& block, const PluginRegistry& registry, const std::string& config_dir) {
  const ConfigNode* type = block.find("type");
  const PluginType* t = type != nullptr && type->is_scalar() ? registry.find(type->scalar) : nullptr;
  if (t == nullptr) return block;
  ConfigNode out = block;
  const ConfigNode::Entry* params = block.find_entry("params");
  out.set("params", params ? params->key_mark : Mark{},
          with_defaults(params ? &params->value : nullptr, t->params(), t->param_count(), config_dir));
  return out;
}

/// A method's initial_state: kInit's keys with defaults, its rest: block with kRest's when it is given.
ConfigNode initial_state(const ConfigNode* init, const std::string& config_dir) {
  ConfigNode own;
  own.kind = ConfigNode::Kind::kMap;
  const ConfigNode::Entry* rest = nullptr;
  if (init != nullptr && init->is_map()) {
    own.mark = init->mark;
    for (const ConfigNode::Entry& e : init->entries)
      if (e.key == "rest")
        rest = &e;
      else
        own.entries.push_back(e);
  }
  const SpecList specs = initial_state_specs();
  ConfigNode out = with_defaults(&own, specs.specs, specs.count, config_dir);
  // imu_noise_inflation means something with imu_noise: file only, and is refused elsewhere: its default is not
  // part of the effective form of another choice.
  const ConfigNode* noise = out.find("imu_noise");
  if (noise == nullptr || noise->scalar != "file")
    out.entries.erase(std::remove_if(out.entries.begin(), out.entries.end(),
                                     [](const ConfigNode::Entry& e) {
                                       return e.key == "imu_noise_inflation" && !e.value.mark.file;
                                     }),
                      out.entries.end());
  if (rest != nullptr) {
    const SpecList r = rest_specs();
    out.set("rest", rest->key_mark, with_defaults(&rest->value, r.specs, r.count, config_dir));
  }
  return out;
}

ConfigNode method(const ConfigNode& m, const PluginRegistry& registry, const std::string& config_dir) {
  ConfigNode out = m;
  for (ConfigNode::Entry& e : out.entries) {
    if (e.key == "propagator" || e.key == "filter") {
      e.value = typed(e.value, registry, config_dir);
    } else if (e.key == "aiding" && e.value.is_sequence()) {
      for (ConfigNode& a : e.value.items)
        if (a.is_map())
          for (ConfigNode::Entry& ae : a.entries)
            if (ae.key == "model") ae.value = typed(ae.value, registry, config_dir);
    }
  }
  if (m.find("propagator") != nullptr) {
    const ConfigNode::Entry* init = m.find_entry("initial_state");
    out.set("initial_state", init ? init->key_mark : Mark{},
            initial_state(init ? &init->value : nullptr, config_dir));
  }
  return out;
}

std::string origin(const Mark& m) { return m.file ? m.str() : "default"; }

/// A scalar as YAML text: plain when it reads back as the same string, double-quoted otherwise.
std::string scalar_text(const std::string& s) {
  const bool dash = s.front() == '-' && (s.size() == 1 || s[1] == ' ');  // "-" or "- x" would start a list item
  const bool plain = !s.empty() && s.front() != ' ' && s.back() != ' ' && !dash && s.front() != '?' &&
                     s.find_first_of(":#{}[],&*!|>'\"%@`\n\t\\") == std::string::npos;
  if (plain) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    if (c == '\n') {
      q += "\\n";
      continue;
    }
    q += c;
  }
  return q + "\"";
}

bool all_scalars(const ConfigNode& seq) {
  for (const ConfigNode& item : seq.items)
    if (!item.is_scalar() && !item.is_null()) return false;
  return true;
}

std::string flow(const ConfigNode& seq) {
  std::string s = "[";
  for (std::size_t i = 0; i < seq.items.size(); ++i)
    s += (i ? ", " : "") + (seq.items[i].is_null() ? std::string("null") : scalar_text(seq.items[i].scalar));
  return s + "]";
}

void emit(std::ostringstream& out, const ConfigNode& node, const std::string& indent);

/// `prefix` is what stands before the value on its line ("key:" or "-").
void emit_value(std::ostringstream& out, const std::string& prefix, const ConfigNode& v, const std::string& indent) {
  switch (v.kind) {
    case ConfigNode::Kind::kNull: out << indent << prefix << " null  # " << origin(v.mark) << "\n"; break;
    case ConfigNode::Kind::kScalar:
      out << indent << prefix << " " << scalar_text(v.scalar) << "  # " << origin(v.mark) << "\n";
      break;
    case ConfigNode::Kind::kSequence:
      if (all_scalars(v)) {
        out << indent << prefix << " " << flow(v) << "  # " << origin(v.mark) << "\n";
      } else {
        out << indent << prefix << "\n";
        for (const ConfigNode& item : v.items) emit_value(out, "-", item, indent + "  ");
      }
      break;
    case ConfigNode::Kind::kMap:
      if (v.entries.empty()) {
        out << indent << prefix << " {}  # " << origin(v.mark) << "\n";
      } else {
        out << indent << prefix << "\n";
        emit(out, v, indent + "  ");
      }
      break;
  }
}

void emit(std::ostringstream& out, const ConfigNode& node, const std::string& indent) {
  for (const ConfigNode::Entry& e : node.entries) emit_value(out, scalar_text(e.key) + ":", e.value, indent);
}

}  // namespace

ConfigNode effective_config(const ConfigNode& root, const PluginRegistry& registry, const std::string& config_dir) {
  ConfigNode out;
  out.kind = ConfigNode::Kind::kMap;
  out.mark = root.mark;
  Diagnostics diag;
  for (const ConfigNode::Entry& e : root.entries) {
    if (e.key == "definitions") continue;
    if (e.key == "scenario" && e.value.is_map()) {
      ConfigNode scenario = e.value;
      for (ConfigNode::Entry& n : scenario.entries) n.value = typed(n.value, registry, config_dir);
      out.entries.push_back({e.key, e.key_mark, std::move(scenario)});
    } else if (e.key == "methods" && e.value.is_map()) {
      ConfigNode methods = e.value;
      MethodInheritance inheritance(e.value, diag);
      for (std::size_t k = 0; k < methods.entries.size(); ++k)
        if (const std::optional<ConfigNode>& m = inheritance.resolved(e.value.entries[k])) {
          ConfigNode merged = method(*m, registry, config_dir);
          // label is the method's own, not inherited (plan_method.cpp): the merge's is replaced by its own or none.
          merged.entries.erase(std::remove_if(merged.entries.begin(), merged.entries.end(),
                                              [](const ConfigNode::Entry& x) { return x.key == "label"; }),
                               merged.entries.end());
          if (const ConfigNode::Entry* own = e.value.entries[k].value.find_entry("label"))
            merged.entries.push_back(*own);
          methods.entries[k].value = std::move(merged);
        }
      out.entries.push_back({e.key, e.key_mark, std::move(methods)});
    } else if (e.key == "plugin_paths") {
      ConfigNode paths = e.value;
      if (paths.is_scalar()) paths.scalar = resolved_path(paths, config_dir);
      for (ConfigNode& item : paths.items)
        if (item.is_scalar()) item.scalar = resolved_path(item, config_dir);
      out.entries.push_back({e.key, e.key_mark, std::move(paths)});
    } else {
      out.entries.push_back(e);
    }
  }
  if (!diag.empty()) throw ConfigError(diag);
  for (const auto& [key, specs] : {std::pair{"output", output_specs()}, std::pair{"limits", limits_specs()}}) {
    const ConfigNode::Entry* given = root.find_entry(key);
    out.set(key, given ? given->key_mark : Mark{},
            with_defaults(given ? &given->value : nullptr, specs.specs, specs.count, config_dir));
  }
  return out;
}

std::string effective_config_yaml(const ConfigNode& tree, const std::string& title) {
  std::ostringstream out;
  std::istringstream lines(title);
  for (std::string l; std::getline(lines, l);) out << "# " << l << "\n";
  emit(out, tree, "");
  return out.str();
}

}  // namespace slvnav::engine
