// slvnav SDK test kit: drive one plugin from a unit test the way the engine drives it.
//
// Link the CMake target slvnav::testing (installed with the SDK; it carries the engine's own parameter checker and
// YAML reader, so a test sees exactly the values and messages a user would). Nothing here is used by the engine or
// by plugins at run time.
//
//   #include <slvnav/testing.hpp>
//   const slvnav::Params p = slvnav::testing::params_from_yaml(kMySourceParams, "rate_hz: 50\nnoise_m: 0.1");
//   MySource src;
//   slvnav::testing::SourceRun run = slvnav::testing::run_source(src, p, {});
//   ASSERT_TRUE(run.status) << run.status.message();
//   EXPECT_EQ(run.out.of<slvnav::HeightSample>(0).size(), 500u);
#pragma once

#include <slvnav/params.hpp>
#include <slvnav/plugin.hpp>
#include <slvnav/samples.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace slvnav {

/// Outcomes print as their names in test failure messages (EXPECT_EQ(model.linearize(...), Outcome::kOk)).
inline std::ostream& operator<<(std::ostream& os, Outcome o) {
  return os << (o == Outcome::kOk ? "ok" : outcome_name(o));
}

}  // namespace slvnav

namespace slvnav::testing {

/// The Params the engine hands configure() for a node whose `params:` map is the YAML text `yaml` (keys with their
/// unit suffixes; "" = all defaults), checked against `specs` as the engine checks a file: bounds, lengths,
/// choices, rules, unit conversion to SI, defaults. Throws std::invalid_argument carrying the engine's messages
/// (`<test params>:line:col: error: ...`) when the text breaks the declaration.
Params params_from_yaml(const ParamSpec* specs, std::size_t count, const std::string& yaml = "");

template <std::size_t N>
Params params_from_yaml(const ParamSpec (&specs)[N], const std::string& yaml = "") {
  return params_from_yaml(specs, N, yaml);
}

/// The engine's messages for `yaml` checked against `specs`, one per line; empty when the text is valid. For tests
/// of a declaration ("rate_hz: 0 is refused, and the message names the key").
std::string param_errors(const ParamSpec* specs, std::size_t count, const std::string& yaml);

template <std::size_t N>
std::string param_errors(const ParamSpec (&specs)[N], const std::string& yaml) {
  return param_errors(specs, N, yaml);
}

/// A Reporter that keeps every warning and sums every counter.
class RecordingReporter : public Reporter {
 public:
  void warn(const std::string& message) override { warnings.push_back(message); }
  void count(const std::string& what, std::int64_t n = 1) override { counters[what] += n; }
  /// The counter's sum, 0 when it was never counted.
  std::int64_t counter(const std::string& what) const {
    const auto it = counters.find(what);
    return it == counters.end() ? 0 : it->second;
  }
  std::vector<std::string> warnings;
  std::map<std::string, std::int64_t> counters;
};

/// An Emitter that keeps every sample with its output port, in emission order.
class RecordingEmitter : public Emitter {
 public:
  void emit(int port, Sample sample) override { samples.emplace_back(port, std::move(sample)); }
  /// The samples of type T emitted on `port` (any port when port < 0), in order.
  template <typename T>
  std::vector<T> of(int port = -1) const {
    std::vector<T> out;
    for (const auto& [p, s] : samples) {
      if (port >= 0 && p != port) continue;
      if (const T* v = std::get_if<T>(&s)) out.push_back(*v);
    }
    return out;
  }
  std::vector<std::pair<int, Sample>> samples;
};

/// What run_source() saw.
struct SourceRun {
  Status status;               ///< the first failing call's Status, or ok
  RecordingEmitter out;
  RecordingReporter reporter;
};

/// Runs a source in the engine's order: configure(params) -> start(context) -> generate -> consume(port, sample)
/// for each input in the given order -> finish -> stop, stopping at the first error. `context.reporter` is set to
/// the run's RecordingReporter; node_name defaults to "test_node".
SourceRun run_source(MeasurementSource& source, const Params& params,
                     const std::vector<std::pair<int, Sample>>& inputs, RunContext context = {});

/// One measurement epoch as a model saw it.
struct ModelEpoch {
  Outcome outcome = Outcome::kNotFormed;  ///< what linearize() returned (kOk: `measurement` holds it)
  Linearization measurement;
};

/// Runs a measurement model on samples with given nominal states (the filter is left out): configure -> start ->
/// for each (sample, state): prior_covariance(P) when `prior` is given, linearize, on_corrected(sample, state,
/// not accepted) -> stop. Returns one ModelEpoch per sample; `status` gets the first configure/start failure.
std::vector<ModelEpoch> run_model(MeasurementModel& model, const Params& params,
                                  const std::vector<std::pair<Sample, NavState>>& epochs, Status& status,
                                  const ErrorMatrix* prior = nullptr, RunContext context = {});

}  // namespace slvnav::testing
