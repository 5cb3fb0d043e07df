// slvnav slv_models: the cross-light frame as a pixel-space measurement (docs/math.md §5.4, §10.9), shared by the
// consistent models (floor_pattern_pose, relative_pose_clone).
//
// Why pixels: the pixel noise is additive, independent per coordinate and of known variance (uniform in [-a, a]:
// a^2/3), while the solver's pose is a strongly nonlinear function of the pixels at large heights: at 10 m its
// first-order covariance is nearly singular and misses the scatter by two orders of magnitude in the nearly null
// directions, and its height is biased by ~0.8 sigma. Predicting the pixels from the navigation state instead
// (h(x), linearised at the INS prediction, which is far better than one frame's pose) gives R = sigma^2 I exactly.
//
// Who calls what: a model calls configure() once with the sensor of the solver, then per frame observed() on the
// SlvMeasurement's observation, predict() with a body state and the floor line the frame is associated with, and
// the Jacobians; left_null_space() removes unknown floor-line parameters (relative_pose_clone) or the horizontal
// position (floor_pattern_pose's association hold) to first order.
//
// Frames and units: world ENU with the floor at z_w = 0; body state as NavState (C_bw, p_w); pixels (u, v) in px,
// in the solver's order p0 (cross centre), p1 (laser line 1 on the segment), p2 (laser line 2), node.
#pragma once

#include <slvnav_slv_geometry/forward_model.hpp>

#include <slvnav/nav_state.hpp>
#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>

#include <Eigen/QR>

namespace slvnav::slv_models {

inline constexpr int kFramePixels = 8;
/// Linearization::row_units of a pixel-space measurement: every row in px (also rows N^T z of an orthonormal N).
/// Long enough for the 13 rows of a clone pair (relative_pose_clone).
inline constexpr const char* kPixelRowUnits[16] = {"px", "px", "px", "px", "px", "px", "px", "px",
                                                   "px", "px", "px", "px", "px", "px", "px", "px"};
using FrameVector = Eigen::Matrix<double, kFramePixels, 1>;

/// A straight floor line through its node: node (x, y) on the floor, direction angle psi of the line (rad from
/// +x_w towards +y_w; the sign of the direction does not change the pixels).
struct FloorLine {
  Vec2 node = Vec2::Zero();
  double psi = 0.0;
};
inline constexpr int kLineDim = 3;  ///< (node x, node y, psi) in the Jacobians

class PixelMeasurement {
 public:
  /// `pixel_noise` is the half-width a > 0 of the uniform pixel noise (the models declare it so): R = (a^2/3) I.
  void configure(const cross_light::SensorConfig& sensor, double pixel_noise);

  /// The 8 measured pixels of a frame.
  static FrameVector observed(const CrossLightObservation& obs);

  /// The pixels the body state x would see of `line` (the forward model's features_on_line). False when a laser
  /// line misses it, P0 misses the floor or a point is behind the camera.
  bool predict(const NavState& x, const FloorLine& line, FrameVector& px) const;

  /// d predict / d [phi, dP] of the error state (C_bw_est = Exp(phi) C_bw, p_est = p_w + dP; docs/math.md §4), so that
  /// predict(estimate) - observed ~ H dx + noise. Central differences.
  bool jacobian_state(const NavState& x, const FloorLine& line, Eigen::Matrix<double, kFramePixels, 6>& H) const;
  /// d predict / d (node x, node y, psi). Central differences.
  bool jacobian_line(const NavState& x, const FloorLine& line,
                     Eigen::Matrix<double, kFramePixels, kLineDim>& J) const;

  /// The floor line a frame shows, from its pixels and a body state: the node pixel's ray and the line through the
  /// floor points of p1 and p2, each ray cut with the floor z_w = 0. False when a ray misses the floor.
  bool line_from_pixels(const NavState& x, const FrameVector& px, FloorLine& out) const;

  /// Variance of one pixel coordinate, px^2.
  double pixel_variance() const { return pixel_variance_; }

 private:
  cross_light::SensorConfig sensor_;
  cross_light::ForwardModel forward_{cross_light::SensorConfig{}, cross_light::FloorPattern::grid(1.0)};
  double pixel_variance_ = 1.0 / 12.0;
};

/// Orthonormal basis N (M x (M - K)) of the left null space of A (M x K, full column rank): N^T A = 0, N^T N = I.
/// With it, N^T z no longer depends on the K parameters to first order, and sigma^2 I stays sigma^2 I.
template <int M, int K>
Eigen::Matrix<double, M, M - K> left_null_space(const Eigen::Matrix<double, M, K>& A) {
  const Eigen::HouseholderQR<Eigen::Matrix<double, M, K>> qr(A);
  const Eigen::Matrix<double, M, M> Q = qr.householderQ();
  return Q.template rightCols<M - K>();
}

}  // namespace slvnav::slv_models
