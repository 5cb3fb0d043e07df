// Test support for tests/sim: the YAML text of a node's parameter overrides. The Params themselves (defaults,
// units converted to SI, choices typed) and the recording Emitter and Reporter come from the SDK test kit
// (slvnav/testing.hpp), as the engine would hand them.
#pragma once

#include <slvnav/testing.hpp>

#include <map>
#include <string>

namespace slvnav::sim_test {

/// One `key: value` line per override (YAML key with its unit -> YAML text), for testing::params_from_yaml.
inline std::string yaml_text(const std::map<std::string, std::string>& overrides) {
  std::string text;
  for (const auto& [key, value] : overrides) text += key + ": " + value + "\n";
  return text;
}

}  // namespace slvnav::sim_test
