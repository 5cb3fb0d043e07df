// Test doubles for the engine side of a source: a Reporter and an Emitter that record what they get.
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav/samples.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace slvnav::testing {

class RecordingReporter : public Reporter {
 public:
  void warn(const std::string& message) override { warnings.push_back(message); }
  void count(const std::string& what, std::int64_t n) override { counters[what] += n; }
  std::int64_t counter(const std::string& what) const {
    auto it = counters.find(what);
    return it == counters.end() ? 0 : it->second;
  }
  std::vector<std::string> warnings;
  std::map<std::string, std::int64_t> counters;
};

class RecordingEmitter : public Emitter {
 public:
  void emit(int port, Sample sample) override { samples.emplace_back(port, std::move(sample)); }
  std::vector<std::pair<int, Sample>> samples;
};

/// Runs a source through the engine's order (configure, start, generate) with the recording doubles.
template <typename Source>
Status run_source(Source& source, const Params& params, RecordingReporter& reporter, RecordingEmitter& emitter) {
  if (Status s = source.configure(params); !s) return s;
  RunContext context;
  context.node_name = "test_node";
  context.reporter = &reporter;
  if (Status s = source.start(context); !s) return s;
  Status s = source.generate(emitter);
  source.stop();
  return s;
}

inline std::string data_path(const std::string& name) { return std::string(SLVNAV_TEST_DATA_DIR) + "/" + name; }

}  // namespace slvnav::testing
