// Whole-run benchmarks: the EuRoC INS replay, the paper's five-method comparison and the real flight's 14 methods
// (config/euroc/v1_01_compare.yaml), each on one thread,
// including the scenario (file parsing or simulation) and the evaluation; output writing excluded.
//   build/benchmarks/bench_engine --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/graph.hpp>

#include <benchmark/benchmark.h>

namespace {

using namespace slvnav::engine;

void run_file(benchmark::State& state, const char* rel) {
  PluginRegistry registry;
  registry.add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
  const RunPlan plan = build_plan(std::string(SLVNAV_SOURCE_DIR) + "/" + rel, registry);
  for (auto _ : state) {
    ComparisonResult r = run_comparison(plan, registry, {}, 1);
    benchmark::DoNotOptimize(r.evaluations.data());
  }
}

void BM_EurocInsReplay(benchmark::State& state) { run_file(state, "config/euroc/v1_01_ins_only.yaml"); }
void BM_PaperFiveMethods(benchmark::State& state) { run_file(state, "config/paper/compare.yaml"); }
void BM_EurocRealFlightAllMethods(benchmark::State& state) { run_file(state, "config/euroc/v1_01_compare.yaml"); }

BENCHMARK(BM_EurocInsReplay)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_PaperFiveMethods)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_EurocRealFlightAllMethods)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
