// Monte Carlo shards and their merge (issue 15; README "Sharding and Slurm").
//
// `slvnav compare FILE --seeds N --shard i/M` runs the Monte Carlo runs k with k mod M = i (seeds as without
// --shard: monte_carlo_seed(file seed, k)) and writes its output folder with shard.json (shard_file()): which runs,
// their seeds and, per run and method, the statistics the Monte Carlo files are made of, every double in a form
// that reads back to the same bits. Shard 0 holds run 0, the plain comparison of the file, so its folder also
// holds run 0's outputs, as `compare --seeds N` writes them. `slvnav merge DIR...` (merge_shards()) checks that the
// shards belong together (same configuration hash, seed, N, M and methods; every shard once) and writes the folder
// that `compare --seeds N` writes: shard 0's run-0 files and montecarlo.txt/.json/_runs.csv from all runs, byte for
// byte the same (tests/engine/test_shard.cpp). Called by main.cpp; the Slurm submission (slurm.hpp) runs the same
// two commands as an array job and a dependent job.
#pragma once

#include <slvnav/engine/comparison.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace slvnav::engine {

inline constexpr const char* kShardFileName = "shard.json";

/// "i/M" with 0 <= i < M <= 100000 (whole numbers, nothing else); nullopt otherwise.
std::optional<ShardSpec> parse_shard(const std::string& text);

/// The text of shard.json for `mc`, the runs of `shard` of an `n_runs` Monte Carlo of `plan` (`chosen` methods;
/// `config_file` as the user named it, informative).
std::string shard_file(const RunPlan& plan, const std::string& config_file, const std::vector<int>& chosen,
                       int n_runs, ShardSpec shard, const MonteCarloResult& mc);

/// What merge_shards() read: the whole Monte Carlo, in run order.
struct MergedShards {
  std::string config_file;  ///< as shard 0 names it
  std::vector<std::string> methods;
  int runs = 0, shards = 0;
  MonteCarloResult mc;
  std::string first_dir;  ///< the folder of shard 0 (run 0's outputs)
};

/// Reads and checks the shard folders; throws RuntimeError naming the folder, file and key of any problem
/// (missing or unreadable shard.json, shards of another configuration, a shard missing or given twice, a run
/// missing, a value of the wrong type).
MergedShards read_shards(const std::vector<std::string>& dirs);

/// Writes the merged output folder `out` (atomically, as compare's): every file of shard 0's folder but
/// shard.json, and the Monte Carlo files of all runs. `before_commit` (optional) runs on the staged folder (the
/// figures). Returns the Monte Carlo table (format_monte_carlo_table).
std::string merge_shards(const MergedShards& shards, const std::string& out,
                         const std::function<void(const std::string&)>& before_commit = {});

}  // namespace slvnav::engine
