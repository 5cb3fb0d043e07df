// slvnav engine: initialisation and IMU noise from a rest segment at the start of an IMU stream.
//
// Who calls what: the method runner (method_runner.cpp) calls detect_rest() on the method's IMU samples from the
// first one the initial state applies to, then rest_statistics() and rest_initialise() when the method's
// initial_state asks for `bias: rest`, `roll_pitch: rest` or `imu_noise: rest` (graph.hpp). These are pure
// functions on body-frame IMU samples (rad/s, m/s^2, the SDK's ImuSample); tests call them directly.
//
// Frames and signs (nav_math.hpp, ins_error_model's README): world w ENU, body b FLU, C_bw maps b to w. At rest the
// specific force is f_b = C_bw^T (-g_w) = C_bw^T g up_w (up_w = [0, 0, 1] unless the propagator's world frame is
// not levelled with gravity) and the angular rate is omega_b = C_bw^T omega_ie^w. The IMU reads truth + bias, and
// a propagator subtracts NavState::bias_gyro / bias_accel, so
//   bias_gyro  = mean(omega) - C_bw^T omega_ie^w      (omega_ie^w = 0 when the propagator ignores Earth rate)
//   bias_accel = mean(f)     - C_bw^T g up_w.
//
// What a rest segment can give:
//   * the gyro bias, all three axes (Earth rate is known once the attitude is);
//   * roll and pitch (levelling: body up is the direction of the mean specific force), but not the heading: a
//     MEMS gyro cannot see Earth rate under its own bias and noise, so the heading comes from the pose source;
//   * the accelerometer bias: with roll and pitch from the levelling, only its component along gravity (|f| - g);
//     the horizontal components are indistinguishable from a tilt (a tilt of b_h / g explains them exactly) and
//     stay with the prior. With the attitude of the pose source (`roll_pitch: pose`) the whole vector, with the
//     pose's tilt error times g in its horizontal components;
//   * the white-noise densities (scatter times sqrt(dt)): with rotors running this is the vibration seen through
//     the sampling, a white-equivalent density at this sample rate rather than the sensor's own noise;
//   * gravity's magnitude only together with the vertical accelerometer bias (|f| = g + b_v): one of the two is given.
//
// Uncertainty (the P0 blocks that rest_initialise() returns; derivation in rest_init.cpp):
//   * the means' standard errors: the larger of sigma / sqrt(N) (white scatter) and the batch-means value, the
//     scatter of the window means / sqrt(windows) (vibration is not white: correlated scatter averages out slower);
//   * gyro bias: the standard error of the mean rate (per body axis);
//   * [phi, nabla]: a linear map of three independent errors, the pose source's attitude error (P_att), the prior
//     accelerometer bias residual (P_accel_bias) and the noise of the mean specific force, so the tilt and the
//     horizontal accelerometer bias come out correlated exactly as the levelling makes them.
#pragma once

#include <slvnav/samples.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace slvnav::engine {

/// The detection's parameters, SI (YAML keys in initial_state.rest, graph.hpp).
struct RestDetectionConfig {
  double window_s = 0.25;               ///< length of the test windows
  double gyro_threshold = 2.0 * kDegToRad;  ///< rad/s: a window whose mean rate leaves the rest mean by more ends it
  double accel_threshold = 0.2;         ///< m/s^2: the same for the mean specific force (vector difference)
  double min_duration_s = 1.0;          ///< a shorter rest is refused
  double max_duration_s = 0.0;          ///< use at most this much of a longer rest (0 = all of it)
};

/// A detected rest segment: samples [begin, end) of the vector handed to detect_rest().
struct RestSegment {
  bool found = false;
  std::size_t begin = 0;
  std::size_t end = 0;
  std::size_t windows = 0;  ///< whole windows in the segment
  Timestamp t_begin = 0;    ///< time of the first sample
  Timestamp t_end = 0;      ///< time of the last sample
  /// Why the rest ended: "motion" (a window failed a test), "max_duration", "end_of_data" or "imu_gap".
  std::string ended_by;
  Timestamp t_motion = 0;      ///< start of the window that failed (ended_by == "motion")
  double gyro_change = 0.0;    ///< rad/s, that window's mean rate minus the rest mean, norm
  double accel_change = 0.0;   ///< m/s^2, the same for the specific force
  /// The largest changes among the accepted windows: how close the rest came to the thresholds.
  double gyro_change_max_rest = 0.0;
  double accel_change_max_rest = 0.0;
  /// When !found: what was seen, in words, with the keys to change (for the refusal message).
  std::string why;
};

/// Detects a rest at the start of `imu` (body frame, increasing t). Windows of window_s from the first sample are
/// tested in order: each window's mean rate and mean specific force against the mean of the windows accepted so
/// far (the first window is the start of the rest). The rest ends before the first window that fails either test,
/// at a window with fewer than two samples (a gap), at max_duration_s or at the end of the data. When it ends by
/// motion, the last accepted window is dropped too: motion builds up over a window or so before it crosses a
/// threshold. found is false when the rest is shorter than min_duration_s (then `why` says what was seen).
RestSegment detect_rest(const std::vector<ImuSample>& imu, const RestDetectionConfig& config);

/// Statistics of a rest segment, body frame, SI.
struct RestStatistics {
  std::size_t samples = 0;
  std::size_t windows = 0;
  double duration_s = 0.0;   ///< t_end - t_begin
  double dt_s = 0.0;         ///< mean sample interval
  Vec3 mean_gyro = Vec3::Zero();
  Vec3 mean_accel = Vec3::Zero();
  /// Scatter: pooled within-window standard deviation per axis (slow changes between windows are not noise).
  Vec3 sigma_gyro = Vec3::Zero();
  Vec3 sigma_accel = Vec3::Zero();
  /// Standard errors of the means: max(sigma / sqrt(N), batch-means value) per axis.
  Vec3 sem_gyro = Vec3::Zero();
  Vec3 sem_accel = Vec3::Zero();
  /// White-noise densities per axis, sigma * sqrt(dt): rad/s/sqrt(Hz) = rad/sqrt(s), and (m/s^2)/sqrt(Hz).
  Vec3 gyro_density = Vec3::Zero();
  Vec3 accel_density = Vec3::Zero();
};

/// Needs a found segment with at least two windows (detect_rest() guarantees it for min_duration_s >= 2 windows).
RestStatistics rest_statistics(const std::vector<ImuSample>& imu, const RestSegment& segment, double window_s);

/// What rest_initialise() is told besides the statistics.
struct RestInitInputs {
  bool level = false;          ///< roll and pitch from the levelling (else from C_bw_pose)
  bool estimate_bias = false;  ///< gyro and accelerometer biases from the rest (else bias_* below are kept)
  Mat3 C_bw_pose = Mat3::Identity();     ///< the pose source's attitude: the heading always, roll/pitch unless level
  Vec3 bias_gyro = Vec3::Zero();         ///< the biases otherwise chosen (zero or the reference's)
  Vec3 bias_accel = Vec3::Zero();
  Vec3 earth_rate_w = Vec3::Zero();      ///< omega_ie^w as the propagator models it, rad/s (zero without)
  double gravity = 9.80665;              ///< magnitude g, m/s^2, as the propagator models it at the start
  Vec3 up_w = Vec3::UnitZ();             ///< unit up direction (-g) in w, as the propagator models it
  Mat3 P_att = Mat3::Identity() * 1e-6;  ///< covariance of the pose source's attitude error phi (world), rad^2
  Mat3 P_accel_bias = Mat3::Identity() * 1e-4;  ///< covariance of the accelerometer bias before the rest, body
};

struct RestInitResult {
  Mat3 C_bw = Mat3::Identity();
  Vec3 bias_gyro = Vec3::Zero();
  Vec3 bias_accel = Vec3::Zero();
  /// Covariance of [phi (world), nabla (body)] at the start: the filter's P0 blocks err::kAtt and err::kAccelMarkov
  /// with their cross terms.
  Eigen::Matrix<double, 6, 6> P_att_accel = Eigen::Matrix<double, 6, 6>::Zero();
  /// Covariance of the residual gyro bias (body), for err::kGyroBias (meaningful when estimate_bias).
  Mat3 P_gyro_bias = Mat3::Zero();
  /// |mean f|: gravity's magnitude if the accelerometer had no bias along it.
  double specific_force_norm = 0.0;
};

RestInitResult rest_initialise(const RestStatistics& stats, const RestInitInputs& in);

/// Levelling: the attitude nearest to C_bw_pose whose body up is the direction of the specific force f_b at rest
/// (C^T up_w = f_b / |f_b|). C_bw_pose is rotated about a horizontal axis (perpendicular to up_w) only, so its
/// heading (the component along up_w of a rotation-vector error) is kept exactly to first order, at any tilt.
Mat3 level_attitude(const Vec3& f_b, const Mat3& C_bw_pose, const Vec3& up_w = Vec3::UnitZ());

/// Isotropic density of three per-axis densities with the same total power (RMS over the axes): what a propagator
/// with one density per sensor (ins_error_model's gyro_arw, accel_white) is given.
double isotropic_density(const Vec3& per_axis);

}  // namespace slvnav::engine
