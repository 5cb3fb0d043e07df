// Calls into plugin code with the boundary rules of the engine: a failed Status or any exception becomes a
// RuntimeError that names the node and the call; the call runs inside a PluginCallScope, so that a crash, exit or
// hang in it is reported by the supervisor (supervisor.hpp) with the plugin's library, type, node and call.
#pragma once

#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/plugin_registry.hpp>
#include <slvnav/engine/runner.hpp>
#include <slvnav/engine/supervisor.hpp>
#include <slvnav/status.hpp>
#include <slvnav/plugin.hpp>

#include <string>
#include <utility>

namespace slvnav::engine {

/// `type` is the plugin whose code `f` calls (its identity names it to the supervisor).
template <typename F>
auto plugin_call(const PluginType* type, const std::string& node, const char* call, F&& f) -> decltype(f()) {
  const PluginCallScope scope(type != nullptr ? type->identity : -1, node, call);
  try {
    return f();
  } catch (const RuntimeError&) {
    throw;
  } catch (const std::exception& e) {
    throw RuntimeError(node + ": " + call + " threw: " + e.what());
  } catch (...) {
    throw RuntimeError(node + ": " + call + " threw a non-standard exception");
  }
}

inline void check_status(const std::string& node, const char* call, const Status& s) {
  if (!s.is_ok()) throw RuntimeError(node + ": " + call + ": " + s.message());
}

/// The engine's Reporter: counts and keeps the first warnings.
class EngineReporter final : public Reporter {
 public:
  explicit EngineReporter(Report& report) : report_(report) {}
  void warn(const std::string& message) override {
    ++report_.warnings_total;
    if (report_.warnings.size() < kKeep) report_.warnings.push_back(message);
  }
  void count(const std::string& what, std::int64_t n = 1) override { report_.counters[what] += n; }
  static constexpr std::size_t kKeep = 10;

 private:
  Report& report_;
};

/// True when every number in the sample is finite.
bool sample_is_finite(const Sample& s);

}  // namespace slvnav::engine
