// slvnav engine: the kinds of failure and their exit codes (docs/architecture.md "Command line"; the fourth, a
// plugin that crashed, ended the process or hung, is the supervisor's: supervisor.hpp).
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace slvnav::engine {

enum ExitCode : int { kExitOk = 0, kExitRuntime = 1, kExitConfig = 2, kExitPluginLoad = 3, kExitPluginCrash = 4 };

/// A position in a configuration file; line and column are 1-based (yaml-cpp marks are 0-based).
struct Mark {
  std::shared_ptr<const std::string> file;
  int line = 0;
  int column = 0;
  std::string str() const;  ///< "file:line:col" (or just "file" without a position)
};

/// One problem found while reading or validating a configuration.
struct Diagnostic {
  Mark mark;
  std::string message;
  std::string str() const { return mark.str() + ": error: " + message; }
};

/// Collects every problem instead of stopping at the first.
class Diagnostics {
 public:
  /// Adds a problem; the same message at the same place is kept once (a node that several methods inherit is
  /// checked once per method).
  void error(const Mark& mark, std::string message);
  bool empty() const { return items_.empty(); }
  std::size_t size() const { return items_.size(); }
  const std::vector<Diagnostic>& items() const { return items_; }
  std::string str() const;  ///< one line per problem

 private:
  std::vector<Diagnostic> items_;
};

/// Invalid configuration (exit code 2). Carries every problem found.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(Diagnostics d) : std::runtime_error(d.str()), diagnostics_(std::move(d)) {}
  const Diagnostics& diagnostics() const { return diagnostics_; }

 private:
  Diagnostics diagnostics_;
};

/// A plugin library that cannot be loaded or trusted (exit code 3).
class PluginLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A failure while running: bad data, a plugin error, an unwritable output folder (exit code 1).
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Levenshtein-closest candidate within a small distance, or "" (for "did you mean" hints).
std::string closest_match(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace slvnav::engine
