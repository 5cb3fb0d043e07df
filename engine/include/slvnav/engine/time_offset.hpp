// slvnav engine: estimating a constant time offset between a pose source and the IMU (`slvnav time-offset`).
//
// Who calls what: `slvnav time-offset FILE` (main.cpp) runs the scenario of FILE once, takes a pose channel and an
// IMU channel with find_channel(), and calls estimate_time_offset() on their samples, then prints
// format_time_offset(). Tests call estimate_time_offset() on synthetic streams. Nothing here changes a run.
//
// The offset d (seconds) is defined by: a pose stamped t shows the attitude that the IMU saw at its own time t - d,
// i.e. pose timestamp = IMU-clock time + d. d > 0: the pose clock is ahead (or the pose arrives late and was
// stamped on arrival). To align the pose file with the IMU, add `time_offset_s: -d` to its mocap_csv node.
//
// Method (full rate vectors, not magnitudes, so that all three axes inform d):
//  1. Pose intervals: consecutive, disjoint pose pairs (a, b = a + m) with m whole pose steps of about
//     interval_s; an interval longer than 1.5 times its nominal length (a dropout) is skipped. Each gives the mean
//     body rate from the attitudes alone, w_p = Log(C_a^T C_b) / (t_b - t_a) (C = C_bw, body -> world).
//  2. The gyro over the same window, shifted by d: g(d) = [G(t_b - d) - G(t_a - d)] / (t_b - t_a), G the exact
//     integral of the linearly interpolated gyro. The window is the low-pass: it is exactly what the attitude
//     difference measures (a box filter of the pose interval), so no other filter is tuned.
//  3. Cost J(d) = min over R in SO(3), c in R^3 of sum_j |w_p,j - R g_j(d) - c|^2: c absorbs the gyro bias
//     (c = -R b), R a constant rotation between the two body frames (orthogonal Procrustes, Kabsch), so a wrong
//     sensor_to_body does not bias d; its angle is reported as a check. (fit_rotation = false fixes R = I.)
//  4. Search: J on a grid of half an IMU period over [-range_s, range_s], then golden-section refinement in the
//     two grid cells around the best node (sub-sample). Intervals whose shifted window leaves the IMU's span for
//     some d in the range, or covers an IMU gap (a step above 2.5 median steps), are excluded for every d, so
//     that J compares like with like. Outliers (a residual norm above 5 times the median norm at the first
//     optimum: motion-capture glitches) are dropped once, and the search repeated.
//  5. Uncertainty: the sandwich (M-estimator) variance of d with an autocorrelation-robust middle, because the
//     residuals of neighbouring intervals are correlated (vibration aliasing, a smoothed reference, bias drift):
//     H = sum |u_j|^2 with u_j = dr_j/dd (Gauss-Newton, centred: the fitted c takes the mean), scores
//     s_j = r_j . u_j, S = Newey-West long-run variance of the scores (Bartlett weights, bandwidth by Andrews'
//     AR(1) plug-in rule), sigma = sqrt(S) / H. sigma_white (residuals treated as white: s^2 / H) is reported
//     beside it; their ratio says how correlated the residuals are. The coupling of d with R is neglected
//     (second order). The estimate on `segments` disjoint consecutive parts of the data, each with its own
//     sigma, checks that the offset is constant and that sigma is honest (chi-square of their spread).
#pragma once

#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/runner.hpp>
#include <slvnav/samples.hpp>

#include <string>
#include <vector>

namespace slvnav::engine {

struct TimeOffsetOptions {
  double range_s = 0.5;      ///< search d in [-range_s, range_s]
  double interval_s = 0.05;  ///< pose interval, rounded to whole pose steps (at least one)
  bool fit_rotation = true;  ///< fit the rotation between the two body frames (else R = I)
  int segments = 4;          ///< disjoint parts estimated alone as a check (0 or 1 = none)
};

/// One estimate of d on a set of intervals.
struct TimeOffsetEstimate {
  double offset_s = 0.0;
  double sigma_s = 0.0;        ///< autocorrelation-robust 1-sigma
  double sigma_white_s = 0.0;  ///< the same if the residuals were white
  int bandwidth = 0;           ///< Newey-West lags used
  std::size_t intervals = 0;   ///< intervals used (after outliers)
  std::size_t outliers = 0;    ///< intervals dropped as outliers
  double t_begin_s = 0.0, t_end_s = 0.0;  ///< span covered, seconds after the IMU's first sample
  double residual_rms_rad_s = 0.0;  ///< RMS of |w_p - R g - c| at the optimum (per axis)
  double signal_rms_rad_s = 0.0;    ///< RMS of the pose rate about its mean (per axis)
  double rotation_deg = 0.0;        ///< angle of the fitted R (0 when not fitted)
  Vec3 gyro_bias_rad_s = Vec3::Zero();  ///< b = -R^T c, in the IMU's body frame
  bool at_edge = false;  ///< the optimum is at the edge of the search range: widen it
};

struct TimeOffsetResult {
  TimeOffsetEstimate all;
  std::vector<TimeOffsetEstimate> segments;
  double segments_chi2 = 0.0;  ///< sum ((d_k - mean) / sigma_k)^2, weighted mean; dof = segments - 1
  double pose_step_s = 0.0, imu_step_s = 0.0, interval_s = 0.0;  ///< median steps, interval used
  std::vector<std::pair<double, double>> cost;  ///< (d, J(d) / J(d_hat)) on the grid, for plotting
};

/// Estimates d from the attitudes of `poses` (C_bw) and the gyro of `imu` (rad/s), both time-ordered.
/// Throws RuntimeError (naming `pose_name` and `imu_name`) when they do not overlap enough, when too few intervals
/// remain (fewer than 20), or when the motion carries no information (no rotation at all).
TimeOffsetResult estimate_time_offset(const std::vector<PoseSample>& poses, const std::vector<ImuSample>& imu,
                                      const TimeOffsetOptions& options, const std::string& pose_name = "pose",
                                      const std::string& imu_name = "imu");

/// Resolves "node" or "node.port" to an output of the plan's scenario with samples of `kind`. Throws ConfigError
/// (listing the candidates) when there is no such channel.
ChannelRef find_channel(const RunPlan& plan, const std::string& name, SampleKind kind, const std::string& what);

/// The default channels of `slvnav time-offset`: the reference for the pose; for the IMU, the only IMU channel of
/// the scenario, else the first inertial method's. Invalid ChannelRef when there is none.
ChannelRef default_pose_channel(const RunPlan& plan);
ChannelRef default_imu_channel(const RunPlan& plan);

/// The report printed by `slvnav time-offset`: the estimate, how to correct it, and the checks.
std::string format_time_offset(const RunPlan& plan, const ChannelRef& pose, const ChannelRef& imu,
                               const TimeOffsetResult& r, const TimeOffsetOptions& options);

}  // namespace slvnav::engine
