// slvnav engine: scoring an estimated trajectory against the reference (docs/architecture.md "Evaluation").
//
// Errors are estimate minus reference, the reference interpolated to each estimate's time: roll, pitch and
// heading of the ZYX Euler angles in degrees (each wrapped to (-180, 180]), east, north and height in metres.
// Where the method has a covariance, NEES of attitude (phi = Log(C_est C_ref^T), world frame) and of position.
// With trajectory-metrics options (the configuration's `metrics:` block), also ATE and RPE over the same pairs
// (trajectory_metrics.hpp).
#pragma once

#include <slvnav/engine/runner.hpp>
#include <slvnav/engine/trajectory_metrics.hpp>

#include <array>
#include <memory>
#include <vector>

namespace slvnav::engine {

inline constexpr int kNumErrorChannels = 6;
inline constexpr const char* kErrorChannelNames[kNumErrorChannels] = {"roll", "pitch", "heading", "east", "north", "height"};
inline constexpr const char* kErrorChannelUnits[kNumErrorChannels] = {"deg", "deg", "deg", "m", "m", "m"};

struct ChannelStats {
  double rmse = 0.0;
  double mean = 0.0;
  double max_abs = 0.0;
};

struct ErrorSample {
  Timestamp t = 0;
  std::array<double, kNumErrorChannels> e{};
  double nees_att = -1.0;  ///< < 0 when the method has no covariance
  double nees_pos = -1.0;
};

struct Evaluation {
  std::vector<ErrorSample> series;  ///< kept only when asked (Evaluator's keep_series; evaluate() keeps them)
  std::size_t scored = 0;    ///< estimates scored (inside the reference's span): series.size() when kept
  std::array<ChannelStats, kNumErrorChannels> stats{};
  std::size_t unscored = 0;  ///< estimates outside the reference's time span
  double mean_nees_att = -1.0;
  double mean_nees_pos = -1.0;
  TrajectoryMetrics trajectory;  ///< computed only when evaluate() was given options
};

/// Pairs every estimate inside the reference's span with the reference interpolated to its time (interpolate_pose);
/// `index[k]` (optional) receives the estimate's index of pair k; returns the pairs, `unpaired` the others.
std::vector<PosePair> associate(const std::vector<TrajectoryPoint>& estimates, const Stream& reference,
                                std::size_t& unpaired, std::vector<std::size_t>* index = nullptr);

/// Scores a method's estimates one at a time, in the order produced (comparison.cpp feeds it from the method's
/// thread as the method runs, evaluate() from a whole trajectory: the same code, so the same bits). Sums, maxima
/// and NEES are accumulated as the estimates come; the trajectory metrics need every pair at once (ATE's alignment
/// and statistics, RPE's search by travelled distance), so with `metrics` the evaluator keeps one PosePair (200
/// bytes) an estimate until finish(): in memory, or with `spill_pairs` (a user's run, comparison.cpp) in a PairFile,
/// which keeps the memory flat over any flight. Single-threaded; `reference` must outlive it.
class Evaluator {
 public:
  /// `metrics` (optional): also ATE and RPE. `keep_series`: keep the error samples in Evaluation::series.
  Evaluator(const Stream& reference, const TrajectoryMetricsOptions* metrics, bool keep_series,
            bool spill_pairs = false);
  /// Scores `tp`: its error sample (valid until the next call), or nullptr when tp lies outside the reference's
  /// span (counted in Evaluation::unscored).
  const ErrorSample* add(const TrajectoryPoint& tp);
  /// The statistics and, with `metrics`, the trajectory metrics; once, after the last add().
  Evaluation finish();

 private:
  PoseInterpolator reference_;  ///< reads the reference once when the estimates come in time order
  const TrajectoryMetricsOptions* metrics_;
  bool keep_series_;
  Evaluation ev_;
  ErrorSample last_;
  std::vector<PosePair> pairs_;
  std::unique_ptr<PairFile> spilled_;  ///< instead of pairs_ (spill_pairs)
  std::array<double, kNumErrorChannels> sum_{}, sum2_{}, max_abs_{};
  double sum_att_ = 0.0, sum_pos_ = 0.0;
  std::size_t n_att_ = 0, n_pos_ = 0;
};

/// The errors of `result` against `reference`; with `metrics`, also its ATE and RPE (Evaluation::trajectory).
/// The series is kept.
Evaluation evaluate(const MethodResult& result, const Stream& reference,
                    const TrajectoryMetricsOptions* metrics = nullptr);

/// Refuses a score that covers too little of the method: when fewer than `min_share` (RunPlan's
/// limits.min_reference_coverage) of result's estimates (MethodResult::points) were scored (Evaluation::scored) (inside the reference's span), throws
/// RuntimeError naming the method, the estimates scored and outside, and the limit; a reference of one row would
/// otherwise score a perfect RMSE from one sample. A method without estimates is not judged.
void check_reference_coverage(const MethodResult& result, const Evaluation& evaluation, double min_share);

}  // namespace slvnav::engine
