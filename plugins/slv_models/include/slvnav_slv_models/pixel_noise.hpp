// slvnav slv_models: first-order propagation of the cross-light pixel noise (math.md §2.9) through the solver of
// plugins/cross_light (eqs 1-17), for quantities derived from a frame's solved pose: floor_pattern_pose's
// association hold weighs each frame's predicted node offset by its scatter. (The measurement rows themselves are
// in pixel space, pixel_measurement.hpp: a first-order covariance of the pose is nearly singular at 10 m and misses
// the scatter there, math.md §10.9.)
//
// Who calls what: a model calls configure() once with the sensor the solver used, then per frame pixels_of() with
// the frame's solved segment-frame pose (R_O^C, T_O^C from its SlvMeasurement), and jacobian() with a function of
// the re-solved SegmentPose. The covariance of that function is then J (sigma_px^2 I_8) J^T, sigma_px^2 = a^2 / 3
// for pixel noise uniform in [-a, a] (1/12 px^2 for a = 0.5 px).
//
// Frames: camera c (x right, y down, z optical axis), segment frame o (X_o along the segment, Z_o down into the
// floor, origin at the node). Pixels in px, poses in m.
#pragma once

#include <slvnav_slv_models/pixel_measurement.hpp>

#include <slvnav_cross_light/forward_model.hpp>
#include <slvnav_cross_light/solver.hpp>

#include <slvnav/status.hpp>

namespace slvnav::slv_models {

/// The four feature pixels of one frame in the solver's order: p0 (cross centre), p1 (s1 line), p2 (s2 line), node.
struct FramePixels {
  Vec2 px[4] = {Vec2::Zero(), Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  int x_sign = 1;  ///< the solver's X_o orientation for these pixels (+1: P2 -> P1)
};
inline constexpr int kPixelDim = kFramePixels;  ///< the 8 pixel coordinates, in pixel_measurement.hpp's order

class PixelNoise {
 public:
  /// `sensor`: the solver's sensor (gates are relaxed here: a Jacobian must not fail on a frame the solver kept);
  /// `pixel_noise`: half-width a of the uniform pixel noise, px (>= 0).
  Status configure(const cross_light::SensorConfig& sensor, double pixel_noise);

  /// Noise-free pixels of a frame whose segment-frame pose is (R_oc, T_oc): the features of the forward model for a
  /// camera at that pose over the segment line through the origin along X_o. False if the pose sees no cross.
  bool pixels_of(const Mat3& R_oc, const Vec3& T_oc, FramePixels& out) const;

  /// Solves the frame from `pixels` displaced by `delta` (8 px: p0, p1, p2, node, each (u, v)).
  bool solve(const FramePixels& pixels, const Eigen::Matrix<double, kPixelDim, 1>& delta,
             cross_light::SegmentPose& out) const;

  /// Central-difference Jacobian (step 1e-3 px) of f(const SegmentPose&, Eigen::Matrix<double, M, 1>&) -> bool with
  /// respect to the 8 pixel coordinates. False if any evaluation fails.
  template <int M, typename F>
  bool jacobian(const FramePixels& pixels, F&& f, Eigen::Matrix<double, M, kPixelDim>& J) const {
    constexpr double kStep = 1e-3;
    Eigen::Matrix<double, kPixelDim, 1> delta = Eigen::Matrix<double, kPixelDim, 1>::Zero();
    Eigen::Matrix<double, M, 1> plus, minus;
    cross_light::SegmentPose pose;
    for (int i = 0; i < kPixelDim; ++i) {
      delta(i) = kStep;
      if (!solve(pixels, delta, pose) || !f(pose, plus)) return false;
      delta(i) = -kStep;
      if (!solve(pixels, delta, pose) || !f(pose, minus)) return false;
      delta(i) = 0.0;
      J.col(i) = (plus - minus) / (2.0 * kStep);
    }
    return J.allFinite();
  }

  /// Variance of one pixel coordinate, px^2: a^2 / 3 (uniform in [-a, a], math.md §2.9).
  double pixel_variance() const { return pixel_variance_; }
  const cross_light::SensorConfig& sensor() const { return sensor_; }

 private:
  cross_light::SensorConfig sensor_;
  cross_light::ForwardModel forward_{cross_light::SensorConfig{}, cross_light::FloorPattern::grid(1.0)};
  double pixel_variance_ = 1.0 / 12.0;
};

}  // namespace slvnav::slv_models
