#include <slvnav/engine/params_check.hpp>

#include <slvnav/earth_model.hpp>
#include <slvnav/nav_math.hpp>

#include <boost/filesystem.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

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

std::string range_text(const ParamSpec& s, const std::string& what) {
  const bool lo = s.min > kNoMin, hi = s.max < kNoMax;
  if (lo && hi) return fmt(s.min) + " <= " + what + " <= " + fmt(s.max);
  if (lo) return what + " >= " + fmt(s.min);
  if (hi) return what + " <= " + fmt(s.max);
  return "";
}

/// Checks and converts one value node. Returns false (with a diagnostic) when it is invalid.
bool convert_value(const ParamSpec& spec, const ConfigNode& node, const std::string& key,
                   const std::string& config_dir, double si_factor, Params::Value& out, Diagnostics& diag) {
  auto scalar_expected = [&]() {
    diag.error(node.mark, key + ": expected a " + std::string(type_word(spec.type)) + ", found " + node.kind_name());
    return false;
  };
  auto check_range = [&](double v, const std::string& what) {
    if ((spec.min > kNoMin && v < spec.min) || (spec.max < kNoMax && v > spec.max)) {
      diag.error(node.mark, what + " = " + fmt(v) + "; violated constraint: " + range_text(spec, what));
      return false;
    }
    return true;
  };
  switch (spec.type) {
    case ParamType::kReal: {
      double v;
      if (!node.is_scalar()) return scalar_expected();
      if (!parse_double(node.scalar, v)) {
        diag.error(node.mark, key + ": expected a number, found '" + node.scalar + "'");
        return false;
      }
      if (!check_range(v, key)) return false;
      out = v * si_factor;
      return true;
    }
    case ParamType::kInt: {
      std::int64_t v;
      if (!node.is_scalar()) return scalar_expected();
      if (!parse_int(node.scalar, v)) {
        diag.error(node.mark, key + ": expected an integer, found '" + node.scalar + "'");
        return false;
      }
      if (!check_range(static_cast<double>(v), key)) return false;
      out = v;
      return true;
    }
    case ParamType::kBool: {
      if (!node.is_scalar()) return scalar_expected();
      if (node.scalar == "true" || node.scalar == "True" || node.scalar == "yes") {
        out = true;
      } else if (node.scalar == "false" || node.scalar == "False" || node.scalar == "no") {
        out = false;
      } else {
        diag.error(node.mark, key + ": expected true or false, found '" + node.scalar + "'");
        return false;
      }
      return true;
    }
    case ParamType::kString:
      if (!node.is_scalar()) return scalar_expected();
      out = node.scalar;
      return true;
    case ParamType::kChoice: {
      if (!node.is_scalar()) return scalar_expected();
      const auto choices = split_choices(spec.choices);
      for (const auto& c : choices) {
        if (c == node.scalar) {
          out = node.scalar;
          return true;
        }
      }
      std::string hint = closest_match(node.scalar, choices);
      diag.error(node.mark, key + ": '" + node.scalar + "' is not one of " + join(choices, ", ") +
                                (hint.empty() ? "" : "; did you mean '" + hint + "'?"));
      return false;
    }
    case ParamType::kPath: {
      if (!node.is_scalar() || node.scalar.empty()) return scalar_expected();
      boost::filesystem::path p(node.scalar);
      // Relative to the file the value was written in (an included file keeps its own folder).
      std::string base = config_dir;
      if (node.mark.file && boost::filesystem::is_regular_file(*node.mark.file))
        base = boost::filesystem::path(*node.mark.file).parent_path().string();
      if (p.is_relative() && !base.empty()) p = boost::filesystem::path(base) / p;
      p = p.lexically_normal();
      if (!boost::filesystem::exists(p)) {
        diag.error(node.mark, key + ": file '" + p.string() + "' does not exist");
        return false;
      }
      out = p.string();
      return true;
    }
    case ParamType::kRealVector: {
      std::vector<double> values;
      if (node.is_scalar()) {
        diag.error(node.mark, key + ": expected a list of numbers like [1, 2, 3], found '" + node.scalar + "'");
        return false;
      }
      if (!node.is_sequence()) return scalar_expected();
      bool ok = true;
      for (std::size_t i = 0; i < node.items.size(); ++i) {
        const ConfigNode& item = node.items[i];
        double v;
        const std::string what = key + "[" + std::to_string(i) + "]";
        if (!item.is_scalar() || !parse_double(item.scalar, v)) {
          diag.error(item.mark, what + ": expected a number");
          ok = false;
          continue;
        }
        if ((spec.min > kNoMin && v < spec.min) || (spec.max < kNoMax && v > spec.max)) {
          diag.error(item.mark, what + " = " + fmt(v) + "; violated constraint: " + range_text(spec, what));
          ok = false;
          continue;
        }
        values.push_back(v * si_factor);
      }
      if (spec.length > 0 && static_cast<int>(node.items.size()) != spec.length) {
        diag.error(node.mark, key + ": expected " + std::to_string(spec.length) + " numbers, found " +
                                  std::to_string(node.items.size()));
        ok = false;
      } else if (node.items.empty()) {
        diag.error(node.mark, key + ": expected at least one number");
        ok = false;
      }
      if (!ok) return false;
      out = std::move(values);
      return true;
    }
  }
  return false;
}

}  // namespace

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
  if (spec.doc && *spec.doc) s += ": " + std::string(spec.doc);
  return s;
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
  std::vector<bool> given(spec_count, false);
  if (params != nullptr && params->is_map()) {
    for (const auto& e : params->entries) {
      std::size_t idx = spec_count;
      for (std::size_t i = 0; i < spec_count; ++i)
        if (keys[i] == e.key) idx = i;
      if (idx == spec_count) {
        // A known name with another unit suffix gets a precise hint.
        std::string unit_hint;
        for (std::size_t i = 0; i < spec_count; ++i) {
          const std::string name = specs[i].name;
          if (e.key.rfind(name + "_", 0) == 0 || e.key == name)
            unit_hint = "'" + name + "' is given in " + (specs[i].unit && *specs[i].unit ? specs[i].unit : "no unit") +
                        ": write " + keys[i];
        }
        std::string msg = "unknown parameter '" + e.key + "' for type '" + type_name + "'";
        if (!unit_hint.empty()) {
          msg += "; " + unit_hint;
        } else {
          const std::string hint = closest_match(e.key, keys);
          if (!hint.empty()) msg += "; did you mean '" + hint + "'?";
          else msg += " (known: " + join(keys, ", ") + ")";
        }
        diag.error(e.key_mark, msg);
        continue;
      }
      given[idx] = true;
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
    if (given[i]) continue;
    if (specs[i].default_value == nullptr) {
      diag.error(params && params->is_map() ? params->mark : owner_mark,
                 "missing required parameter '" + keys[i] + "' of type '" + type_name + "'");
      continue;
    }
    if (*specs[i].default_value == '\0' &&
        (specs[i].type == ParamType::kPath || specs[i].type == ParamType::kRealVector)) {
      continue;  // optional without a value: Params::has() is false
    }
    Diagnostics local;
    const ConfigNode def = parse_config_text(specs[i].default_value, "<default of " + type_name + "." + keys[i] + ">", local);
    double factor = 1.0;
    unit_to_si(specs[i].unit ? specs[i].unit : "", factor);
    Params::Value v;
    ConfigNode value = def;
    if (value.is_null() && specs[i].type == ParamType::kString) {
      value.kind = ConfigNode::Kind::kScalar;
      value.scalar.clear();
    }
    if (local.empty() && convert_value(specs[i], value, keys[i], config_dir, factor, v, local)) {
      out.set(specs[i].name, std::move(v));
    } else {
      for (const auto& d : local.items())
        diag.error(owner_mark, "plugin type '" + type_name + "' has an invalid default: " + d.message);
    }
  }
  return out;
}

}  // namespace slvnav::engine
