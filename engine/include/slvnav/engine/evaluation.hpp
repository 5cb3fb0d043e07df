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
  std::vector<ErrorSample> series;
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

/// The errors of `result` against `reference`; with `metrics`, also its ATE and RPE (Evaluation::trajectory).
Evaluation evaluate(const MethodResult& result, const Stream& reference,
                    const TrajectoryMetricsOptions* metrics = nullptr);

/// Refuses a score that covers too little of the method: when fewer than `min_share` (RunPlan's
/// limits.min_reference_coverage) of result's estimates were scored (inside the reference's span), throws
/// RuntimeError naming the method, the estimates scored and outside, and the limit; a reference of one row would
/// otherwise score a perfect RMSE from one sample. A method without estimates is not judged.
void check_reference_coverage(const MethodResult& result, const Evaluation& evaluation, double min_share);

}  // namespace slvnav::engine
