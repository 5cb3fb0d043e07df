// slvnav SDK: typed plugin parameters.
//
// A plugin declares its parameters as a static array of ParamSpec (plain data, so the engine can read it from the
// manifest without creating the plugin). The YAML key of a parameter is its name followed by its unit, e.g.
// name "gyro_bias", unit "deg_h" -> key `gyro_bias_deg_h`; unit-less parameters use the bare name. The engine
// validates every value against the spec (type, vector length, range in the YAML unit), converts it to SI once,
// and hands the plugin a Params object in configure(). Plugins read by name and always get SI values.
// Every declared parameter has a value in Params (the user's or the declared default), except optional ones:
// a kPath or kRealVector with default_value "" has no value unless the user gives one (Params::has() is false).
// kInt values are never converted; a unit on a kInt (e.g. "px") only names the key.
//
// Units the engine converts (YAML unit -> SI): m, mm, cm, s, ms, us, ns, hz, deg, rad, deg_s, rad_s, deg_h,
// deg_sqrt_h, rad_sqrt_s, m_s, m_s2, g, mg, ug, ug_sqrt_hz, m_s_sqrt_h, px, and "" (no unit).
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace slvnav {

enum class ParamType : int {
  kReal = 0,    ///< double
  kInt,         ///< int64
  kBool,        ///< bool
  kString,      ///< free text
  kChoice,      ///< one of the '|'-separated words in ParamSpec::choices
  kPath,        ///< a file path; relative paths are resolved against the YAML file's folder
  kRealVector,  ///< list of doubles; ParamSpec::length fixes its length (0 = any length >= 1)
};

/// One declared parameter. All strings are static (they live in the plugin library's read-only data).
struct ParamSpec {
  const char* name;           ///< snake_case, without the unit suffix
  ParamType type;
  const char* unit;           ///< YAML unit suffix ("" for none); see the table above
  const char* default_value;  ///< YAML text in the YAML unit, or nullptr when the parameter is required
  double min;                 ///< inclusive range in the YAML unit, checked for kReal, kInt and each vector element
  double max;
  int length;                 ///< kRealVector: required length, 0 = any
  const char* choices;        ///< kChoice: "a|b|c"; otherwise nullptr
  const char* doc;            ///< one line: what it is, in which frame
};

inline constexpr double kNoMin = -1.0e308;
inline constexpr double kNoMax = 1.0e308;

/// Parameter values after validation and unit conversion, as handed to Plugin::configure().
class Params {
 public:
  using Value = std::variant<double, std::int64_t, bool, std::string, std::vector<double>>;

  bool has(const std::string& name) const { return values_.count(name) != 0; }
  double real(const std::string& name) const { return get<double>(name); }
  std::int64_t integer(const std::string& name) const { return get<std::int64_t>(name); }
  bool boolean(const std::string& name) const { return get<bool>(name); }
  /// kString, kChoice and kPath values (paths already absolute or relative to the working directory).
  const std::string& text(const std::string& name) const { return get<std::string>(name); }
  const std::vector<double>& reals(const std::string& name) const { return get<std::vector<double>>(name); }

  void set(const std::string& name, Value v) { values_[name] = std::move(v); }
  const std::map<std::string, Value>& values() const { return values_; }

 private:
  template <typename T>
  const T& get(const std::string& name) const {
    auto it = values_.find(name);
    if (it == values_.end()) throw std::logic_error("parameter '" + name + "' was not declared or has no value");
    const T* v = std::get_if<T>(&it->second);
    if (v == nullptr) throw std::logic_error("parameter '" + name + "' read with the wrong type");
    return *v;
  }
  std::map<std::string, Value> values_;
};

}  // namespace slvnav
