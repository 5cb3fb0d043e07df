#include <slvnav_paper_sim/waypoint_curve.hpp>

#include <slvnav/samples.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace slvnav::paper_sim {
namespace {

// Knot rate of one channel from the slopes of the segments before (d0) and after (d1): see the header.
double knot_rate(double d0, double d1) {
  if (d0 * d1 <= 0.0) return 0.0;
  const double lo = std::min(std::abs(d0), std::abs(d1));
  const double hi = std::max(std::abs(d0), std::abs(d1));
  return std::copysign(std::min(hi, 2.0 * lo), d0);
}

std::string group_error(const char* key, int index, const std::string& what) {
  return std::string(key) + ": waypoint " + std::to_string(index) + " (values " +
         std::to_string(index * WaypointCurve::kStride) + ".." +
         std::to_string(index * WaypointCurve::kStride + WaypointCurve::kStride - 1) + " of [t_s, east_m, north_m, "
         "height_m, yaw_deg]) " + what;
}

}  // namespace

Status WaypointCurve::from_flat(const std::vector<double>& flat, const char* key, WaypointCurve& out) {
  const std::size_t n_values = flat.size();
  if (n_values % kStride != 0) {
    return Status::error(std::string(key) + ": has " + std::to_string(n_values) +
                         " values, not a multiple of 5; each waypoint is [t_s, east_m, north_m, height_m, yaw_deg]");
  }
  const int n = static_cast<int>(n_values / kStride);
  if (n < 2) {
    return Status::error(std::string(key) + ": needs at least 2 waypoints (10 values), got " +
                         std::to_string(n));
  }
  std::vector<double> t(n);
  std::vector<Vec4> q(n);
  for (int i = 0; i < n; ++i) {
    const double* w = &flat[static_cast<std::size_t>(i) * kStride];
    for (int c = 0; c < kStride; ++c) {
      if (!std::isfinite(w[c])) return Status::error(group_error(key, i, "has a value that is not finite"));
    }
    t[i] = w[0];
    q[i] = Vec4(w[1], w[2], w[3], w[4] * kDegToRad);
    if (i == 0 && w[0] != 0.0) {
      return Status::error(group_error(key, i, "has time " + std::to_string(w[0]) + " s; the first time must be 0"));
    }
    if (i > 0 && !(w[0] > t[i - 1])) {
      return Status::error(group_error(key, i, "has time " + std::to_string(w[0]) +
                                                   " s, not after the previous waypoint's " +
                                                   std::to_string(t[i - 1]) + " s; times must strictly increase"));
    }
    if (w[0] > kMaxSeconds) {  // the samples' nanosecond clock (from_seconds) must not overflow
      return Status::error(group_error(key, i, "has time " + std::to_string(w[0]) + " s, beyond 1e7 s (kMaxSeconds), the longest time "
                                                   "span on the nanosecond clock"));
    }
    if (!(w[3] > 0.0)) {
      return Status::error(group_error(key, i, "has height " + std::to_string(w[3]) +
                                                   " m; heights above the floor must be > 0"));
    }
  }

  // Knot rates per channel (header: rest at the ends and at stops/reversals, capped larger slope elsewhere).
  std::vector<Vec4> rate(n, Vec4::Zero());
  for (int i = 1; i + 1 < n; ++i) {
    const Vec4 d0 = (q[i] - q[i - 1]) / (t[i] - t[i - 1]);
    const Vec4 d1 = (q[i + 1] - q[i]) / (t[i + 1] - t[i]);
    for (int c = 0; c < 4; ++c) rate[i](c) = knot_rate(d0(c), d1(c));
  }

  WaypointCurve curve;
  curve.t_knot_ = t;
  curve.segments_.resize(static_cast<std::size_t>(n - 1));
  for (int i = 0; i + 1 < n; ++i) {
    Segment& s = curve.segments_[static_cast<std::size_t>(i)];
    s.t0 = t[i];
    s.duration = t[i + 1] - t[i];
    s.q0 = q[i];
    s.r0 = rate[i] * s.duration;
    // Degree-7 Hermite with q''(0) = q'''(0) = q''(1) = q'''(1) = 0, solved for the residual displacement D and
    // the rate change E (both in s units).
    const Vec4 D = q[i + 1] - q[i] - s.r0;
    const Vec4 E = (rate[i + 1] - rate[i]) * s.duration;
    s.c4 = 35.0 * D - 15.0 * E;
    s.c5 = -84.0 * D + 39.0 * E;
    s.c6 = 70.0 * D - 34.0 * E;
    s.c7 = -20.0 * D + 10.0 * E;
  }
  out = std::move(curve);
  return Status::ok();
}

const WaypointCurve::Segment& WaypointCurve::segment_at(double tc) const {
  // The segment whose [t0, t1) holds tc; the last segment also takes t = t_last.
  auto it = std::upper_bound(t_knot_.begin(), t_knot_.end(), tc);
  std::size_t i = static_cast<std::size_t>(std::distance(t_knot_.begin(), it));
  i = std::min(std::max<std::size_t>(i, 1), segments_.size()) - 1;
  return segments_[i];
}

void WaypointCurve::vertical(double t, double& z, double& a_z) const {
  // evaluate()'s expressions for component 2 (z) only, in the same order.
  const double tc = std::clamp(t, t_knot_.front(), t_knot_.back());
  const Segment& g = segment_at(tc);
  const double T = g.duration;
  const double s = (tc - g.t0) / T;
  const double s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s, s6 = s5 * s, s7 = s6 * s;
  z = g.q0(2) + g.r0(2) * s + g.c4(2) * s4 + g.c5(2) * s5 + g.c6(2) * s6 + g.c7(2) * s7;
  a_z = (t < t_knot_.front() || t > t_knot_.back())
            ? 0.0
            : (12.0 * g.c4(2) * s2 + 20.0 * g.c5(2) * s3 + 30.0 * g.c6(2) * s4 + 42.0 * g.c7(2) * s5) / (T * T);
}

FlightPoint WaypointCurve::evaluate(double t) const {
  double tc = std::clamp(t, t_knot_.front(), t_knot_.back());
  const Segment& g = segment_at(tc);
  const double T = g.duration;
  const double s = (tc - g.t0) / T;
  const double s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s, s6 = s5 * s, s7 = s6 * s;
  const Vec4 q = g.q0 + g.r0 * s + g.c4 * s4 + g.c5 * s5 + g.c6 * s6 + g.c7 * s7;
  const Vec4 dq = (g.r0 + 4.0 * g.c4 * s3 + 5.0 * g.c5 * s4 + 6.0 * g.c6 * s5 + 7.0 * g.c7 * s6) / T;
  const Vec4 ddq = (12.0 * g.c4 * s2 + 20.0 * g.c5 * s3 + 30.0 * g.c6 * s4 + 42.0 * g.c7 * s5) / (T * T);
  const Vec4 dddq = (24.0 * g.c4 * s + 60.0 * g.c5 * s2 + 120.0 * g.c6 * s3 + 210.0 * g.c7 * s4) / (T * T * T);
  FlightPoint fp;
  fp.p_w = q.head<3>();
  fp.yaw = q(3);
  if (t < t_knot_.front() || t > t_knot_.back()) return fp;  // at rest outside the flight (knot rates are 0 there)
  fp.v_w = dq.head<3>();
  fp.a_w = ddq.head<3>();
  fp.j_w = dddq.head<3>();
  fp.yaw_rate = dq(3);
  return fp;
}

}  // namespace slvnav::paper_sim
