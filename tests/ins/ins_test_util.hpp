// Test helpers for the ins_error_model tests: an independent matrix exponential, an analytic trajectory with its
// exact IMU readings, and a reader for the printed digits of docs/math.md's test vectors.
#pragma once

#include <slvnav/earth_model.hpp>
#include <slvnav/nav_state.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

namespace slvnav::ins::test {

/// exp(A) by scaling and squaring with a degree-24 Taylor polynomial (independent of Eigen's Pade code).
template <typename Derived>
typename Derived::PlainObject expm_taylor(const Eigen::MatrixBase<Derived>& A) {
  using M = typename Derived::PlainObject;
  const double norm = A.cwiseAbs().rowwise().sum().maxCoeff();
  int s = 0;
  if (norm > 0.05) s = static_cast<int>(std::ceil(std::log2(norm / 0.05)));
  const M X = A / std::ldexp(1.0, s);
  M term = M::Identity(A.rows(), A.cols());
  M sum = term;
  for (int k = 1; k <= 24; ++k) {
    term = (term * X / static_cast<double>(k)).eval();
    sum += term;
  }
  for (int i = 0; i < s; ++i) sum = (sum * sum).eval();
  return sum;
}

/// Half a unit in the last printed digit of a number written as in docs/math.md ("0.978000137", "-3.556e-6").
inline double half_last_digit(const std::string& printed) {
  const auto e = printed.find_first_of("eE");
  const std::string mantissa = printed.substr(0, e);
  const int exponent = e == std::string::npos ? 0 : std::atoi(printed.c_str() + e + 1);
  const auto dot = mantissa.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mantissa.size() - dot - 1);
  return 0.5 * std::pow(10.0, exponent - decimals);
}

/// Expects `value` to round to the printed number: |value - printed| <= half a unit of its last digit
/// (plus 1 % of that unit for the printed value's own binary representation).
inline void expect_printed(double value, const std::string& printed, const std::string& what) {
  const double expected = std::strtod(printed.c_str(), nullptr);
  EXPECT_LE(std::abs(value - expected), 1.01 * half_last_digit(printed))
      << what << ": got " << value << ", docs/math.md prints " << printed;
}

/// A smooth manoeuvring trajectory in Earth-fixed ENU, with its exact body rates and specific force.
struct AnalyticTrajectory {
  Vec3 omega_ie_w = Vec3::Zero();  ///< Earth rate the IMU senses (zero: non-rotating Earth)
  double latitude = 20.0 * kDegToRad;
  double reference_height = 10.0;

  Vec3 euler(double t) const {  // roll, pitch, yaw
    return {0.2 * std::sin(0.8 * t), 0.15 * std::sin(0.5 * t + 0.3), 0.4 * t + 0.3 * std::sin(0.2 * t)};
  }
  Vec3 euler_rate(double t) const {
    return {0.16 * std::cos(0.8 * t), 0.075 * std::cos(0.5 * t + 0.3), 0.4 + 0.06 * std::cos(0.2 * t)};
  }
  Mat3 C_bw(double t) const {
    const Vec3 e = euler(t);
    return dcm_from_euler(e[0], e[1], e[2]);
  }
  Vec3 p_w(double t) const {
    return {2.0 * std::sin(0.3 * t), 1.5 * std::cos(0.25 * t) - 1.5, 2.0 + 0.5 * std::sin(0.4 * t)};
  }
  Vec3 v_w(double t) const {
    return {0.6 * std::cos(0.3 * t), -0.375 * std::sin(0.25 * t), 0.2 * std::cos(0.4 * t)};
  }
  Vec3 a_w(double t) const {
    return {-0.18 * std::sin(0.3 * t), -0.09375 * std::cos(0.25 * t), -0.08 * std::sin(0.4 * t)};
  }
  /// omega_wb^b for C_bw = Rz(yaw) Ry(pitch) Rx(roll).
  Vec3 omega_wb_b(double t) const {
    const Vec3 e = euler(t), r = euler_rate(t);
    const double sr = std::sin(e[0]), cr = std::cos(e[0]), sp = std::sin(e[1]), cp = std::cos(e[1]);
    return {r[0] - r[2] * sp, r[1] * cr + r[2] * cp * sr, -r[1] * sr + r[2] * cp * cr};
  }
  Vec3 gravity_w(double z) const { return earth::gravity_enu(latitude, reference_height + z); }

  NavState state(double t) const {
    NavState x;
    x.t = from_seconds(t);
    x.C_bw = C_bw(t);
    x.v_w = v_w(t);
    x.p_w = p_w(t);
    return x;
  }
  /// What an error-free IMU on this trajectory reads at t.
  ImuSample imu(double t) const {
    const Mat3 C_wb = C_bw(t).transpose();
    ImuSample s;
    s.t = from_seconds(t);
    s.gyro = omega_wb_b(t) + C_wb * omega_ie_w;
    s.accel = C_wb * (a_w(t) + 2.0 * omega_ie_w.cross(v_w(t)) - gravity_w(p_w(t).z()));
    return s;
  }
};

/// An arbitrary smooth IMU input (not tied to a trajectory) with manoeuvre-sized rates and accelerations.
inline ImuSample manoeuvre_imu(double t) {
  ImuSample s;
  s.t = from_seconds(t);
  s.gyro = Vec3(0.3 * std::sin(1.1 * t), 0.2 * std::cos(0.7 * t), 0.1 + 0.5 * std::sin(0.3 * t));
  s.accel = Vec3(0.8 * std::sin(0.9 * t), -0.5 + 0.3 * std::cos(1.3 * t), 9.8 + 0.4 * std::sin(0.5 * t));
  return s;
}

}  // namespace slvnav::ins::test
