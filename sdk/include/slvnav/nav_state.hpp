// slvnav SDK: the nominal navigation state, the paper's 18-state error state, and the linearised quantities that
// pass between propagator, measurement model and filter.
//
// Error-state layout (docs/math.md §4), units rad, m/s, m, rad/s, rad/s, m/s^2:
//   [ phi(0..2)  dv(3..5)  dP(6..8)  eps_b(9..11)  eps_r(12..14)  nabla(15..17) ]
// phi is a world-frame ("platform") attitude error: C_bw_estimated = (I + [phi x]) C_bw_true.
// Feedback (done by the propagator): C_bw <- Exp(-phi) C_bw, v <- v - dv, p <- p - dP, biases += estimates.
#pragma once

#include <slvnav/outcome.hpp>
#include <slvnav/samples.hpp>

namespace slvnav {

inline constexpr int kErrorDim = 18;
namespace err {
inline constexpr int kAtt = 0;       ///< phi, world frame, rad
inline constexpr int kVel = 3;       ///< dv, world frame, m/s
inline constexpr int kPos = 6;       ///< dP, world frame, m
inline constexpr int kGyroBias = 9;  ///< eps_b: random-constant gyro bias, body, rad/s
inline constexpr int kGyroMarkov = 12;  ///< eps_r: first-order Markov gyro bias, body, rad/s
inline constexpr int kAccelMarkov = 15;  ///< nabla: first-order Markov accelerometer bias, body, m/s^2
}  // namespace err

/// Size of the part of the error state a measurement model may ask the filter to clone: [phi, dP] (docs/math.md §5.4 a).
inline constexpr int kCloneDim = 6;
/// Largest measurement dimension a filter must accept in one update: the pixel rows of two cross-light frames
/// (relative_pose_clone: 16 pixels less the 3 floor-segment unknowns projected out = 13).
inline constexpr int kMaxMeasDim = 16;

using ErrorVector = Eigen::Matrix<double, kErrorDim, 1>;
using ErrorMatrix = Eigen::Matrix<double, kErrorDim, kErrorDim>;

/// The nominal (whole-value) state a propagator integrates.
struct NavState {
  Timestamp t = 0;
  Mat3 C_bw = Mat3::Identity();    ///< body -> world
  Vec3 v_w = Vec3::Zero();         ///< m/s
  Vec3 p_w = Vec3::Zero();         ///< m, world origin at the start point, z up from the floor
  Vec3 bias_gyro = Vec3::Zero();   ///< gyro bias being compensated (eps_b + eps_r estimate), rad/s
  Vec3 bias_accel = Vec3::Zero();  ///< accelerometer bias being compensated, m/s^2
};

/// Discrete error-state transition over [t_from, t_to]: x_k = Phi x_{k-1} + w, E[w w^T] = Qd (eqs 28-30, 42).
struct ErrorTransition {
  Timestamp t_from = 0;
  Timestamp t_to = 0;
  ErrorMatrix Phi = ErrorMatrix::Identity();
  ErrorMatrix Qd = ErrorMatrix::Zero();
};

/// A measurement linearised about the nominal state: z = H x + H_clone x_clone + v, E[v v^T] = R.
/// Produced by a MeasurementModel, consumed by a Filter. Rows beyond `dim` are ignored.
struct Linearization {
  using Vector = Eigen::Matrix<double, kMaxMeasDim, 1>;
  using Matrix = Eigen::Matrix<double, kMaxMeasDim, kMaxMeasDim>;
  int dim = 0;
  /// Set by the engine before Filter::update(): the index of the method's aiding entry this measurement came
  /// from. Filters that adapt the noise keep one adapted U per source.
  int source = 0;
  Vector z = Vector::Zero();  ///< residual (predicted minus measured, the paper's Z), in the model's units
  Matrix R = Matrix::Zero();  ///< nominal measurement noise covariance (a filter may adapt its own copy)
  /// The unit of each of the dim rows of z and R ("rad", "m", "px", ...): an array with static storage duration
  /// (the engine keeps the pointers), or nullptr: the engine then reports the rows as "undeclared" (summary.json's
  /// nominal noise of each aiding entry lists every row with its unit).
  const char* const* row_units = nullptr;
  Eigen::Matrix<double, kMaxMeasDim, kErrorDim> H = Eigen::Matrix<double, kMaxMeasDim, kErrorDim>::Zero();
  /// Stochastic cloning (docs/math.md §5.4 a): when true, H_clone multiplies the clone the filter keeps of [phi, dP]
  /// from the epoch of the model's previous `clone_after_update` request.
  bool uses_clone = false;
  Eigen::Matrix<double, kMaxMeasDim, kCloneDim> H_clone = Eigen::Matrix<double, kMaxMeasDim, kCloneDim>::Zero();
  /// Ask the filter to (re)clone [phi, dP] after this update, so the next measurement can refer to this epoch.
  /// With dim = 0 the filter only clones (the engine accepts dim = 0 only together with this flag).
  bool clone_after_update = false;
};

/// What a filter did with one measurement. Rejection by the innovation gate is a result, not an error.
/// Filter::update() fills it; the engine hands it to MeasurementModel::on_corrected() and writes it to updates.csv.
struct UpdateResult {
  bool accepted = false;
  double nis = 0.0;       ///< normalised innovation squared, eps^T S^-1 eps
  int dim = 0;
  Linearization::Vector innovation = Linearization::Vector::Zero();
  Linearization::Vector innovation_sigma = Linearization::Vector::Zero();  ///< sqrt(diag S)
  Linearization::Vector noise_sigma = Linearization::Vector::Zero();       ///< sqrt(diag U) used, after adaptation
  Outcome outcome = Outcome::kOk;  ///< kOk when accepted; else why not (kGate, kNotPositiveDefinite, ...)
};

}  // namespace slvnav
