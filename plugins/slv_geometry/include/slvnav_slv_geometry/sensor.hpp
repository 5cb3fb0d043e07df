// The cross-structured-light sensor shared by cross_light_simulator and cross_light_solver (docs/math.md §1, §3, §2.8):
// a pinhole camera without distortion, two light planes in camera coordinates, the projector exit point, the
// camera-to-body extrinsics and the gates of §2.6. Both nodes declare the same parameter list (kSensorParams) so a
// YAML anchor can hand them the same values; configure() of each calls sensor_settings_from_params() and
// build_sensor().
//
// Frames: camera c is x = image right (+u), y = image down (+v), z = optical axis; body b is FLU; world w is ENU
// with the floor at z_w = 0. Units: metres, radians, pixels (pixel centres at integer coordinates, the image spans
// u in [0, width-1], v in [0, height-1]).
#pragma once

#include <slvnav/params.hpp>
#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace slvnav::cross_light {

using Vec4 = Eigen::Vector4d;

/// Pinhole intrinsics, eq 1: K = [[fx, 0, u0], [0, fy, v0], [0, 0, 1]].
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 0.0;
  double fy = 0.0;
  double u0 = 0.0;
  double v0 = 0.0;
};

/// A light plane n . X^c + d = 0 in camera coordinates, stored with |n| = 1 and d < 0 (docs/math.md §1), so that
/// n . r > 0 for every lit point in front of the camera.
struct LightPlane {
  Vec3 n = Vec3::UnitX();
  double d = -1.0;
};

/// The §2.6 gates, applied by the simulator to the noise-free features when it picks a segment and by the solver
/// to the (noisy) observation. Pixel quantities in px, angles in rad.
struct Gates {
  double min_b_px = 150.0;       ///< |p1 - p2|
  double min_h_px = 60.0;        ///< distance of p0 from the image line through p1 and p2
  double margin_px = 1.0;        ///< every point at least this far inside [0, w-1] x [0, h-1]
  double min_line_angle = 15.0 * kDegToRad;  ///< image angle between the segment and each laser line
  double max_tilt = 45.0 * kDegToRad;        ///< solver: Z_o . z_c > cos(max_tilt); simulator: camera tilt
};

/// Raw, user-facing description of the sensor (the YAML parameters in SI). Defaults are sensor A of docs/math.md §3.
struct SensorSettings {
  int width = 640;
  int height = 480;
  double hfov = 60.0 * kDegToRad;                 ///< horizontal field of view, rad, in (0, pi)
  Vec2 principal_point = Vec2(-1.0, -1.0);        ///< px; negative = image centre (w/2, h/2)
  Vec3 projector_exit_c = Vec3(0.2, 0.0, 0.0);    ///< L in camera coordinates, m; must lie on both planes
  Vec4 plane_1 = Vec4(0.70710678118654752, -0.70710678118654752, 0.0, -0.14142135623730950);
  Vec4 plane_2 = Vec4(0.70710678118654752, 0.70710678118654752, 0.0, -0.14142135623730950);
  Mat3 C_cb = (Mat3() << 0, -1, 0, -1, 0, 0, 0, 0, -1).finished();  ///< camera -> body
  Vec3 lever_arm_b = Vec3::Zero();                ///< camera centre in body axes, m
  Gates gates;
};

/// The derived geometry both nodes work with. Built once in configure(); read-only afterwards.
struct SensorConfig {
  CameraIntrinsics camera;
  LightPlane plane[2];       ///< [0] = s1, [1] = s2
  Vec3 exit_c;               ///< projector exit L, camera coordinates, m
  Vec3 axis_c;               ///< unit direction of the laser axis s1 ^ s2, pointing forward (z_c > 0)
  Vec3 axis_point_c;         ///< L0 = N^T (N N^T)^-1 (-d): the axis point closest to the camera centre (§1)
  Mat3 C_cb;                 ///< camera -> body
  Mat3 C_bc;
  Vec3 lever_arm_b;          ///< camera centre in body axes, m
  Vec3 lever_arm_c;          ///< the same vector in camera axes, C_bc l^b
  Gates gates;
};

/// Sensor A of docs/math.md §3 with the default gates.
SensorSettings sensor_a_settings();
/// Sensor B of docs/math.md §8 (cross rotated 30 deg, toed in 3 deg): same camera, other planes, at full precision.
SensorSettings sensor_b_settings();

/// Derives the SensorConfig from settings within kSensorParams' declaration (the engine checks YAML against it),
/// checking what no declaration can say; errors name the YAML key: a plane through the camera centre (|d| ~ 0),
/// planes with a zero or parallel normal, a laser axis not pointing forward, a projector exit off the planes,
/// C_cb not a rotation.
Status build_sensor(const SensorSettings& settings, SensorConfig& out);

/// Reads the kSensorParams values (checked and SI) into settings.
SensorSettings sensor_settings_from_params(const Params& params);

/// The sensor parameters both nodes declare (the YAML keys are name + "_" + unit).
inline constexpr ParamSpec kSensorParams[] = {
    {"image_width", ParamType::kInt, "px", "640", 2, 100000, 0, nullptr, "image width"},
    {"image_height", ParamType::kInt, "px", "480", 2, 100000, 0, nullptr, "image height"},
    {"hfov", ParamType::kReal, "deg", "60", 0, 180, 0, nullptr,
     "horizontal field of view; fx = fy = (width/2) / tan(hfov/2)", kMinExclusive | kMaxExclusive},
    {"principal_point", ParamType::kRealVector, "px", "[-1, -1]", kNoMin, kNoMax, 2, nullptr,
     "[u0, v0]; negative values mean the image centre [width/2, height/2]"},
    {"projector_exit", ParamType::kRealVector, "m", "[0.2, 0, 0]", kNoMin, kNoMax, 3, nullptr,
     "laser exit point L in camera coordinates; must lie on both light planes"},
    {"plane_1", ParamType::kRealVector, "", "[0.70710678118654752, -0.70710678118654752, 0, -0.14142135623730950]",
     kNoMin, kNoMax, 4, nullptr, "light plane s1 [a, b, c, d]: a x + b y + c z + d = 0 in camera coordinates (m)"},
    {"plane_2", ParamType::kRealVector, "", "[0.70710678118654752, 0.70710678118654752, 0, -0.14142135623730950]",
     kNoMin, kNoMax, 4, nullptr, "light plane s2 [a, b, c, d] in camera coordinates (m)"},
    {"C_cb", ParamType::kRealVector, "", "[0, -1, 0, -1, 0, 0, 0, 0, -1]", -1, 1, 9, nullptr,
     "camera-to-body rotation, row-major; its columns are x_c, y_c, z_c in body (FLU) axes"},
    {"lever_arm", ParamType::kRealVector, "m", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr,
     "camera centre in body axes"},
    {"gate_min_b", ParamType::kReal, "px", "150", 0, kNoMax, 0, nullptr, "minimum image distance |p1 - p2|"},
    {"gate_min_h", ParamType::kReal, "px", "60", 0, kNoMax, 0, nullptr,
     "minimum image distance of p0 from the segment line"},
    {"gate_margin", ParamType::kReal, "px", "1", 0, kNoMax, 0, nullptr,
     "every feature at least this far inside the image"},
    {"gate_min_angle", ParamType::kReal, "deg", "15", 0, 90, 0, nullptr,
     "minimum image angle between the segment and each laser line"},
    {"gate_max_tilt", ParamType::kReal, "deg", "45", 0, 90, 0, nullptr,
     "largest angle between the optical axis and the floor normal (Z_o . z_c > cos of it)",
     kMinExclusive | kMaxExclusive},
};

/// The sensor as mounted, for the nodes that make data (cross_light_simulator, cross_light_renderer) only: the real
/// camera-and-projector head may sit rotated against the C_cb the solver and the models are configured with. Nothing
/// downstream knows it; it passes into the measured attitude as a constant bias (a calibration error).
inline constexpr ParamSpec kMountingErrorParams[] = {
    {"mounting_error", ParamType::kRealVector, "deg", "[0, 0, 0]", -30, 30, 3, nullptr,
     "rotation vector, in body axes, of the real sensor head against C_cb (C_cb_real = Exp(e) C_cb); "
     "unknown to the solver and models"},
};
/// Applies kMountingErrorParams to a built sensor (C_cb, C_bc and the lever arm in camera axes).
void apply_mounting_error(const Params& params, SensorConfig& sensor);

/// A constant-size concatenation of ParamSpec lists (a node's parameters: the sensor's, then shared groups such as
/// the floor pattern's or the exposure clock's, then its own).
template <std::size_t N>
struct ParamList {
  ParamSpec items[N];
};
template <std::size_t N, std::size_t M>
constexpr void append_params(ParamList<N>& out, std::size_t& k, const ParamSpec (&list)[M]) {
  for (std::size_t i = 0; i < M; ++i) out.items[k++] = list[i];
}
template <std::size_t... Ns>
constexpr ParamList<(Ns + ...)> concat_params(const ParamSpec (&... lists)[Ns]) {
  ParamList<(Ns + ...)> out{};
  std::size_t k = 0;
  (append_params(out, k, lists), ...);
  return out;
}

// ---- small camera helpers (inline: used per feature in the hot path) ----

/// Eq 2: the ray of pixel p, r = K^-1 [u, v, 1]^T (z component 1).
inline Vec3 pixel_ray(const CameraIntrinsics& k, const Vec2& p) {
  return {(p.x() - k.u0) / k.fx, (p.y() - k.v0) / k.fy, 1.0};
}

/// Least downward slope (-dir_w.z() per unit of the ray parameter) of a ray that floor_cut() takes to the floor: a
/// flatter one would meet it more than 1e9 heights away. The callers' rays are pixel rays (|r| >= 1) or unit vectors.
inline constexpr double kMinFloorDescent = 1e-9;

/// The ray/floor cut, world ENU metres: the t > 0 that puts origin_w + t dir_w on the floor z_w = 0. False when the
/// ray does not go down (dir_w.z() >= -kMinFloorDescent) or its origin is not above the floor. The one place this
/// is computed: the forward model (laser axis, tracked node), the renderer (image footprint) and the floor models
/// (node, feature and cross-centre rays) all call it, directly or through floor_point() / pixel_floor_point().
inline bool floor_cut(const Vec3& origin_w, const Vec3& dir_w, double& t) {
  if (!(dir_w.z() < -kMinFloorDescent) || !(origin_w.z() > 0.0)) return false;
  t = -origin_w.z() / dir_w.z();
  return true;
}

/// floor_cut()'s point origin_w + t dir_w (world ENU, m; its z is 0 up to rounding).
inline bool floor_point(const Vec3& origin_w, const Vec3& dir_w, Vec3& X_w) {
  double t = 0.0;
  if (!floor_cut(origin_w, dir_w, t)) return false;
  X_w = origin_w + t * dir_w;
  return true;
}

/// Where the ray of pixel p (eq 2) of a camera at p_w (world ENU, m) with attitude C_cw (camera -> world) meets the
/// floor; false as floor_cut().
inline bool pixel_floor_point(const CameraIntrinsics& k, const Mat3& C_cw, const Vec3& p_w, const Vec2& p, Vec3& X_w) {
  return floor_point(p_w, C_cw * pixel_ray(k, p), X_w);
}

/// Eq 1: the pixel of camera point P (P.z() must be > 0).
inline Vec2 project(const CameraIntrinsics& k, const Vec3& P) {
  return {k.fx * P.x() / P.z() + k.u0, k.fy * P.y() / P.z() + k.v0};
}

/// Intersects the parameter interval lo <= t <= hi with the half-line alpha + beta t >= 0 (an empty result has
/// lo > hi). Used to clip floor lines to the image, the camera's front and the projector's front.
inline void clip_interval(double alpha, double beta, double& lo, double& hi) {
  if (std::abs(beta) < 1e-15) {
    if (alpha < 0.0) {
      lo = 1.0;
      hi = 0.0;
    }
    return;
  }
  const double t = -alpha / beta;
  if (beta > 0.0) lo = std::max(lo, t);
  else hi = std::min(hi, t);
}

/// True when p lies at least `margin` px inside [0, width-1] x [0, height-1].
inline bool inside_image(const CameraIntrinsics& k, const Vec2& p, double margin) {
  return p.x() >= margin && p.x() <= k.width - 1 - margin && p.y() >= margin && p.y() <= k.height - 1 - margin;
}

/// Why a set of four feature pixels fails the image gates of §2.6 (kOk when it passes).
enum class ImageGate { kOk, kOutsideImage, kSmallBaseline, kSmallHeight, kLineAngle };

/// The §2.6 image gates on pixels p0 (cross centre), p1, p2 (laser/segment intersections) and the node pixel.
ImageGate check_image_gates(const SensorConfig& sensor, const Vec2& p0, const Vec2& p1, const Vec2& p2,
                            const Vec2& node);

}  // namespace slvnav::cross_light
