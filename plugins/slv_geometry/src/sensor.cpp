// Sensor construction and the image gates (docs/math.md §1, §2.6, §3).
#include <slvnav_slv_geometry/sensor.hpp>

#include <slvnav/nav_math.hpp>

#include <cmath>
#include <string>

namespace slvnav::cross_light {

namespace {

// A plane closer than this to the camera centre cannot triangulate (§2.6 "camera centre on a light plane").
constexpr double kMinPlaneDistance = 1e-6;  // m
// The projector exit must lie on both planes to within this (the planes come from a calibration, e.g. 9 digits).
constexpr double kExitTolerance = 1e-4;  // m

Status normalise_plane(const Vec4& raw, const char* key, LightPlane& out) {
  const Vec3 n = raw.head<3>();
  const double s = n.norm();
  if (!std::isfinite(s) || !std::isfinite(raw(3)) || s < 1e-12) {
    return Status::error(std::string(key) + ": the normal [a, b, c] must be finite and non-zero");
  }
  out.n = n / s;
  out.d = raw(3) / s;
  if (std::abs(out.d) < kMinPlaneDistance) {
    return Status::error(std::string(key) +
                         ": the light plane passes through the camera centre (|d| / |n| ~ 0), so points on it "
                         "cannot be triangulated; move the projector exit off the plane (docs/math.md §2.6, §3)");
  }
  if (out.d > 0.0) {  // store d < 0 so that n . r > 0 for visible points (§1)
    out.n = -out.n;
    out.d = -out.d;
  }
  return Status::ok();
}

}  // namespace

SensorSettings sensor_a_settings() { return SensorSettings{}; }

SensorSettings sensor_b_settings() {
  // docs/math.md §8 prints these planes to 9 digits; TV-B was computed from the construction (the cross rotated 30 deg,
  // toed in 3 deg, both planes through the exit point (0.2, 0, 0)), and 9-digit planes move its pixels by 2e-7 px.
  const double c3 = std::cos(3.0 * kDegToRad), s3 = std::sin(3.0 * kDegToRad);
  const double c30 = std::cos(30.0 * kDegToRad), s30 = 0.5;
  const Vec3 n1(s30 * c3, -c30, s30 * s3), n2(c30 * c3, s30, c30 * s3);
  SensorSettings s;
  s.plane_1 = Vec4(n1.x(), n1.y(), n1.z(), -0.2 * n1.x());
  s.plane_2 = Vec4(n2.x(), n2.y(), n2.z(), -0.2 * n2.x());
  return s;
}

Status build_sensor(const SensorSettings& s, SensorConfig& out) {
  CameraIntrinsics cam;
  cam.width = s.width;
  cam.height = s.height;
  cam.fx = 0.5 * s.width / std::tan(0.5 * s.hfov);
  cam.fy = cam.fx;  // square pixels
  if (s.principal_point.x() < 0.0 || s.principal_point.y() < 0.0) {
    cam.u0 = 0.5 * s.width;
    cam.v0 = 0.5 * s.height;
  } else {
    cam.u0 = s.principal_point.x();
    cam.v0 = s.principal_point.y();
  }
  out.camera = cam;

  if (Status st = normalise_plane(s.plane_1, "plane_1", out.plane[0]); !st) return st;
  if (Status st = normalise_plane(s.plane_2, "plane_2", out.plane[1]); !st) return st;
  const Vec3 cross = out.plane[0].n.cross(out.plane[1].n);
  if (cross.norm() < 1e-6) return Status::error("plane_1, plane_2: the two light planes are parallel");
  out.axis_c = cross.normalized();
  if (std::abs(out.axis_c.z()) < 1e-6) {
    return Status::error("plane_1, plane_2: the laser axis (their intersection line) is perpendicular to the "
                         "optical axis, so the cross centre never lies in front of the camera");
  }
  if (out.axis_c.z() < 0.0) out.axis_c = -out.axis_c;
  // L0 = N^T (N N^T)^-1 (-d), §1.
  Eigen::Matrix<double, 2, 3> N;
  N.row(0) = out.plane[0].n.transpose();
  N.row(1) = out.plane[1].n.transpose();
  const Eigen::Vector2d d(out.plane[0].d, out.plane[1].d);
  out.axis_point_c = N.transpose() * (N * N.transpose()).inverse() * (-d);

  out.exit_c = s.projector_exit_c;
  for (int i = 0; i < 2; ++i) {
    const double off = out.plane[i].n.dot(out.exit_c) + out.plane[i].d;
    if (!(std::abs(off) <= kExitTolerance)) {
      return Status::error("projector_exit_m: the exit point is " + std::to_string(off) + " m off plane_" +
                           std::to_string(i + 1) + "; both light planes must contain the projector exit");
    }
  }

  const Mat3& C = s.C_cb;
  if (!C.allFinite() || (C.transpose() * C - Mat3::Identity()).norm() > 1e-6 || C.determinant() < 0.0) {
    return Status::error("C_cb: not a rotation matrix (needs C^T C = I to 1e-6 and det = +1)");
  }
  out.C_cb = C;
  out.C_bc = C.transpose();
  out.lever_arm_b = s.lever_arm_b;
  out.lever_arm_c = out.C_bc * s.lever_arm_b;

  out.gates = s.gates;
  return Status::ok();
}

SensorSettings sensor_settings_from_params(const Params& p) {
  SensorSettings s;
  s.width = static_cast<int>(p.integer("image_width"));
  s.height = static_cast<int>(p.integer("image_height"));
  s.hfov = p.real("hfov");
  const auto& pp = p.reals("principal_point");
  const auto& exit = p.reals("projector_exit");
  const auto& p1 = p.reals("plane_1");
  const auto& p2 = p.reals("plane_2");
  const auto& c = p.reals("C_cb");
  const auto& lever = p.reals("lever_arm");
  s.principal_point = Vec2(pp[0], pp[1]);
  s.projector_exit_c = Vec3(exit[0], exit[1], exit[2]);
  s.plane_1 = Vec4(p1[0], p1[1], p1[2], p1[3]);
  s.plane_2 = Vec4(p2[0], p2[1], p2[2], p2[3]);
  s.C_cb << c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8];
  s.lever_arm_b = Vec3(lever[0], lever[1], lever[2]);
  s.gates.min_b_px = p.real("gate_min_b");
  s.gates.min_h_px = p.real("gate_min_h");
  s.gates.margin_px = p.real("gate_margin");
  s.gates.min_line_angle = p.real("gate_min_angle");
  s.gates.max_tilt = p.real("gate_max_tilt");
  return s;
}

void apply_mounting_error(const Params& p, SensorConfig& sensor) {
  const auto& e = p.reals("mounting_error");
  const Vec3 phi(e[0], e[1], e[2]);
  // The head turns rigidly about the camera centre: planes and exit stay fixed in camera axes, the lever arm in body.
  sensor.C_cb = so3_exp(phi) * sensor.C_cb;
  sensor.C_bc = sensor.C_cb.transpose();
  sensor.lever_arm_c = sensor.C_bc * sensor.lever_arm_b;
}

ImageGate check_image_gates(const SensorConfig& sensor, const Vec2& p0, const Vec2& p1, const Vec2& p2,
                            const Vec2& node) {
  const Gates& g = sensor.gates;
  const CameraIntrinsics& k = sensor.camera;
  if (!inside_image(k, p0, g.margin_px) || !inside_image(k, p1, g.margin_px) || !inside_image(k, p2, g.margin_px) ||
      !inside_image(k, node, g.margin_px)) {
    return ImageGate::kOutsideImage;
  }
  const Vec2 seg = p1 - p2;
  const double b_px = seg.norm();
  if (!(b_px >= g.min_b_px) || b_px <= 0.0) return ImageGate::kSmallBaseline;
  const Vec2 w = p0 - p2;
  const double h_px = std::abs(seg.x() * w.y() - seg.y() * w.x()) / b_px;
  if (!(h_px >= g.min_h_px) || h_px <= 0.0) return ImageGate::kSmallHeight;
  // Angle between the segment and laser line i, folded to [0, 90 deg]: sin = |seg x dir| / (|seg| |dir|).
  const double sin_min = std::sin(g.min_line_angle);
  const Vec2 l1 = p1 - p0, l2 = p2 - p0;
  const double n1 = l1.norm(), n2 = l2.norm();
  if (n1 <= 0.0 || n2 <= 0.0) return ImageGate::kLineAngle;
  const double s1 = std::abs(seg.x() * l1.y() - seg.y() * l1.x()) / (b_px * n1);
  const double s2 = std::abs(seg.x() * l2.y() - seg.y() * l2.x()) / (b_px * n2);
  if (s1 < sin_min || s2 < sin_min) return ImageGate::kLineAngle;
  return ImageGate::kOk;
}

}  // namespace slvnav::cross_light
