// Sharding against one run (issue 15 item 4): a 10-run Monte Carlo of the paper's five methods on the first 30 s
// of its flight, whole (on 1 and 2 threads) and as M shards run by W local workers (std::threads, one shard each
// at a time: what M array tasks on W cores do), each shard's statistics through shard.json's text and the merge
// (read_shards and the Monte Carlo files) included; and the merge alone for 100 runs of five methods.
// Output folders are not written (the per-method files of run 0 are the same work either way).
//   build/benchmarks/bench_shard --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/shard.hpp>
#include <slvnav/engine/streamed_file.hpp>

#include <benchmark/benchmark.h>
#include <boost/filesystem.hpp>

#include <atomic>
#include <thread>

namespace {

namespace fs = boost::filesystem;
using namespace slvnav::engine;

constexpr int kRuns = 10;

struct Setup {
  PluginRegistry registry;
  RunPlan plan;
  fs::path dir;
  Setup() {
    registry.add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
    dir = fs::temp_directory_path() / fs::unique_path("slvnav-bench-shard-%%%%%%%%");
    fs::create_directories(dir);
    write_file((dir / "short.yaml").string(),
               "include: " + std::string(SLVNAV_SOURCE_DIR) + "/config/paper/compare.yaml\nduration_s: 30\n");
    plan = build_plan((dir / "short.yaml").string(), registry);
  }
  ~Setup() { fs::remove_all(dir); }
};

Setup& setup() {
  static Setup s;
  return s;
}

void BM_MonteCarloWhole(benchmark::State& state) {
  Setup& s = setup();
  for (auto _ : state) {
    const MonteCarloResult mc = run_monte_carlo(s.plan, s.registry, {}, kRuns, static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(monte_carlo_files(s.plan, mc, {}).files.size());
  }
}
BENCHMARK(BM_MonteCarloWhole)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

// Args: shards M, workers W.
void BM_MonteCarloShardedAndMerged(benchmark::State& state) {
  Setup& s = setup();
  const int m = static_cast<int>(state.range(0)), workers = static_cast<int>(state.range(1));
  std::vector<std::string> dirs;
  for (int i = 0; i < m; ++i) {
    dirs.push_back((s.dir / ("shard_" + std::to_string(i))).string());
    fs::create_directories(dirs.back());
  }
  for (auto _ : state) {
    std::atomic<int> next{0};
    auto worker = [&]() {
      for (int i = next++; i < m; i = next++) {
        const ShardSpec shard{i, m};
        const MonteCarloResult mc = run_monte_carlo(s.plan, s.registry, {}, kRuns, 1, {}, nullptr, {}, shard);
        write_file(dirs[static_cast<std::size_t>(i)] + "/" + kShardFileName, shard_file(s.plan, "short.yaml", {}, kRuns, shard, mc));
      }
    };
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    const MergedShards merged = read_shards(dirs);
    benchmark::DoNotOptimize(monte_carlo_files(merged.methods, merged.mc).files.size());
  }
}
BENCHMARK(BM_MonteCarloShardedAndMerged)
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({2, 2})
    ->Args({10, 2})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// The merge alone: 4 shards of a 100-run Monte Carlo of five methods (statistics made up, shaped as real ones).
void BM_MergeHundredRuns(benchmark::State& state) {
  Setup& s = setup();
  std::vector<std::string> dirs;
  for (int i = 0; i < 4; ++i) {
    MonteCarloResult mc;
    for (int k = i; k < 100; k += 4) {
      mc.run_numbers.push_back(k);
      mc.seeds.push_back(monte_carlo_seed(s.plan.seed, k));
      mc.runs.emplace_back(s.plan.methods.size());
      for (std::size_t j = 0; j < s.plan.methods.size(); ++j)
        for (auto& c : mc.runs.back()[j].stats) c = {0.1 * k + 0.01 * static_cast<double>(j), 1e-3 * k, 0.3 * k};
      mc.accepted.emplace_back(s.plan.methods.size(), 2900);
      mc.formed.emplace_back(s.plan.methods.size(), 3000);
    }
    dirs.push_back((s.dir / ("merge_" + std::to_string(i))).string());
    fs::create_directories(dirs.back());
    write_file(dirs.back() + "/" + kShardFileName, shard_file(s.plan, "short.yaml", {}, 100, ShardSpec{i, 4}, mc));
  }
  for (auto _ : state) {
    const MergedShards merged = read_shards(dirs);
    benchmark::DoNotOptimize(monte_carlo_files(merged.methods, merged.mc).files.size());
  }
}
BENCHMARK(BM_MergeHundredRuns)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
