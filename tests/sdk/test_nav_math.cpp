// Checks of the SDK's rotation helpers against independent formulas.
#include <slvnav/earth_model.hpp>
#include <slvnav/nav_math.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace slvnav {
namespace {

TEST(NavMath, SkewIsCrossProduct) {
  const Vec3 a(0.3, -1.2, 2.0), b(-0.7, 0.4, 1.1);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
}

TEST(NavMath, ExpMatchesAngleAxisAndLogInvertsIt) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    Vec3 axis(u(rng), u(rng), u(rng));
    axis.normalize();
    const double angle = 3.1 * std::abs(u(rng)) + (i < 10 ? 0.0 : 1e-9);  // includes near-zero and near-pi
    const Vec3 phi = angle * axis * (i % 10 == 0 ? 1e-9 : 1.0);
    const Mat3 expected = Eigen::AngleAxisd(phi.norm(), phi.norm() > 0 ? phi.normalized() : Vec3::UnitX()).toRotationMatrix();
    EXPECT_LT((so3_exp(phi) - expected).norm(), 1e-12);
    EXPECT_LT((so3_log(so3_exp(phi)) - phi).norm(), 1e-9 * std::max(1.0, phi.norm()));
  }
}

TEST(NavMath, EulerRoundTripAndConvention) {
  const Mat3 C = dcm_from_euler(-3.0 * kDegToRad, 4.0 * kDegToRad, 30.0 * kDegToRad);
  const Vec3 e = euler_from_dcm(C);
  EXPECT_NEAR(e.x(), -3.0 * kDegToRad, 1e-14);
  EXPECT_NEAR(e.y(), 4.0 * kDegToRad, 1e-14);
  EXPECT_NEAR(e.z(), 30.0 * kDegToRad, 1e-14);
  // Pure yaw of 90 deg maps body x (forward) to world y (north).
  EXPECT_LT((dcm_from_euler(0, 0, kPi / 2) * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-15);
}

TEST(NavMath, WrapPi) {
  EXPECT_NEAR(wrap_pi(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(wrap_pi(-3 * kPi / 2), kPi / 2, 1e-15);
  EXPECT_NEAR(wrap_pi(kPi), kPi, 1e-15);
  EXPECT_NEAR(wrap_pi(-kPi), kPi, 1e-15);
}

TEST(NavMath, InterpolateRotationEndsAndMidpoint) {
  const Mat3 A = dcm_from_euler(0.1, 0.2, 0.3), B = dcm_from_euler(0.15, 0.1, 0.9);
  EXPECT_LT((interpolate_rotation(A, B, 0.0) - A).norm(), 1e-14);
  EXPECT_LT((interpolate_rotation(A, B, 1.0) - B).norm(), 1e-12);
  const Mat3 M = interpolate_rotation(A, B, 0.5);
  EXPECT_NEAR(so3_log(A.transpose() * M).norm(), so3_log(M.transpose() * B).norm(), 1e-12);
}

TEST(EarthModel, MathSpecValuesAt20DegNorth) {
  const Vec3 w = earth::rotation_rate_enu(20.0 * kDegToRad);
  EXPECT_NEAR(w.y(), 6.8523e-5, 1e-9);  // docs/math.md §4
  EXPECT_NEAR(w.z(), 2.4941e-5, 1e-9);
  EXPECT_NEAR(earth::normal_gravity(20.0 * kDegToRad, 0.0), 9.7863, 1e-3);
  EXPECT_NEAR(earth::normal_gravity(0.0, 0.0), 9.7803253359, 1e-9);
}

TEST(EarthModel, NormalGravityKeepsTheLastLatitudeOnlyForThatLatitude) {
  // normal_gravity keeps the latitude's part of the last latitude asked: any other latitude (or a NaN) is computed
  // afresh, and every answer is the formula's, bit for bit, whatever was asked before it.
  const auto formula = [](double lat, double h) {
    const double s2 = std::sin(lat) * std::sin(lat);
    const double g0 = 9.7803253359 * (1.0 + 0.00193185265241 * s2) / std::sqrt(1.0 - earth::kEccentricity2 * s2);
    return g0 - earth::kFreeAirGradient * h;
  };
  const double a = 20.0 * kDegToRad, b = 47.3769 * kDegToRad;
  for (const auto& [lat, h] : std::vector<std::pair<double, double>>{
           {a, 10.0}, {a, 12.5}, {b, 450.0}, {a, 0.0}, {-a, 3.0}, {b, 451.0}, {0.0, 0.0}, {a, -2.0}}) {
    EXPECT_EQ(earth::normal_gravity(lat, h), formula(lat, h)) << lat << " " << h;
  }
  EXPECT_TRUE(std::isnan(earth::normal_gravity(std::numeric_limits<double>::quiet_NaN(), 0.0)));
  EXPECT_EQ(earth::normal_gravity(a, 1.0), formula(a, 1.0));
}

}  // namespace
}  // namespace slvnav
