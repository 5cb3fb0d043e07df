// Test support for tests/sim: builds a Params object from a plugin's ParamSpec defaults plus YAML overrides,
// converted to SI the way params.hpp says the engine does (the engine is not usable yet), and collects emitted
// samples.
#pragma once

#include <slvnav/plugin.hpp>

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace slvnav::sim_test {

inline double si_factor(const std::string& unit) {
  constexpr double kG = 9.80665;
  static const std::map<std::string, double> factors = {
      {"", 1.0},        {"m", 1.0},           {"mm", 1e-3},           {"cm", 1e-2},
      {"s", 1.0},       {"ms", 1e-3},         {"us", 1e-6},           {"ns", 1e-9},
      {"hz", 1.0},      {"deg", kDegToRad},   {"rad", 1.0},           {"deg_s", kDegToRad},
      {"rad_s", 1.0},   {"deg_h", kDegToRad / 3600.0},                {"deg_sqrt_h", kDegToRad / 60.0},
      {"rad_sqrt_s", 1.0}, {"m_s", 1.0},      {"m_s2", 1.0},          {"g", kG},
      {"mg", 1e-3 * kG}, {"ug", 1e-6 * kG},   {"ug_sqrt_hz", 1e-6 * kG}, {"m_s_sqrt_h", 1.0 / 60.0},
      {"px", 1.0}};
  auto it = factors.find(unit);
  if (it == factors.end()) throw std::logic_error("unit '" + unit + "' is not one params.hpp lists");
  return it->second;
}

inline std::string yaml_key(const ParamSpec& p) {
  return p.unit[0] == '\0' ? std::string(p.name) : std::string(p.name) + "_" + p.unit;
}

/// Defaults of `spec`, with `overrides` (YAML key -> YAML text) applied; throws on an unknown key.
template <std::size_t N>
Params make_params(const ParamSpec (&spec)[N], const std::map<std::string, std::string>& overrides = {}) {
  for (const auto& kv : overrides) {
    bool known = false;
    for (const ParamSpec& p : spec) known = known || yaml_key(p) == kv.first;
    if (!known) throw std::logic_error("override of unknown key '" + kv.first + "'");
  }
  Params params;
  for (const ParamSpec& p : spec) {
    const std::string key = yaml_key(p);
    auto it = overrides.find(key);
    const std::string text = it != overrides.end() ? it->second : std::string(p.default_value);
    const YAML::Node node = YAML::Load(text);
    const double f = si_factor(p.unit);
    switch (p.type) {
      case ParamType::kReal: params.set(p.name, node.as<double>() * f); break;
      case ParamType::kInt: params.set(p.name, node.as<std::int64_t>()); break;
      case ParamType::kBool: params.set(p.name, node.as<bool>()); break;
      case ParamType::kString:
      case ParamType::kChoice:
      case ParamType::kPath: params.set(p.name, node.as<std::string>()); break;
      case ParamType::kRealVector: {
        std::vector<double> v;
        for (const auto& e : node) v.push_back(e.as<double>() * f);
        params.set(p.name, v);
        break;
      }
    }
  }
  return params;
}

/// Keeps every emitted sample of every port.
class CollectingEmitter final : public Emitter {
 public:
  void emit(int port, Sample sample) override {
    ports.push_back(port);
    samples.push_back(std::move(sample));
  }
  template <typename T>
  std::vector<T> all() const {
    std::vector<T> out;
    out.reserve(samples.size());
    for (const Sample& s : samples) out.push_back(std::get<T>(s));
    return out;
  }
  std::vector<int> ports;
  std::vector<Sample> samples;
};

class RecordingReporter final : public Reporter {
 public:
  void warn(const std::string& message) override { warnings.push_back(message); }
  void count(const std::string& what, std::int64_t n) override { counts[what] += n; }
  std::vector<std::string> warnings;
  std::map<std::string, std::int64_t> counts;
};

}  // namespace slvnav::sim_test
