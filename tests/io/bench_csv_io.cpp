// Parsing speed of the real EuRoC imu0.csv (29,120 rows): whole read (file + parse + rotate) and parse only.
#include <slvnav_csv_io/csv_table.hpp>
#include <slvnav_csv_io/imu_csv.hpp>

#include <slvnav/testing.hpp>

#include <benchmark/benchmark.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace {

class NullReporter : public slvnav::Reporter {
 public:
  void warn(const std::string&) override {}
  void count(const std::string&, std::int64_t) override {}
};

const std::string kImuPath = std::string(SLVNAV_EUROC_DIR) + "/imu0.csv";

/// Configures `source` for the real log with the further YAML lines `yaml`; skips the benchmark when the engine
/// would refuse the parameters (the data file is missing) or configure() fails.
bool configure(slvnav::csv_io::ImuCsvSource& source, const std::string& yaml, benchmark::State& state) {
  try {
    if (source.configure(slvnav::testing::params_from_yaml(slvnav::csv_io::kImuCsvParams,
                                                           "path: " + kImuPath + "\n" + yaml))) {
      return true;
    }
    state.SkipWithError("configure failed");
  } catch (const std::invalid_argument& e) {
    state.SkipWithError(e.what());
  }
  return false;
}

void BM_ImuCsvEurocRead(benchmark::State& state) {
  slvnav::csv_io::ImuCsvSource source;
  if (!configure(source, "sensor_to_body: [0, 0, 1, 0, -1, 0, 1, 0, 0]", state)) return;
  NullReporter reporter;
  std::vector<slvnav::ImuSample> samples;
  for (auto _ : state) {
    const slvnav::Status s = source.read(reporter, samples);
    if (!s) {
      state.SkipWithError(s.message().c_str());
      return;
    }
    benchmark::DoNotOptimize(samples.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(samples.size()));
}
BENCHMARK(BM_ImuCsvEurocRead)->Unit(benchmark::kMillisecond);

void BM_ParseEurocImuInMemory(benchmark::State& state) {
  std::string text;
  if (!slvnav::csv_io::read_text_file(kImuPath, text)) {
    state.SkipWithError("cannot read imu0.csv");
    return;
  }
  slvnav::csv_io::ImuCsvSource source;
  if (!configure(source, "", state)) return;
  NullReporter reporter;
  slvnav::csv_io::NumericTable table;
  for (auto _ : state) {
    const slvnav::Status s =
        slvnav::csv_io::parse_numeric_table(text, kImuPath, source.config().layout, reporter, table);
    if (!s) {
      state.SkipWithError(s.message().c_str());
      return;
    }
    benchmark::DoNotOptimize(table.values.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(table.rows()));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_ParseEurocImuInMemory)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
