// Test doubles for the cross_light tests: a Params filled from a ParamSpec list's defaults (converted to SI the way
// the engine does for the units these nodes use), a recording Reporter and a recording Emitter.
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav/samples.hpp>

#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace slvnav::cross_light::test {

inline double unit_factor(const std::string& unit) {
  if (unit == "deg") return kDegToRad;
  if (unit == "" || unit == "m" || unit == "s" || unit == "px" || unit == "hz" || unit == "m_s2") return 1.0;
  throw std::logic_error("test_support: unit '" + unit + "' not handled");
}

inline std::vector<double> parse_list(const std::string& text) {
  std::vector<double> v;
  std::string s = text;
  for (char& c : s) {
    if (c == '[' || c == ']' || c == ',') c = ' ';
  }
  std::istringstream in(s);
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

/// Params holding every declared default, in SI.
template <std::size_t N>
Params defaults(const ParamSpec (&specs)[N]) {
  Params p;
  for (const ParamSpec& s : specs) {
    if (s.default_value == nullptr) continue;
    const std::string text = s.default_value;
    const double k = unit_factor(s.unit);
    switch (s.type) {
      case ParamType::kReal: p.set(s.name, std::strtod(text.c_str(), nullptr) * k); break;
      case ParamType::kInt: p.set(s.name, static_cast<std::int64_t>(std::strtoll(text.c_str(), nullptr, 10))); break;
      case ParamType::kBool: p.set(s.name, text == "true"); break;
      case ParamType::kString:
      case ParamType::kChoice:
      case ParamType::kPath: p.set(s.name, text); break;
      case ParamType::kRealVector: {
        std::vector<double> v = parse_list(text);
        if (s.length != 0 && static_cast<int>(v.size()) != s.length) {
          throw std::logic_error(std::string("default of ") + s.name + " has the wrong length");
        }
        for (double& x : v) x *= k;
        p.set(s.name, v);
        break;
      }
    }
  }
  return p;
}

class RecordingReporter : public Reporter {
 public:
  void warn(const std::string& message) override { warnings.push_back(message); }
  void count(const std::string& what, std::int64_t n) override { counts[what] += n; }
  std::int64_t get(const std::string& what) const {
    auto it = counts.find(what);
    return it == counts.end() ? 0 : it->second;
  }
  std::vector<std::string> warnings;
  std::map<std::string, std::int64_t> counts;
};

class RecordingEmitter : public Emitter {
 public:
  void emit(int port, Sample sample) override {
    ports.push_back(port);
    samples.push_back(std::move(sample));
  }
  template <typename T>
  std::vector<T> all() const {
    std::vector<T> out;
    for (const Sample& s : samples) {
      if (const T* v = std::get_if<T>(&s)) out.push_back(*v);
    }
    return out;
  }
  std::vector<int> ports;
  std::vector<Sample> samples;
};

/// Appends the raw bytes of a value (for same-seed-same-bytes checks).
template <typename T>
void append_bytes(std::vector<unsigned char>& out, const T& v) {
  const auto* p = reinterpret_cast<const unsigned char*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

}  // namespace slvnav::cross_light::test
