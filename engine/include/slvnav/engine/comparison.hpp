// slvnav engine: running several methods on one scenario, and writing what they did.
//
// Output folder (written into a temporary sibling and renamed into place only when complete, so a failed run
// never leaves a half-written folder and never destroys the previous result):
//   summary.json               configuration hash, seed, plugin versions, metrics (per-axis errors; ATE and RPE
//                              under trajectory_metrics), counters, filter health
//   table.txt                  the printed tables (RMSE in the shape of the paper's Table 1, mean, max |error|;
//                              ATE per alignment and RPE per length, trajectory_metrics.hpp)
//   <method>/trajectory.csv    t, attitude (deg), position (m), velocity (m/s), quaternion q_bw (w, x, y, z)
//   <method>/trajectory.tum    TUM format (t x y z qx qy qz qw), readable by evo and rpg_trajectory_evaluation
//   <method>/errors.csv        error time series against the reference, with NEES where there is a covariance
//   <method>/updates.csv       every aiding epoch: formed, accepted, reason, NIS, innovation and its sigma, U
//   reference.csv, .tum        the reference, as the trajectory files
// `slvnav compare` makes the temporary folder first and each method's thread writes <method>/ into it as the method
// runs (RowPolicy::kWrite), so that no per-sample row is held until the end; write_outputs() adds the rest.
#pragma once

#include <slvnav/engine/evaluation.hpp>
#include <slvnav/engine/output_folder.hpp>
#include <slvnav/engine/runner.hpp>

#include <cstdint>
#include <functional>
#include <utility>
#include <string>
#include <vector>

namespace slvnav::engine {

/// What run_comparison does with each method's per-sample rows (trajectory points, aiding epochs, error samples).
enum class RowPolicy {
  kKeep,   ///< kept in MethodResult::trajectory, ::updates and Evaluation::series (tests; write_outputs(dir, ...))
  kWrite,  ///< written into RowOutput::folder/<method>/ by the method's thread as they come, and not kept
  kDrop,   ///< scored and dropped (Monte Carlo runs beyond run 0: only their statistics are kept)
};
struct RowOutput {
  RowPolicy policy = RowPolicy::kKeep;
  std::string folder;  ///< kWrite: the staged output folder (StagedFolder::path())
};

struct ComparisonResult {
  RowPolicy rows = RowPolicy::kKeep;  ///< what became of the rows (RowOutput::policy)
  ScenarioData scenario;
  std::vector<MethodResult> methods;
  std::vector<Evaluation> evaluations;
  double seconds_scenario = 0.0;
  double seconds_methods = 0.0;
};

/// What run_comparison and run_monte_carlo report to a progress display, from the calling thread, every 20-50 ms.
struct Progress {
  const char* phase = "";  ///< "scenario", "methods" or "Monte Carlo runs"
  std::size_t done = 0;    ///< items of the phase finished
  std::size_t total = 0;   ///< items of the phase
  double fraction = 0.0;   ///< of the phase's work, 0..1 (the items' own progress included)
};
using ProgressCallback = std::function<void(const Progress&)>;

/// The program's progress line for `p`, `phase_elapsed_s` seconds into its phase: a bar, the percentage, the
/// phase with its count, and the time left (from the phase's rate so far) once it can be estimated (1 s in, 1 %
/// done), e.g. "[########                                ]  20%  methods 1/5  about 0:12 left".
std::string format_progress(const Progress& p, double phase_elapsed_s);

/// Runs the scenario once, then the chosen methods (indices into plan.methods; empty = all) on `threads` threads,
/// each method scored against the reference by the thread that ran it. Results are in method order whatever the
/// thread count, so the outputs are byte-identical.
/// `on_progress` (optional) is called from the calling thread: once at the scenario's start, then with the
/// methods done. `rows` says what becomes of the per-sample rows; the numbers are the same whatever it says.
ComparisonResult run_comparison(const RunPlan& plan, const PluginRegistry& registry, const std::vector<int>& methods,
                                int threads, const ProgressCallback& on_progress = {}, const RowOutput& rows = {});

/// The paper's Table 1 shape: one row per method, columns roll, pitch, heading (deg), east, north, height (m).
/// `what` is "rmse", "mean" or "max".
std::string format_table(const RunPlan& plan, const ComparisonResult& r, const std::vector<int>& methods,
                         const std::string& what);

/// ATE (RMSE per alignment of plan.metrics) and RPE (mean per length) of each chosen method
/// (format_trajectory_metrics); "" when no method has them.
std::string format_metrics_table(const RunPlan& plan, const ComparisonResult& r, const std::vector<int>& methods);

/// Monte Carlo over seeds: the comparison repeated with base seeds derived from the plan's seed (run 0 uses the
/// plan's own seed, so its numbers equal a single `compare`). Only the metrics of each run are kept.
struct MonteCarloResult {
  std::vector<int> run_numbers;  ///< the run number k of each entry: 0..N-1, or a shard's (shard.hpp)
  std::vector<std::uint64_t> seeds;
  /// [run][method]: the evaluation's statistics (series dropped to keep memory flat).
  std::vector<std::vector<Evaluation>> runs;
  /// [run][method]: accepted / formed aiding updates.
  std::vector<std::vector<std::size_t>> accepted, formed;
};

/// One shard of a Monte Carlo: the runs k with k mod count = index (shard.hpp). The default is the whole.
struct ShardSpec {
  int index = 0;
  int count = 1;
};

/// Seed of Monte Carlo run k: the plan's seed for k = 0, then derive_seed(seed, "monte_carlo/<k>").
std::uint64_t monte_carlo_seed(std::uint64_t base, int k);

/// Runs `n_runs` comparisons on `threads` threads (one run per thread at a time; results in run order), each seed
/// once; with `shard`, only that shard's runs (`first` then applies only to the shard holding run 0). `first` (optional) receives run 0's whole comparison, which is the plain `compare` of the plan (its output
/// folder): the caller needs no separate run_comparison() for it; run 0's rows go as `first_rows` says, the other
/// runs' are dropped (RowPolicy::kDrop).
MonteCarloResult run_monte_carlo(const RunPlan& plan, const PluginRegistry& registry, const std::vector<int>& methods,
                                 int n_runs, int threads, const ProgressCallback& on_progress = {},
                                 ComparisonResult* first = nullptr, const RowOutput& first_rows = {},
                                 ShardSpec shard = {});

/// Median and spread table of a Monte Carlo result (RMSE per channel: median [25th, 75th percentile]).
std::string format_monte_carlo_table(const RunPlan& plan, const MonteCarloResult& mc, const std::vector<int>& methods);
/// The same from the names of the methods of mc's runs, in their order (slvnav merge has no plan).
std::string format_monte_carlo_table(const std::vector<std::string>& methods, const MonteCarloResult& mc);

/// Extra content for the output folder, written inside the same atomic swap.
struct OutputExtras {
  std::vector<std::pair<std::string, std::string>> files;  ///< relative path -> content
  /// Called with the temporary folder once every file is written (e.g. to draw figures); may throw.
  std::function<void(const std::string& tmp_dir)> before_commit;
};

/// The files of a Monte Carlo result: montecarlo.json (per method and channel: median, p25, p75, min, max of
/// RMSE, mean and max |error| over the runs, and NEES), montecarlo_runs.csv (one row per run, method, channel).
OutputExtras monte_carlo_files(const RunPlan& plan, const MonteCarloResult& mc, const std::vector<int>& methods);
OutputExtras monte_carlo_files(const std::vector<std::string>& methods, const MonteCarloResult& mc);

/// The names of the chosen methods of `plan` (empty = all), in plan order: the methods of a Monte Carlo's runs.
std::vector<std::string> method_names(const RunPlan& plan, const std::vector<int>& chosen);

/// Writes the output folder atomically (see above). Throws RuntimeError naming the folder when it cannot.
/// The methods' files are formatted and written on `threads` threads in all, one method per thread at a time (the
/// calling thread writes summary.json and the tables first, then joins in); the bytes do not depend on `threads`. On a failure the first
/// failing method's error (in method order) is thrown and nothing is left behind.
/// For a result with RowPolicy::kKeep (std::logic_error otherwise).
void write_outputs(const std::string& dir, const RunPlan& plan, const PluginRegistry& registry,
                   const ComparisonResult& r, const std::vector<int>& methods, const OutputExtras& extras = {},
                   int threads = 1);
/// The same into `folder`, which it commits: for kKeep as above; for kWrite, `folder` is the one the methods wrote
/// into (RowOutput::folder), and only summary.json, table.txt, the reference and `extras` are left to write.
void write_outputs(StagedFolder& folder, const RunPlan& plan, const PluginRegistry& registry,
                   const ComparisonResult& r, const std::vector<int>& methods, const OutputExtras& extras = {},
                   int threads = 1);

}  // namespace slvnav::engine
