// slvnav engine: running several methods on one scenario, and writing what they did.
//
// Output folder (written into a temporary sibling and renamed into place only when complete, so a failed run
// never leaves a half-written folder and never destroys the previous result):
//   summary.json               configuration hash, seed, plugin versions, metrics, counters, filter health
//   table.txt                  the printed tables (RMSE in the shape of the paper's Table 1, mean, max |error|)
//   <method>/trajectory.csv    t, attitude (deg), position (m), velocity (m/s), quaternion q_bw (w, x, y, z)
//   <method>/trajectory.tum    TUM format (t x y z qx qy qz qw), readable by evo and rpg_trajectory_evaluation
//   <method>/errors.csv        error time series against the reference, with NEES where there is a covariance
//   <method>/updates.csv       every aiding epoch: formed, accepted, reason, NIS, innovation and its sigma, U
#pragma once

#include <slvnav/engine/evaluation.hpp>
#include <slvnav/engine/runner.hpp>

#include <functional>
#include <string>
#include <vector>

namespace slvnav::engine {

struct ComparisonResult {
  ScenarioData scenario;
  std::vector<MethodResult> methods;
  std::vector<Evaluation> evaluations;
  double seconds_scenario = 0.0;
  double seconds_methods = 0.0;
};

/// Runs the scenario once, then the chosen methods (indices into plan.methods; empty = all) on `threads` threads.
/// Results are in method order whatever the thread count, so the outputs are byte-identical.
/// `on_progress` (optional) is called from the calling thread with the overall fraction done.
ComparisonResult run_comparison(const RunPlan& plan, const PluginRegistry& registry, const std::vector<int>& methods,
                                int threads, const std::function<void(double)>& on_progress = {});

/// The paper's Table 1 shape: one row per method, columns roll, pitch, heading (deg), east, north, height (m).
/// `what` is "rmse", "mean" or "max".
std::string format_table(const RunPlan& plan, const ComparisonResult& r, const std::vector<int>& methods,
                         const std::string& what);

/// Writes the output folder atomically (see above). Throws RuntimeError naming the folder when it cannot.
void write_outputs(const std::string& dir, const RunPlan& plan, const PluginRegistry& registry,
                   const ComparisonResult& r, const std::vector<int>& methods);

}  // namespace slvnav::engine
