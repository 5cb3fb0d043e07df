#include <slvnav/engine/params_check.hpp>

#include <slvnav/earth_model.hpp>
#include <slvnav/nav_math.hpp>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>
#include <unordered_map>

namespace slvnav::engine {

namespace {

constexpr double kStandardGravity = earth::kStandardGravity;

const std::map<std::string, double>& unit_table() {
  static const std::map<std::string, double> table = {
      {"", 1.0},
      {"m", 1.0},
      {"mm", 1e-3},
      {"cm", 1e-2},
      {"s", 1.0},
      {"ms", 1e-3},
      {"us", 1e-6},
      {"ns", 1e-9},
      {"hz", 1.0},
      {"px", 1.0},
      {"rad", 1.0},
      {"deg", kDegToRad},
      {"rad_s", 1.0},
      {"deg_s", kDegToRad},
      {"deg_h", kDegToRad / 3600.0},
      {"deg_sqrt_h", kDegToRad / 60.0},  // deg/sqrt(h) -> rad/sqrt(s): sqrt(3600 s) = 60
      {"rad_sqrt_s", 1.0},
      {"m_s", 1.0},
      {"m_s2", 1.0},
      {"g", kStandardGravity},
      {"mg", 1e-3 * kStandardGravity},
      {"ug", 1e-6 * kStandardGravity},
      {"ug_sqrt_hz", 1e-6 * kStandardGravity},  // ug/sqrt(Hz) -> (m/s^2)/sqrt(Hz)
      {"m_s_sqrt_h", 1.0 / 60.0},              // velocity random walk
  };
  return table;
}

const char* type_word(ParamType t) {
  switch (t) {
    case ParamType::kReal: return "number";
    case ParamType::kInt: return "integer";
    case ParamType::kBool: return "true/false";
    case ParamType::kString: return "text";
    case ParamType::kChoice: return "choice";
    case ParamType::kPath: return "file path";
    case ParamType::kRealVector: return "list of numbers";
  }
  return "?";
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  const char* begin = s.c_str();
  char* end = nullptr;
  errno = 0;
  out = std::strtod(begin, &end);
  return end != begin && *end == '\0' && errno != ERANGE && std::isfinite(out);
}

bool parse_int(const std::string& s, std::int64_t& out) {
  if (s.empty()) return false;
  const char* begin = s.c_str();
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(begin, &end, 10);
  return end != begin && *end == '\0' && errno != ERANGE;
}

std::vector<std::string> split_choices(const char* choices) {
  std::vector<std::string> out;
  if (choices == nullptr) return out;
  std::string cur;
  for (const char* c = choices; *c; ++c) {
    if (*c == '|') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += *c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

bool min_exclusive(const ParamSpec& s) { return (s.flags & kMinExclusive) != 0; }
bool max_exclusive(const ParamSpec& s) { return (s.flags & kMaxExclusive) != 0; }

std::string range_text(const ParamSpec& s, const std::string& what) {
  const bool lo = s.min > kNoMin, hi = s.max < kNoMax;
  const char* lo_op = min_exclusive(s) ? " < " : " <= ";
  const char* hi_op = max_exclusive(s) ? " < " : " <= ";
  if (lo && hi) return fmt(s.min) + lo_op + what + hi_op + fmt(s.max);
  if (lo) return what + (min_exclusive(s) ? " > " : " >= ") + fmt(s.min);
  if (hi) return what + hi_op + fmt(s.max);
  return "";
}

bool in_range(const ParamSpec& s, double v) {
  if (s.min > kNoMin && (min_exclusive(s) ? !(v > s.min) : !(v >= s.min))) return false;
  if (s.max < kNoMax && (max_exclusive(s) ? !(v < s.max) : !(v <= s.max))) return false;
  return true;
}

/// One value node checked against its spec: the shared context of the per-type converters below.
struct ValueCheck {
  const ParamSpec& spec;
  const ConfigNode& node;
  const std::string& key;
  Diagnostics& diag;

  bool fail(const Mark& mark, const std::string& message) const {
    diag.error(mark, message);
    return false;
  }
  bool scalar_expected() const {
    return fail(node.mark, key + ": expected a " + std::string(type_word(spec.type)) + ", found " + node.kind_name());
  }
  bool check_range(const Mark& mark, double v, const std::string& what) const {
    if (in_range(spec, v)) return true;
    return fail(mark, what + " = " + fmt(v) + "; violated constraint: " + range_text(spec, what));
  }
};

bool convert_real(const ValueCheck& c, double si_factor, Params::Value& out) {
  double v;
  if (!c.node.is_scalar()) return c.scalar_expected();
  if (!parse_double(c.node.scalar, v)) return c.fail(c.node.mark, c.key + ": expected a number, found '" + c.node.scalar + "'");
  if (!c.check_range(c.node.mark, v, c.key)) return false;
  out = v * si_factor;
  return true;
}

bool convert_int(const ValueCheck& c, Params::Value& out) {
  std::int64_t v;
  if (!c.node.is_scalar()) return c.scalar_expected();
  if (!parse_int(c.node.scalar, v)) return c.fail(c.node.mark, c.key + ": expected an integer, found '" + c.node.scalar + "'");
  if (!c.check_range(c.node.mark, static_cast<double>(v), c.key)) return false;
  out = v;
  return true;
}

bool convert_bool(const ValueCheck& c, Params::Value& out) {
  if (!c.node.is_scalar()) return c.scalar_expected();
  const std::string& w = c.node.scalar;
  if (w == "true" || w == "True" || w == "yes") {
    out = true;
  } else if (w == "false" || w == "False" || w == "no") {
    out = false;
  } else {
    return c.fail(c.node.mark, c.key + ": expected true or false, found '" + w + "'");
  }
  return true;
}

bool convert_choice(const ValueCheck& c, Params::Value& out) {
  if (!c.node.is_scalar()) return c.scalar_expected();
  const auto choices = split_choices(c.spec.choices);
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (choices[i] == c.node.scalar) {
      out = ChoiceValue{static_cast<std::int64_t>(i), c.node.scalar};
      return true;
    }
  }
  const std::string hint = closest_match(c.node.scalar, choices);
  return c.fail(c.node.mark, c.key + ": '" + c.node.scalar + "' is not one of " + join(choices, ", ") +
                                 (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
}

void clear_marks(ConfigNode& node) {
  node.mark = Mark{};
  for (ConfigNode& item : node.items) clear_marks(item);
  for (ConfigNode::Entry& e : node.entries) {
    e.key_mark = Mark{};
    clear_marks(e.value);
  }
}

bool convert_path(const ValueCheck& c, const std::string& config_dir, Params::Value& out) {
  if (!c.node.is_scalar() || c.node.scalar.empty()) return c.scalar_expected();
  const boost::filesystem::path p(resolved_path(c.node, config_dir));
  if ((c.spec.flags & kOutputPath) == 0 && !boost::filesystem::exists(p))
    return c.fail(c.node.mark, c.key + ": file '" + p.string() + "' does not exist");
  out = p.string();
  return true;
}

bool convert_vector(const ValueCheck& c, double si_factor, Params::Value& out) {
  if (c.node.is_scalar())
    return c.fail(c.node.mark, c.key + ": expected a list of numbers like [1, 2, 3], found '" + c.node.scalar + "'");
  if (!c.node.is_sequence()) return c.scalar_expected();
  std::vector<double> values;
  bool ok = true;
  for (std::size_t i = 0; i < c.node.items.size(); ++i) {
    const ConfigNode& item = c.node.items[i];
    const std::string what = c.key + "[" + std::to_string(i) + "]";
    double v;
    if (!item.is_scalar() || !parse_double(item.scalar, v)) {
      ok = c.fail(item.mark, what + ": expected a number");
    } else if (!c.check_range(item.mark, v, what)) {
      ok = false;
    } else {
      values.push_back(v * si_factor);
    }
  }
  if (c.spec.length > 0 && static_cast<int>(c.node.items.size()) != c.spec.length) {
    ok = c.fail(c.node.mark, c.key + ": expected " + std::to_string(c.spec.length) + " numbers, found " +
                                 std::to_string(c.node.items.size()));
  } else if (c.node.items.empty()) {
    ok = c.fail(c.node.mark, c.key + ": expected at least one number");
  }
  if (!ok) return false;
  out = std::move(values);
  return true;
}

/// Checks and converts one value node. Returns false (with a diagnostic) when it is invalid.
bool convert_value(const ParamSpec& spec, const ConfigNode& node, const std::string& key,
                   const std::string& config_dir, double si_factor, Params::Value& out, Diagnostics& diag) {
  const ValueCheck c{spec, node, key, diag};
  switch (spec.type) {
    case ParamType::kReal: return convert_real(c, si_factor, out);
    case ParamType::kInt: return convert_int(c, out);
    case ParamType::kBool: return convert_bool(c, out);
    case ParamType::kString:
      if (!node.is_scalar()) return c.scalar_expected();
      out = node.scalar;
      return true;
    case ParamType::kChoice: return convert_choice(c, out);
    case ParamType::kPath: return convert_path(c, config_dir, out);
    case ParamType::kRealVector: return convert_vector(c, si_factor, out);
  }
  return false;
}

// --- Cross-parameter rules (ParamSpec::rule) -------------------------------------------------------------------

/// A parsed rule: "<op> other" (numeric) or "when W: other = V".
struct Rule {
  enum class Kind { kCompare, kWhen } kind = Kind::kCompare;
  std::string op;     ///< kCompare: "<", "<=", ">", ">="
  std::string other;  ///< the other parameter's name (no unit)
  std::string when;   ///< kWhen: this parameter's word that triggers the rule
  std::string must;   ///< kWhen: the word `other` must have then
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(' ');
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(' ') - b + 1);
}

bool parse_rule(const char* text, Rule& r) {
  const std::string t = trim(text);
  if (t.rfind("when ", 0) == 0) {
    const auto colon = t.find(':');
    const auto eq = t.find('=', colon == std::string::npos ? 0 : colon);
    if (colon == std::string::npos || eq == std::string::npos) return false;
    r.kind = Rule::Kind::kWhen;
    r.when = trim(t.substr(5, colon - 5));
    r.other = trim(t.substr(colon + 1, eq - colon - 1));
    r.must = trim(t.substr(eq + 1));
    return !r.when.empty() && !r.other.empty() && !r.must.empty();
  }
  for (const char* op : {"<=", ">=", "<", ">"}) {
    if (t.rfind(op, 0) == 0) {
      r.kind = Rule::Kind::kCompare;
      r.op = op;
      r.other = trim(t.substr(std::string(op).size()));
      return !r.other.empty();
    }
  }
  return false;
}

/// The YAML word of a bool or choice value, for "when" rules.
std::string value_word(const Params::Value& v) {
  if (const bool* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (const ChoiceValue* c = std::get_if<ChoiceValue>(&v)) return c->word;
  if (const std::string* s = std::get_if<std::string>(&v)) return *s;
  return "";
}

/// The numbers of a real, integer or vector value (SI), for comparison rules.
std::vector<double> value_numbers(const Params::Value& v) {
  if (const double* d = std::get_if<double>(&v)) return {*d};
  if (const std::int64_t* i = std::get_if<std::int64_t>(&v)) return {static_cast<double>(*i)};
  if (const std::vector<double>* w = std::get_if<std::vector<double>>(&v)) return *w;
  return {};
}

bool compare(double a, const std::string& op, double b) {
  if (op == "<") return a < b;
  if (op == "<=") return a <= b;
  if (op == ">") return a > b;
  return a >= b;
}

/// Where a parameter's value was written (its key's mark), or the owner's when it took its default.
struct Given {
  std::vector<const Mark*> marks;  ///< per spec index; nullptr = default
  const Mark& owner;
  const Mark& at(std::size_t i) const { return marks[i] ? *marks[i] : owner; }
};

void check_rule(const ParamSpec* specs, std::size_t count, std::size_t i, const Params& values, const Given& given,
                const std::string& type_name, Diagnostics& diag) {
  const ParamSpec& s = specs[i];
  Rule r;
  std::size_t j = count;
  if (parse_rule(s.rule, r)) {
    for (std::size_t k = 0; k < count; ++k)
      if (r.other == specs[k].name) j = k;
  }
  if (j == count) {
    diag.error(given.owner, "plugin type '" + type_name + "' declares an invalid rule for " + param_key(s) + ": '" +
                                s.rule + "'");
    return;
  }
  if (!values.has(s.name) || !values.has(specs[j].name)) return;
  const auto& a = values.values().at(s.name);
  const auto& b = values.values().at(specs[j].name);
  const std::string key_a = param_key(s), key_b = param_key(specs[j]);
  if (r.kind == Rule::Kind::kWhen) {
    if (value_word(a) != r.when || value_word(b) == r.must) return;
    diag.error(given.at(i), key_a + " = " + r.when + " needs " + key_b + " = " + r.must + " (found " + value_word(b) +
                                "); violated constraint: when " + key_a + " = " + r.when + ": " + key_b + " = " +
                                r.must);
    return;
  }
  const std::vector<double> x = value_numbers(a), y = value_numbers(b);
  if (x.empty() || y.empty() || (x.size() != y.size() && x.size() != 1 && y.size() != 1)) {
    diag.error(given.owner, "plugin type '" + type_name + "' declares rule '" + s.rule + "' on " + key_a +
                                " between values that cannot be compared");
    return;
  }
  // Compared in SI, reported in the YAML units (each value's own factor).
  double fa = 1.0, fb = 1.0;
  unit_to_si(s.unit ? s.unit : "", fa);
  unit_to_si(specs[j].unit ? specs[j].unit : "", fb);
  const std::size_t n = std::max(x.size(), y.size());
  for (std::size_t k = 0; k < n; ++k) {
    const double xa = x[x.size() == 1 ? 0 : k], yb = y[y.size() == 1 ? 0 : k];
    if (compare(xa, r.op, yb)) continue;
    const std::string ia = x.size() > 1 ? "[" + std::to_string(k) + "]" : "";
    const std::string ib = y.size() > 1 ? "[" + std::to_string(k) + "]" : "";
    diag.error(given.at(i), key_a + ia + " = " + fmt(xa / fa) + " and " + key_b + ib + " = " + fmt(yb / fb) +
                                "; violated constraint: " + key_a + " " + r.op + " " + key_b);
    return;
  }
}

}  // namespace

bool within_bounds(const ParamSpec& spec, double value) { return in_range(spec, value); }

std::string bounds_text(const ParamSpec& spec, const std::string& what) { return range_text(spec, what); }

bool unit_to_si(const std::string& unit, double& factor) {
  const auto& t = unit_table();
  auto it = t.find(unit);
  if (it == t.end()) return false;
  factor = it->second;
  return true;
}

std::string param_key(const ParamSpec& spec) {
  const std::string unit = spec.unit ? spec.unit : "";
  return unit.empty() ? std::string(spec.name) : std::string(spec.name) + "_" + unit;
}

std::string describe_param(const ParamSpec& spec) {
  std::string s = param_key(spec) + " (" + type_word(spec.type);
  if (spec.type == ParamType::kRealVector && spec.length > 0) s += " x" + std::to_string(spec.length);
  if (spec.type == ParamType::kChoice && spec.choices) s += ": " + std::string(spec.choices);
  s += ")";
  s += spec.default_value ? std::string(" default ") + (*spec.default_value ? spec.default_value : "\"\"")
                          : std::string(" required");
  if (spec.type == ParamType::kReal || spec.type == ParamType::kInt || spec.type == ParamType::kRealVector) {
    const std::string r = range_text(spec, "value");
    if (!r.empty()) s += ", " + r;
  }
  if (spec.rule && *spec.rule) s += ", " + std::string(spec.rule);
  if (spec.doc && *spec.doc) s += ": " + std::string(spec.doc);
  return s;
}

namespace {

/// The message for a key no spec declares: a unit hint when the name is known, else the closest key.
std::string unknown_key_message(const std::string& key, const std::string& type_name, const ParamSpec* specs,
                                const std::vector<std::string>& keys) {
  std::string unit_hint;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string name = specs[i].name;
    if (key.rfind(name + "_", 0) == 0 || key == name)
      unit_hint = "'" + name + "' is given in " + (specs[i].unit && *specs[i].unit ? specs[i].unit : "no unit") +
                  ": write " + keys[i];
  }
  std::string msg = "unknown parameter '" + key + "' for type '" + type_name + "'";
  if (!unit_hint.empty()) return msg + "; " + unit_hint;
  const std::string hint = closest_match(key, keys);
  if (!hint.empty()) return msg + "; did you mean '" + hint + "'?";
  return msg + " (known: " + join(keys, ", ") + ")";
}

/// Every mark of `node` in the file `file` (line and column as they are).
void name_marks(ConfigNode& node, const std::shared_ptr<const std::string>& file) {
  node.mark.file = file;
  for (ConfigNode& item : node.items) name_marks(item, file);
  for (ConfigNode::Entry& e : node.entries) {
    e.key_mark.file = file;
    name_marks(e.value, file);
  }
}

/// A declared default parsed as the YAML a user would write, its marks naming `name`: parse_config_text's tree,
/// parsed once per text for the process. The same types appear in several methods and every parameter a file
/// leaves out takes its default, so the five-method job parsed the same few hundred texts again and again (17 M
/// instructions, a tenth of its serial start-up; callgrind). A text that gives diagnostics is not kept: it is
/// parsed again, into `diag`, each time it is asked for. Any thread (a mutex guards the table).
ConfigNode parsed_default(const char* text, const std::string& name, Diagnostics& diag) {
  static std::mutex mutex;
  static std::unordered_map<std::string, ConfigNode> parsed;  // by text, marks without a file
  {
    const std::lock_guard<std::mutex> lock(mutex);
    const auto it = parsed.find(text);
    if (it != parsed.end()) {
      ConfigNode v = it->second;
      name_marks(v, std::make_shared<const std::string>(name));
      return v;
    }
  }
  Diagnostics local;
  ConfigNode v = parse_config_text(text, name, local);
  if (!local.empty()) {
    for (const Diagnostic& d : local.items()) diag.error(d.mark, d.message);
    return v;
  }
  ConfigNode kept = v;
  name_marks(kept, nullptr);
  const std::lock_guard<std::mutex> lock(mutex);
  parsed.emplace(text, std::move(kept));
  return v;
}

/// The declared default of spec i, checked like a user's value (a bad default is the plugin's bug).
void take_default(const ParamSpec& spec, const std::string& key, const Mark& owner_mark, const std::string& type_name,
                  const std::string& config_dir, Params& out, Diagnostics& diag) {
  Diagnostics local;
  ConfigNode value = parsed_default(spec.default_value, "<default of " + type_name + "." + key + ">", local);
  double factor = 1.0;
  unit_to_si(spec.unit ? spec.unit : "", factor);
  if (value.is_null() && spec.type == ParamType::kString) {
    value.kind = ConfigNode::Kind::kScalar;
    value.scalar.clear();
  }
  Params::Value v;
  if (local.empty() && convert_value(spec, value, key, config_dir, factor, v, local)) {
    out.set(spec.name, std::move(v));
  } else {
    for (const auto& d : local.items())
      diag.error(owner_mark, "plugin type '" + type_name + "' has an invalid default: " + d.message);
  }
}

}  // namespace

std::string resolved_path(const ConfigNode& value, const std::string& config_dir) {
  boost::filesystem::path p(value.scalar);
  // Relative to the file the value was written in (an included file keeps its own folder).
  std::string base = config_dir;
  if (value.mark.file && boost::filesystem::is_regular_file(*value.mark.file))
    base = boost::filesystem::path(*value.mark.file).parent_path().string();
  if (p.is_relative() && !base.empty()) p = boost::filesystem::path(base) / p;
  return p.lexically_normal().string();
}

ConfigNode with_defaults(const ConfigNode* params, const ParamSpec* specs, std::size_t spec_count,
                         const std::string& config_dir) {
  ConfigNode out;
  out.kind = ConfigNode::Kind::kMap;
  const bool have_map = params != nullptr && params->is_map();
  if (have_map) out.mark = params->mark;
  std::vector<bool> used(have_map ? params->entries.size() : 0, false);
  for (std::size_t i = 0; i < spec_count; ++i) {
    const std::string key = param_key(specs[i]);
    const ConfigNode::Entry* e = nullptr;
    for (std::size_t k = 0; have_map && k < params->entries.size() && e == nullptr; ++k)
      if (params->entries[k].key == key) {
        e = &params->entries[k];
        used[k] = true;
      }
    if (e != nullptr) {
      ConfigNode v = e->value;
      if (specs[i].type == ParamType::kPath && v.is_scalar()) v.scalar = resolved_path(v, config_dir);
      out.entries.push_back({e->key, e->key_mark, std::move(v)});
    } else if (specs[i].default_value != nullptr && *specs[i].default_value != '\0') {
      // The declaration's text, parsed as the YAML a user would write; its marks say nothing of a file.
      Diagnostics ignored;
      ConfigNode v = parsed_default(specs[i].default_value, "", ignored);
      if (!ignored.empty() || v.is_null()) {
        v = ConfigNode{};
        v.kind = ConfigNode::Kind::kScalar;
        v.scalar = specs[i].default_value;
      }
      clear_marks(v);
      out.entries.push_back({key, Mark{}, std::move(v)});
    }
  }
  for (std::size_t k = 0; k < used.size(); ++k)
    if (!used[k]) out.entries.push_back(params->entries[k]);
  return out;
}

Params check_params(const ConfigNode* params, const Mark& owner_mark, const std::string& type_name,
                    const ParamSpec* specs, std::size_t spec_count, const std::string& config_dir,
                    Diagnostics& diag) {
  Params out;
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < spec_count; ++i) keys.push_back(param_key(specs[i]));

  if (params != nullptr && !params->is_null() && !params->is_map()) {
    diag.error(params->mark, "params: expected a map of parameter keys, found " + std::string(params->kind_name()));
    params = nullptr;
  }
  const bool have_map = params != nullptr && params->is_map();
  Given given{std::vector<const Mark*>(spec_count, nullptr), have_map ? params->mark : owner_mark};
  if (have_map) {
    for (const auto& e : params->entries) {
      const auto it = std::find(keys.begin(), keys.end(), e.key);
      if (it == keys.end()) {
        diag.error(e.key_mark, unknown_key_message(e.key, type_name, specs, keys));
        continue;
      }
      const std::size_t idx = static_cast<std::size_t>(it - keys.begin());
      given.marks[idx] = &e.value.mark;
      double factor = 1.0;
      if (!unit_to_si(specs[idx].unit ? specs[idx].unit : "", factor)) {
        diag.error(e.key_mark, "plugin type '" + type_name + "' declares unknown unit '" + specs[idx].unit + "'");
        continue;
      }
      Params::Value v;
      if (convert_value(specs[idx], e.value, e.key, config_dir, factor, v, diag)) out.set(specs[idx].name, std::move(v));
    }
  }
  for (std::size_t i = 0; i < spec_count; ++i) {
    if (given.marks[i] != nullptr) continue;
    if (specs[i].default_value == nullptr) {
      diag.error(given.owner, "missing required parameter '" + keys[i] + "' of type '" + type_name + "'");
    } else if (*specs[i].default_value == '\0' &&
               (specs[i].type == ParamType::kPath || specs[i].type == ParamType::kRealVector)) {
      // optional without a value: Params::has() is false
    } else {
      take_default(specs[i], keys[i], owner_mark, type_name, config_dir, out, diag);
    }
  }
  for (std::size_t i = 0; i < spec_count; ++i)
    if (specs[i].rule != nullptr) check_rule(specs, spec_count, i, out, given, type_name, diag);
  return out;
}

}  // namespace slvnav::engine
