// Cross-light solver: eqs 1-19 with the errata and conventions of docs/math.md §1-2.
#include <slvnav_slv_geometry/solver.hpp>

#include <cmath>

namespace slvnav::cross_light {

namespace {

constexpr double kMinRayPlaneCos = 1e-9;  // |n . r| below this: the ray never meets the plane at a finite point
constexpr double kMinRayFloorCos = 1e-6;  // Z_o . r_O below this: the node ray is parallel to the floor

}  // namespace

const char* solve_reason_name(SolveReason r) {
  switch (r) {
    case SolveReason::kOk: return "frames_solved";
    case SolveReason::kNonFinite: return "dropped_non_finite";
    case SolveReason::kOutsideImage: return "dropped_outside_image";
    case SolveReason::kSmallBaseline: return "dropped_small_baseline";
    case SolveReason::kSmallHeight: return "dropped_small_height";
    case SolveReason::kLineAngle: return "dropped_line_angle";
    case SolveReason::kBackProjection: return "dropped_back_projection";
    case SolveReason::kTilt: return "dropped_tilt";
    case SolveReason::kCount: break;
  }
  return "dropped_unknown";
}

bool back_project(const SensorConfig& sensor, const LightPlane& plane, const Vec2& p, Vec3& P) {
  const Vec3 r = pixel_ray(sensor.camera, p);
  const double nr = plane.n.dot(r);
  if (!(nr > kMinRayPlaneCos * r.norm())) return false;  // d < 0: visible points have n . r > 0 (§1)
  P = (-plane.d / nr) * r;
  return true;
}

bool back_project_axis(const SensorConfig& sensor, const Vec2& p0, Vec3& P) {
  // Closest point of the axis L0 + t a to the ray s r^ (§1): (1 - c^2) t = c (r^ . L0) - a . L0, c = r^ . a.
  const Vec3 r_hat = pixel_ray(sensor.camera, p0).normalized();
  const Vec3& a = sensor.axis_c;
  const Vec3& L0 = sensor.axis_point_c;
  const double c = r_hat.dot(a);
  const double den = 1.0 - c * c;
  if (!(den > 1e-12)) return false;
  const double t = (c * r_hat.dot(L0) - a.dot(L0)) / den;
  P = L0 + t * a;
  return P.z() > 0.0;
}

SolveReason solve_frame(const SensorConfig& sensor, const Vec2& p0, const Vec2& p1, const Vec2& p2,
                        const Vec2& node, int x_sign, SegmentPose& out) {
  if (!p0.allFinite() || !p1.allFinite() || !p2.allFinite() || !node.allFinite()) return SolveReason::kNonFinite;
  switch (check_image_gates(sensor, p0, p1, p2, node)) {
    case ImageGate::kOk: break;
    case ImageGate::kOutsideImage: return SolveReason::kOutsideImage;
    case ImageGate::kSmallBaseline: return SolveReason::kSmallBaseline;
    case ImageGate::kSmallHeight: return SolveReason::kSmallHeight;
    case ImageGate::kLineAngle: return SolveReason::kLineAngle;
  }
  // Eqs 2-4 and §1: each laser point with the plane of its own laser line, P0 on the axis.
  if (!back_project_axis(sensor, p0, out.P0_c) || !back_project(sensor, sensor.plane[0], p1, out.P1_c) ||
      !back_project(sensor, sensor.plane[1], p2, out.P2_c)) {
    return SolveReason::kBackProjection;
  }
  // §2.3 direct construction (equivalent to the corrected eq 9): X_o along P2 -> P1, Z_o the triangle normal
  // pointing away from the camera, Y_o = Z_o x X_o. X_o's sign then follows the segment identity (§2.5 rule 1).
  const Vec3 p12 = out.P1_c - out.P2_c;
  const double b = p12.norm();
  Vec3 n = p12.cross(out.P0_c - out.P2_c);
  const double n_norm = n.norm();
  if (!(b > 0.0) || !(n_norm > 1e-12 * b * b)) return SolveReason::kBackProjection;  // collinear: h -> 0
  Vec3 x_o = p12 / b;
  if (x_sign < 0) x_o = -x_o;
  n /= n_norm;
  if (n.dot(out.P1_c) < 0.0) n = -n;
  const Vec3 y_o = n.cross(x_o);
  out.R_oc.col(0) = x_o;
  out.R_oc.col(1) = y_o;
  out.R_oc.col(2) = n;
  if (!(n.z() > std::cos(sensor.gates.max_tilt))) return SolveReason::kTilt;  // Z_o . z_c
  // Eqs 12-17: CO = Z_o . P1, lambda = CO / (Z_o . r_O), T = lambda r_O.
  out.CO = n.dot(out.P1_c);
  const Vec3 r_o = pixel_ray(sensor.camera, node);
  const double zr = n.dot(r_o);
  if (!(zr > kMinRayFloorCos * r_o.norm()) || !(out.CO > 0.0)) return SolveReason::kBackProjection;
  out.lambda = out.CO / zr;
  out.T_oc = out.lambda * r_o;
  // §2.8: h_b = CO - (C_bw l^b)_z; the world up axis is -Z_o, so (C_bw l^b)_z = -Z_o . (C_bc l^b).
  out.height = out.CO + n.dot(sensor.lever_arm_c);
  return SolveReason::kOk;
}

RelativeMotion relative_motion(const SensorConfig& sensor, const SegmentPose& prev, const SegmentPose& cur) {
  RelativeMotion m;
  m.R_rel_c = cur.R_oc * prev.R_oc.transpose();             // eq 18
  m.d_c = prev.T_oc - m.R_rel_c.transpose() * cur.T_oc;      // corrected eq 19 (§2.7)
  m.R_rel_b = sensor.C_cb * m.R_rel_c * sensor.C_bc;         // §2.8
  m.d_b = sensor.C_cb * m.d_c - (m.R_rel_b.transpose() - Mat3::Identity()) * sensor.lever_arm_b;
  return m;
}

SolveReason CrossLightSolver::process(const CrossLightObservation& obs, SlvMeasurement& out) {
  SegmentPose pose;
  SolveReason reason = solve_frame(sensor_, obs.p0_px, obs.p1_px, obs.p2_px, obs.origin_px, 0, pose);
  if (reason != SolveReason::kOk) return reason;
  if (has_prev_ && pose.R_oc.col(0).dot(prev_.R_oc.col(0)) < 0.0) {
    // A camera does not know the segment's pattern direction: keep X_o continuous across frames (valid while the
    // camera turns < 90 deg per frame); the models resolve the sign against the INS (docs/math.md §2.5 rule 1).
    pose.R_oc.col(0) = -pose.R_oc.col(0);
    pose.R_oc.col(1) = -pose.R_oc.col(1);
  }
  out = SlvMeasurement{};
  out.t = obs.t;
  out.track = obs.track;
  out.R_oc = pose.R_oc;
  out.T_oc = pose.T_oc;
  out.height = pose.height;
  out.has_observation = true;
  out.observation = obs;
  if (has_prev_ && obs.track != 0 && obs.track == prev_track_ && (max_gap_ <= 0 || obs.t - prev_t_ <= max_gap_)) {
    const RelativeMotion m = relative_motion(sensor_, prev_, pose);
    out.has_relative = true;
    out.t_prev = prev_t_;
    out.R_rel_b = m.R_rel_b;
    out.d_b = m.d_b;
    out.height_prev = prev_.height;
  }
  // Never let a non-finite value downstream, whatever slipped through the guards above.
  if (!out.R_oc.allFinite() || !out.T_oc.allFinite() || !std::isfinite(out.height) || !out.R_rel_b.allFinite() ||
      !out.d_b.allFinite()) {
    return SolveReason::kNonFinite;
  }
  has_prev_ = true;
  prev_track_ = obs.track;
  prev_t_ = obs.t;
  prev_ = pose;
  return SolveReason::kOk;
}

}  // namespace slvnav::cross_light
