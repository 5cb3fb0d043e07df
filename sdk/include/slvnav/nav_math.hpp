// slvnav SDK: rotation and frame helpers shared by the engine and every plugin.
//
// Conventions (docs/math.md §0), used everywhere in slvnav:
//  * C_xy maps coordinates from frame x to frame y: v^y = C_xy * v^x.
//  * World w: Earth-fixed local East-North-Up. Body b: x forward, y left, z up (FLU).
//  * Attitude as ZYX Euler angles: C_bw = Rz(yaw) * Ry(pitch) * Rx(roll). With FLU a positive pitch is nose-down.
//  * Quaternions, where used, are Eigen's (Hamilton); q_bw is the quaternion whose rotation matrix is C_bw.
//  * skew(a) * b = a x b. so3_exp / so3_log map rotation vectors (rad) to DCMs and back.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace slvnav {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

/// Skew-symmetric matrix [a x], so that skew(a) * b == a.cross(b).
inline Mat3 skew(const Vec3& a) {
  Mat3 m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}

/// SO(3) exponential: rotation vector (rad) -> DCM (Rodrigues, with a series near zero).
inline Mat3 so3_exp(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const Mat3 k = skew(phi);
  double a, b;
  if (theta2 < 1e-12) {
    a = 1.0 - theta2 / 6.0;
    b = 0.5 - theta2 / 24.0;
  } else {
    const double theta = std::sqrt(theta2);
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  return Mat3::Identity() + a * k + b * k * k;
}

/// SO(3) logarithm: DCM -> rotation vector (rad), |result| in [0, pi]. Uses the quaternion route, which stays
/// accurate near 0 and near pi where the trace formula loses digits.
inline Vec3 so3_log(const Mat3& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest rotation
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // small angle: Log ~ 2 * vec(q)
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

inline Mat3 rot_x(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}
inline Mat3 rot_y(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}
inline Mat3 rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

/// C_bw from ZYX Euler angles (rad): Rz(yaw) * Ry(pitch) * Rx(roll).
inline Mat3 dcm_from_euler(double roll, double pitch, double yaw) {
  return rot_z(yaw) * rot_y(pitch) * rot_x(roll);
}

/// ZYX Euler angles (roll, pitch, yaw) in rad from C_bw; yaw and roll in (-pi, pi], pitch in [-pi/2, pi/2].
inline Vec3 euler_from_dcm(const Mat3& C_bw) {
  const double pitch = std::asin(std::clamp(-C_bw(2, 0), -1.0, 1.0));
  const double roll = std::atan2(C_bw(2, 1), C_bw(2, 2));
  const double yaw = std::atan2(C_bw(1, 0), C_bw(0, 0));
  return {roll, pitch, yaw};
}

/// Wraps an angle (rad) to (-pi, pi].
inline double wrap_pi(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

/// Projects a nearly orthonormal matrix back onto SO(3) (used after long integrations).
inline Mat3 orthonormalize(const Mat3& C) {
  Eigen::Quaterniond q(C);
  q.normalize();
  return q.toRotationMatrix();
}

/// Geodesic interpolation between two DCMs: s = 0 gives A, s = 1 gives B.
inline Mat3 interpolate_rotation(const Mat3& A, const Mat3& B, double s) {
  return A * so3_exp(s * so3_log(A.transpose() * B));
}

}  // namespace slvnav
