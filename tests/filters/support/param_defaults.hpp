// Test support: builds the Params the engine would hand to configure() from a plugin's ParamSpec defaults,
// converting the few YAML units these plugins use to SI (deg -> rad, mm -> m), so tests exercise the declared
// defaults rather than copies of them.
#pragma once

#include <slvnav/nav_math.hpp>
#include <slvnav/params.hpp>

#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace slvnav::test {

inline double unit_to_si(const std::string& unit) {
  if (unit.empty()) return 1.0;
  if (unit == "deg") return kDegToRad;
  if (unit == "mm") return 1e-3;
  if (unit == "m") return 1.0;
  throw std::invalid_argument("param_defaults: unit '" + unit + "' not handled by the test helper");
}

template <std::size_t N>
Params params_from_defaults(const ParamSpec (&specs)[N]) {
  Params p;
  for (const ParamSpec& s : specs) {
    if (s.default_value == nullptr) continue;
    const std::string text = s.default_value;
    const double k = unit_to_si(s.unit);
    switch (s.type) {
      case ParamType::kReal: p.set(s.name, std::stod(text) * k); break;
      case ParamType::kInt: p.set(s.name, static_cast<std::int64_t>(std::stoll(text))); break;
      case ParamType::kBool: p.set(s.name, text == "true"); break;
      case ParamType::kString:
      case ParamType::kChoice:
      case ParamType::kPath: p.set(s.name, text); break;
      case ParamType::kRealVector: {
        std::string body = text;
        for (char& c : body) {
          if (c == '[' || c == ']' || c == ',') c = ' ';
        }
        std::istringstream in(body);
        std::vector<double> v;
        double x = 0.0;
        while (in >> x) v.push_back(x * k);
        if (s.length != 0 && static_cast<int>(v.size()) != s.length) {
          throw std::invalid_argument(std::string("default of ") + s.name + " has the wrong length");
        }
        p.set(s.name, v);
        break;
      }
    }
  }
  return p;
}

}  // namespace slvnav::test
