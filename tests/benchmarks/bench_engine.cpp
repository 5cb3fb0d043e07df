// Whole-run benchmarks: the EuRoC INS replay, the paper's five-method comparison and the real flight's 14 methods
// (config/euroc/v1_01_compare.yaml), each on one thread, on the path `slvnav compare --threads 1` takes: the
// scenario spooled (run_scenario's bounded), the methods' files written as they run (RowPolicy::kWrite) and the
// output folder committed (write_outputs), into a temporary folder replaced at each iteration. The configuration's
// parsing and the plugins' loading are outside the timing.
//   build/benchmarks/bench_engine --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/output_folder.hpp>

#include <benchmark/benchmark.h>
#include <boost/filesystem.hpp>

namespace {

using namespace slvnav::engine;

void run_file(benchmark::State& state, const char* rel) {
  PluginRegistry registry;
  registry.add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
  const RunPlan plan = build_plan(std::string(SLVNAV_SOURCE_DIR) + "/" + rel, registry);
  namespace fs = boost::filesystem;
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-bench-%%%%-%%%%");
  fs::create_directories(dir);
  const std::string out = (dir / "out").string();
  for (auto _ : state) {
    StagedFolder folder(out);
    const ComparisonResult r =
        run_comparison(plan, registry, {}, 1, {}, RowOutput{RowPolicy::kWrite, folder.path().string()});
    write_outputs(folder, plan, registry, r, {}, {}, 1);
    benchmark::DoNotOptimize(r.evaluations.data());
  }
  boost::system::error_code ec;
  fs::remove_all(dir, ec);
}

void BM_EurocInsReplay(benchmark::State& state) { run_file(state, "config/euroc/v1_01_ins_only.yaml"); }
void BM_PaperFiveMethods(benchmark::State& state) { run_file(state, "config/paper/compare.yaml"); }
void BM_EurocRealFlightAllMethods(benchmark::State& state) { run_file(state, "config/euroc/v1_01_compare.yaml"); }

BENCHMARK(BM_EurocInsReplay)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_PaperFiveMethods)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_EurocRealFlightAllMethods)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
