// slvnav engine: `slvnav tune FILE` (README "Tuning"): the parameters of one method chosen by minimising an
// objective over Monte Carlo seeds, then checked on seeds the search never saw.
//
// Callers: graph.cpp's build (every command) calls read_tune() to validate a file's `tune:` block, which only
// `slvnav tune` acts on (main.cpp's cmd_tune: read_tune, run_tune, write_tune_outputs, format_tune_table).
// Each evaluation writes the candidate values into the configuration tree as a new method `<method>_tuned` that
// inherits the tuned one (tuned_method_node, the same node that tuned.yaml holds), builds the plan from that tree
// (so the plugins' own checks judge every value) and runs that method alone through run_monte_carlo on the tuning
// seeds: the scenario and the scoring are the ones `compare --seeds N` runs, nothing else.
//
// The `tune:` block:
//   tune:
//     method: beta_0_1                       # the method to tune (it must exist)
//     name: beta_0_1_tuned                   # optional: the tuned method's name (default <method>_tuned)
//     parameters:                            # one entry per tuned value (1 to 8)
//       - path: filter.params.beta           # a path into the method's effective configuration (`slvnav config`):
//                                            # keys joined by '.', a list element as [i] (aiding[0].model.params.X,
//                                            # filter.params.beta[3] for one element of a vector parameter)
//         bounds: [0, 0.5]                   # lo < hi; the search stays inside
//         scale: linear                      # or log (lo > 0): searched in log(value)
//         start: 0.1                         # optional; default the method's current value
//     objective:                             # per seed J = sum_c rmse[c] RMSE_c + sum_c max_abs[c] max|e_c|
//       rmse: {roll: 1, pitch: 1, heading: 1}  #   + nees.attitude |ln(NEES_att / 3)| + nees.position |ln(NEES_pos / 3)|
//       max_abs: {}                          # channels: roll, pitch, heading (deg), east, north, height (m)
//       nees: {attitude: 0, position: 0}     # weights of the consistency terms (0 = none)
//       over_seeds: median                   # the objective is the median (or mean) of J over the tuning seeds
//     tune_seeds: 3                          # the seeds of `compare --seeds N` (run 0 = the file's seed)
//     held_out_seeds: 3                      # Monte Carlo seeds from derive_seed(seed, "tune/held_out"), disjoint
//     optimizer: {algorithm: bobyqa, max_evaluations: 40, grid_points: 5, tolerance: 0.001}
//     landscape_points: 5                    # per parameter, the 1-D sweep through the optimum (landscape.csv)
#pragma once

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/evaluation.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/plugin_registry.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace slvnav::engine {

/// One step of a parameter's path: a map key, or a list index.
struct TunePathStep {
  std::string key;  ///< empty for an index step
  int index = -1;   ///< >= 0 for an index step
};

struct TuneParameter {
  std::string path;                 ///< as written
  std::vector<TunePathStep> steps;
  Mark mark;                        ///< where `path:` is written (the tuned values point here)
  double lo = 0.0, hi = 1.0;
  bool log_scale = false;
  double start = 0.0;
  /// The value in the parameter's units at u in [0, 1] (the optimisers' unit cube), and back.
  double value_at(double u) const;
  double unit_of(double value) const;
};

struct TuneObjective {
  std::array<double, kNumErrorChannels> rmse_weight{};
  std::array<double, kNumErrorChannels> max_abs_weight{};
  double nees_attitude_weight = 0.0;
  double nees_position_weight = 0.0;
  bool median = true;  ///< over_seeds: median, else mean
};

struct TuneSpec {
  std::string method;      ///< the method tuned
  std::string tuned_name;  ///< the method tuned.yaml defines
  std::vector<TuneParameter> parameters;
  TuneObjective objective;
  int tune_seeds = 3;
  int held_out_seeds = 3;
  enum class Algorithm { kBobyqa, kNelderMead, kGrid } algorithm = Algorithm::kBobyqa;
  int max_evaluations = 40;  ///< bobyqa, neldermead: the optimiser's calls of the objective at most
  int grid_points = 5;       ///< grid: points per parameter, bounds included
  double tolerance = 1e-3;   ///< bobyqa, neldermead: stop when a step moves every u by less than this
  int landscape_points = 5;
};

/// Caller: graph.cpp, once the rest of `root` is valid. Checks `root`'s `tune:` block (keys, types, ranges, the
/// method, each path against the method's effective configuration, start and bounds inside the plugin's own
/// bounds by building the plan with each bound) into `diag` at file:line:col; nullopt when absent or invalid.
/// `for_tuning` (cmd_tune) also refuses a tuned name that is a method of the file already: graph.cpp does not,
/// since tuned.yaml includes the tuned file and defines that method.
std::optional<TuneSpec> read_tune(const ConfigNode& root, const RunPlan& plan, const PluginRegistry& registry,
                                  Diagnostics& diag, bool for_tuning = false);

/// The origin of what tune writes itself (tuned.yaml's `# slvnav tune` comments): a Mark naming no file position.
Mark tune_mark();

/// The method node `{inherits: <method>, ...}` that sets each parameter of `spec` to `values` over the method's
/// effective configuration `effective` (a list on the path is copied whole: a merge replaces lists).
ConfigNode tuned_method_node(const TuneSpec& spec, const ConfigNode& effective, const std::vector<double>& values);

/// `root` without `tune:`, with methods.<tuned_name> = tuned_method_node(...): what each evaluation builds.
ConfigNode tune_evaluation_tree(const ConfigNode& root, const TuneSpec& spec, const ConfigNode& effective,
                                const std::vector<double>& values);

/// The objective's J of one seed's evaluation (see above). Throws RuntimeError when the NEES term is weighted and
/// the method has no covariance.
double seed_objective(const TuneObjective& objective, const Evaluation& evaluation);
/// Median or mean of the per-seed J.
double combine_seeds(const TuneObjective& objective, const std::vector<double>& per_seed);

/// The held-out seeds' base: derive_seed(seed, "tune/held_out"); the runs' seeds follow as monte_carlo_seed().
std::uint64_t held_out_base_seed(std::uint64_t seed);

/// The search on the unit cube [0, 1]^n from `start_u`; `f` is called at each point the algorithm asks for.
/// Callers: run_tune, and the optimiser tests with synthetic objectives.
struct SearchResult {
  std::vector<double> best_u;
  double best = 0.0;
  std::string stop_reason;
};
SearchResult search(const TuneSpec& spec, const std::vector<double>& start_u,
                    const std::function<double(const std::vector<double>&)>& f);

struct TuneEvaluation {
  std::string phase;  ///< "start", "search" or "landscape"
  std::vector<double> values;
  double objective = 0.0;  ///< +inf when a seed's J was not finite
  std::vector<double> per_seed;
};

struct TuneResult {
  std::vector<std::uint64_t> tune_seeds, held_out_seeds;
  std::vector<TuneEvaluation> evaluations;  ///< distinct points, in the order first asked for
  std::size_t start = 0, best = 0;          ///< indices into evaluations
  std::string stop_reason;
  TuneEvaluation held_out_start, held_out_tuned;
  /// [parameter]: indices into evaluations along that parameter through the optimum, sorted by value.
  std::vector<std::vector<std::size_t>> landscape;
  ConfigNode effective_method;  ///< the tuned method's effective configuration (for tuned.yaml)
};

/// Runs the search, the landscape and the held-out check. `plan` is build_plan's of `root`; `threads` run the
/// seeds of one evaluation in parallel (the results do not depend on it). `on_evaluation` (optional) is told
/// each evaluation's index as it completes, from the calling thread.
/// `batch` (optional) runs one evaluation's seeds elsewhere instead of run_monte_carlo on this machine (`slvnav
/// tune --slurm`: one job array per evaluation): given the evaluation as a file's text (tune_evaluation_yaml) and
/// its number of seeds, it returns the runs of the tuned method alone, as run_monte_carlo would (`compare FILE
/// --seeds runs --method <tuned_name>`: the same seeds, so the same numbers).
using TuneBatch = std::function<MonteCarloResult(const std::string& evaluation_yaml, int runs)>;
TuneResult run_tune(const ConfigNode& root, const RunPlan& plan, const TuneSpec& spec, const PluginRegistry& registry,
                    int threads, const std::function<void(std::size_t)>& on_evaluation = {},
                    const TuneBatch& batch = {});

/// One evaluation as a configuration file for `compare FILE --seeds N --method <tuned_name>`: `config_file`
/// (absolute) included, `seed: base`, and methods.<tuned_name> = tuned_method_node(...): the plan each evaluation
/// builds, as tuned.yaml is the tuned one's.
std::string tune_evaluation_yaml(const TuneSpec& spec, const ConfigNode& effective, const std::vector<double>& values,
                                 const std::string& config_file, std::uint64_t base);

/// The output files (relative name -> content): tuned.yaml (includes `config_file`, named relative to `out_dir`,
/// and defines the tuned method), tune.json, landscape.csv, tune.txt (format_tune_table).
std::vector<std::pair<std::string, std::string>> tune_files(const RunPlan& plan, const TuneSpec& spec,
                                                            const TuneResult& result, const std::string& config_file,
                                                            const std::string& out_dir);

/// The short table `slvnav tune` prints: each parameter's start and tuned value, the objective of both on the
/// tuning and the held-out seeds.
std::string format_tune_table(const TuneSpec& spec, const TuneResult& result);

}  // namespace slvnav::engine
