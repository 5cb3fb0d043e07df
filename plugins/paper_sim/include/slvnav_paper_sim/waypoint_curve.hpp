// A smooth flight path through time-stamped waypoints: east, north, height and yaw as functions of time.
//
// Used by PaperTrajectory (which turns it into attitude, rates and specific force) and by the tests.
// Frames and units: world ENU (w) in metres, time in seconds from the first waypoint, yaw in rad (ZYX Euler yaw of
// C_bw, docs/math.md §0), unwrapped: the curve never takes a yaw modulo 2 pi, so 0 -> 90 -> 180 -> 270 -> 360 deg is
// four left turns.
//
// Interpolation (the same for each of the four channels): piecewise degree-7 Hermite polynomials that match, at
// every waypoint, the value, a knot rate, and zero second and third derivatives. The curve is therefore C3:
// position, velocity, acceleration and jerk are continuous, so the thrust direction and the body angular rate
// derived from them are continuous too. Knot rates (per channel):
//   * 0 at the first and last waypoint, and where the channel stops or reverses (adjacent slopes of opposite sign
//     or one of them zero): a hover, a corner or a turn on the spot is a true rest, without overshoot;
//   * otherwise the larger adjacent slope in magnitude, capped at twice the smaller one. This makes a leg
//     "rest -> ramp over d_r metres in 2 d_r / V seconds -> cruise at V -> ramp -> rest" exact: the ramps are the
//     degree-7 smoothstep in speed and the cruise is at constant speed V.
#pragma once

#include <slvnav/nav_math.hpp>
#include <slvnav/status.hpp>

#include <Eigen/Core>
#include <vector>

namespace slvnav::paper_sim {

/// Position, yaw and their time derivatives at one instant, world ENU.
struct FlightPoint {
  Vec3 p_w = Vec3::Zero();  ///< m
  Vec3 v_w = Vec3::Zero();  ///< m/s
  Vec3 a_w = Vec3::Zero();  ///< m/s^2 (kinematic, Earth-fixed frame)
  Vec3 j_w = Vec3::Zero();  ///< m/s^3
  double yaw = 0.0;         ///< rad, unwrapped
  double yaw_rate = 0.0;    ///< rad/s
};

class WaypointCurve {
 public:
  /// Number of values per waypoint in the flat parameter vector: [t_s, east_m, north_m, height_m, yaw_deg].
  static constexpr int kStride = 5;

  /// Builds the curve from the flat vector (YAML units: s, m, m, m, deg). Checks: length a multiple of 5 and at
  /// least two waypoints, all values finite, first time 0, times strictly increasing, heights > 0. Errors name
  /// `key` and the (0-based) waypoint group index.
  static Status from_flat(const std::vector<double>& flat, const char* key, WaypointCurve& out);

  /// The flight at time t (s). Before the first and after the last waypoint the vehicle rests at the end point.
  FlightPoint evaluate(double t) const;
  /// evaluate(t).a_w.z() and evaluate(t).p_w.z() alone, bit for bit (the flyability check samples them at 100 Hz).
  void vertical(double t, double& z, double& a_z) const;

  double t_first() const { return t_knot_.front(); }
  double t_last() const { return t_knot_.back(); }
  int waypoint_count() const { return static_cast<int>(t_knot_.size()); }

 private:
  using Vec4 = Eigen::Vector4d;  // channels: east, north, height, yaw
  /// One segment q(s) = q0 + r0 s + c4 s^4 + c5 s^5 + c6 s^6 + c7 s^7, s = (t - t0) / duration, r0 = rate0 * T.
  struct Segment {
    double t0 = 0.0;
    double duration = 1.0;
    Vec4 q0, r0, c4, c5, c6, c7;
  };
  /// The segment holding tc (t_first <= tc <= t_last).
  const Segment& segment_at(double tc) const;
  std::vector<double> t_knot_;
  std::vector<Segment> segments_;
};

}  // namespace slvnav::paper_sim
