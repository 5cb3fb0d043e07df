// slvnav SDK: the Earth model shared by simulators and mechanizations, so that a simulated IMU and the INS that
// integrates it agree exactly (docs/math.md §4: "all include Earth rate, or all omit it").
//
// World frame: Earth-fixed local ENU at a reference latitude. Heights are metres above the reference point's
// ellipsoid height; gravity is evaluated there with a free-air correction.
#pragma once

#include <slvnav/nav_math.hpp>

#include <limits>

namespace slvnav::earth {

inline constexpr double kRotationRate = 7.292115e-5;  ///< WGS-84 Earth rotation rate, rad/s
inline constexpr double kSemiMajor = 6378137.0;       ///< WGS-84 a, m
inline constexpr double kEccentricity2 = 6.69437999014e-3;
inline constexpr double kStandardGravity = 9.80665;  ///< 1 g, m/s^2 (unit conversions of mg, ug)
inline constexpr double kFreeAirGradient = 3.086e-6;  ///< decrease of gravity with height, (m/s^2)/m

/// Earth rotation expressed in local ENU at latitude `lat` (rad): Omega * [0, cos L, sin L].
inline Vec3 rotation_rate_enu(double lat) {
  return {0.0, kRotationRate * std::cos(lat), kRotationRate * std::sin(lat)};
}

/// WGS-84 normal gravity magnitude (Somigliana) on the ellipsoid at latitude `lat` (rad), m/s^2: normal_gravity's
/// part that depends on the latitude only.
inline double ellipsoid_gravity(double lat) {
  const double s2 = std::sin(lat) * std::sin(lat);
  return 9.7803253359 * (1.0 + 0.00193185265241 * s2) / std::sqrt(1.0 - kEccentricity2 * s2);
}

/// WGS-84 normal gravity magnitude (Somigliana) at latitude `lat` (rad) and ellipsoid height `h` (m), with the
/// first-order free-air correction: ellipsoid_gravity(lat) - kFreeAirGradient h. About 9.7863 m/s^2 at 20 deg N, 0 m.
/// Callers ask at one latitude many times (the mechanization at every IMU step, the simulator at every truth
/// sample and flyability check), so the latitude's part is kept per thread for the last latitude asked: the same
/// bits, without its two sines, square root and division each time.
inline double normal_gravity(double lat, double h) {
  thread_local double last_lat = std::numeric_limits<double>::quiet_NaN();  // NaN: never equal, computed afresh
  thread_local double last_g = 0.0;
  if (!(lat == last_lat)) {
    last_g = ellipsoid_gravity(lat);
    last_lat = lat;
  }
  return last_g - kFreeAirGradient * h;
}

/// Gravity vector in ENU (pointing down), m/s^2.
inline Vec3 gravity_enu(double lat, double h) { return {0.0, 0.0, -normal_gravity(lat, h)}; }

}  // namespace slvnav::earth
