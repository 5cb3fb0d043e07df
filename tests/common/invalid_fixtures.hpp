// Invalid configuration fixtures that state their outcome: each file carries "# expect: TEXT" lines (every TEXT
// must appear in the diagnostics) and optionally "# problems: N" (exactly N diagnostics). Used by the graph, tune
// and paper-config tests on their data/ folders.
#pragma once

#include <slvnav/engine/errors.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

namespace slvnav::engine::testing {

struct FixtureExpectation {
  std::vector<std::string> expects;
  int problems = -1;  ///< -1: any number
};

inline FixtureExpectation read_fixture_expectation(const std::string& path) {
  FixtureExpectation out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("# expect: ", 0) == 0) out.expects.push_back(line.substr(10));
    if (line.rfind("# problems: ", 0) == 0) out.problems = std::stoi(line.substr(12));
  }
  EXPECT_FALSE(out.expects.empty()) << path << " states no expected message";
  return out;
}

/// Runs `check` (building and checking the fixture's plan), which must throw ConfigError with the fixture's
/// expected messages.
template <typename Check>
void expect_fixture_refused(const std::string& path, const FixtureExpectation& want, Check check) {
  try {
    check();
    ADD_FAILURE() << path << ": accepted, but it is invalid";
  } catch (const ConfigError& e) {
    const std::string text = e.diagnostics().str();
    for (const std::string& x : want.expects)
      EXPECT_NE(text.find(x), std::string::npos) << path << "\nexpected: " << x << "\ngot:\n" << text;
    if (want.problems >= 0) {
      EXPECT_EQ(static_cast<int>(e.diagnostics().size()), want.problems) << path << "\n" << text;
    }
  }
}

}  // namespace slvnav::engine::testing
