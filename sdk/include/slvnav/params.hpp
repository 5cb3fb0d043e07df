// slvnav SDK: typed plugin parameters, declared once.
//
// A plugin declares its parameters as a static array of ParamSpec (plain data, so the engine can read it from the
// manifest without creating the plugin). The engine checks every value against its spec when it reads the YAML
// file, reports each problem with file:line:col, converts the value to SI once, and hands the plugin a Params
// object in configure(). A plugin therefore re-checks nothing its ParamSpec declares (type, vector length, range,
// choice, the cross-parameter rule): it reads typed SI values and checks only what no spec can say (that a matrix
// is a rotation, that two planes are not parallel, that a file's rows make sense).
//
// KEY NAMING RULE. The YAML key of a parameter is its name followed by "_" and its unit; the code reads the name:
//   ParamSpec{"rate", ParamType::kReal, "hz", ...}  ->  YAML `rate_hz: 30`  ->  params.real("rate") == 30 (SI)
//   ParamSpec{"gyro_bias", ..., "deg_h", ...}       ->  YAML `gyro_bias_deg_h: 1` -> params.real("gyro_bias") in rad/s
// Unit-less parameters use the bare name. A key with a known name and the wrong unit gets a hint naming the
// right key. kInt values are never converted; a unit on a kInt (e.g. "px") only names the key.
//
// Units the engine converts (YAML unit -> SI): m, mm, cm, s, ms, us, ns, hz, deg, rad, deg_s, rad_s, deg_h,
// deg_sqrt_h, rad_sqrt_s, m_s, m_s2, g, mg, ug, ug_sqrt_hz, m_s_sqrt_h, px, and "" (no unit).
//
// What the engine guarantees in configure(): every declared parameter has a value (the user's or the declared
// default), except optional ones: a kPath or kRealVector with default_value "" has no value unless the user gives
// one (Params::has() is false). Every number is finite and inside its declared bounds (in the YAML unit, before
// conversion); every vector has its declared length; every choice is one of its words; every rule holds.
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

/// Bits of ParamSpec::flags.
enum ParamFlags : std::uint32_t {
  kMinExclusive = 1u << 0,  ///< value > min (without it: value >= min)
  kMaxExclusive = 1u << 1,  ///< value < max (without it: value <= max)
  /// Accepted and checked, but without effect on this type: declared so that a method can inherit the settings of
  /// a sibling type (kalman_filter takes the Sage-Husa estimator's keys); `slvnav plugins TYPE` lists it apart.
  kInertForThisType = 1u << 2,
  /// kPath only: a file or folder the plugin writes (cross_light_renderer's write_folder): resolved against the YAML
  /// file's folder like any path, but it need not exist yet. A plugin that declares it must take an empty value as
  /// "write nothing": `slvnav validate --dry-run` runs the scenario with every such parameter set to "" so that a
  /// check writes no file.
  kOutputPath = 1u << 3,
};

/// One declared parameter. All strings are static (they live in the plugin library's read-only data).
/// Tables are written as aggregates; the last two members may be left out:
///   {"rate", ParamType::kReal, "hz", "30", 0.0, 1.0e9, 0, nullptr, "exposure rate", kMinExclusive}
///   {"canny_low", ParamType::kReal, "", "50", 0.0, 255.0, 0, nullptr, "...", kMinExclusive, "<= canny_high"}
struct ParamSpec {
  const char* name;           ///< snake_case, without the unit suffix
  ParamType type;
  const char* unit;           ///< YAML unit suffix ("" for none); see the table above
  const char* default_value;  ///< YAML text in the YAML unit, or nullptr when the parameter is required
  double min;                 ///< bounds in the YAML unit, for kReal, kInt and each vector element; inclusive
  double max;                 ///< unless flags says exclusive; kNoMin / kNoMax for none
  int length;                 ///< kRealVector: required length, 0 = any
  const char* choices;        ///< kChoice: "a|b|c"; otherwise nullptr
  const char* doc;            ///< one line: what it is, in which frame
  std::uint32_t flags = 0;    ///< ParamFlags
  /// A rule tying this parameter to another one of the same entry (nullptr for none), checked by the engine after
  /// every value is known; the other parameter is named without its unit. Two forms:
  ///   "<= other", "< other", ">= other", "> other": numeric, in SI (vectors element-wise, or against a scalar);
  ///   "when W: other = V": when this parameter's YAML word is W (a choice word, true or false), `other` must
  ///                        be V.
  /// Skipped when either value is absent (an optional parameter without a value).
  const char* rule = nullptr;
};

inline constexpr double kNoMin = -1.0e308;
inline constexpr double kNoMax = 1.0e308;

/// Index of `word` in a kChoice list "a|b|c" (0-based), or -1. constexpr, so that a plugin can tie its enum to its
/// declaration at compile time:
///   static_assert(choice_index(kQdChoices, "paper") == static_cast<int>(QdMethod::kPaper));
constexpr int choice_index(const char* choices, const char* word) {
  int index = 0;
  const char* c = choices;
  while (c != nullptr && *c != '\0') {
    const char* w = word;
    const char* e = c;
    while (*e != '\0' && *e != '|' && *w != '\0' && *e == *w) {
      ++e;
      ++w;
    }
    if (*w == '\0' && (*e == '\0' || *e == '|')) return index;
    while (*c != '\0' && *c != '|') ++c;
    if (*c == '|') ++c;
    ++index;
  }
  return -1;
}

/// A kChoice value: the word as written and its index in the declared list.
struct ChoiceValue {
  std::int64_t index = -1;
  std::string word;
};

/// Parameter values after validation and unit conversion, as handed to Plugin::configure().
class Params {
 public:
  using Value = std::variant<double, std::int64_t, bool, std::string, std::vector<double>, ChoiceValue>;

  bool has(const std::string& name) const { return values_.count(name) != 0; }
  double real(const std::string& name) const { return get<double>(name); }
  std::int64_t integer(const std::string& name) const { return get<std::int64_t>(name); }
  bool boolean(const std::string& name) const { return get<bool>(name); }
  /// kString, kChoice and kPath values (paths already absolute or relative to the working directory).
  const std::string& text(const std::string& name) const {
    const auto it = values_.find(name);
    if (it != values_.end()) {
      if (const ChoiceValue* c = std::get_if<ChoiceValue>(&it->second)) return c->word;
    }
    return get<std::string>(name);
  }
  /// A kChoice value as the plugin's enum E, whose enumerators follow the declared words' order (tie them with
  /// choice_index() in a static_assert).
  template <typename E>
  E choice(const std::string& name) const {
    return static_cast<E>(get<ChoiceValue>(name).index);
  }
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
