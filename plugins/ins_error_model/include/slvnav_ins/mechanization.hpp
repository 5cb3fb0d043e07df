// Strapdown mechanization in the Earth-fixed local ENU world frame (docs/math.md §0, §4).
//
//   dC_bw/dt = C_bw [omega_ib^b x] - [omega_ie^w x] C_bw
//   dv_w/dt  = C_bw f^b - 2 omega_ie^w x v_w + g_w(z)
//   dp_w/dt  = v_w
//
// Called by InsErrorModel::propagate() once per IMU interval [a.t, b.t]; the readings a and b are taken as the
// ends of a linearly varying rate and specific force (the engine's own interpolation model), bias-compensated with
// NavState::bias_gyro / bias_accel. Scheme (local errors for smooth inputs):
//   * attitude: C(t+T) = Exp(-omega_ie T) C(t) Exp(theta), exact split of the two rotations (omega_ie is constant);
//     theta = (w_a + w_b) T/2 + (w_a x w_b) T^2/12, the rotation vector of a linearly varying rate to third order
//     (integrated Bortz equation; the cross term is the coning correction).
//   * velocity: Simpson's rule on C(s) f(s) with the attitude at the midpoint (same formula at T/2): O(T^5);
//     gravity at the midpoint height; Coriolis by Simpson with a midpoint velocity from the quadratic through
//     the three C f values and a predicted end velocity: O(T^4) (terms in omega_ie^2 T^3 aside).
//   * position: trapezoid with the Euler-Maclaurin end correction -T^2/12 (a(t+T) - a(t)): O(T^5).
// Measured globally fourth order in T on the engine's (linear) input model (tests/ins halves the step: errors
// fall 16x). On real, smoothly varying rates the linear input model itself limits the result to second order.
#pragma once

#include <slvnav/earth_model.hpp>
#include <slvnav/nav_state.hpp>

namespace slvnav::ins {

/// The Earth model a mechanization uses; must agree with the IMU simulator's (docs/math.md §4 consistency rule).
struct MechanizationConfig {
  Vec3 omega_ie_w = Vec3::Zero();  ///< Earth rate in world ENU, rad/s; zero when earth rate is off
  bool normal_gravity = true;      ///< true: earth::gravity_enu(latitude, reference_height + z); false: constant
  double latitude = 20.0 * kDegToRad;  ///< rad
  double reference_height = 10.0;      ///< ellipsoid height of the world origin, m
  double gravity_constant = 9.80665;   ///< m/s^2, used when normal_gravity is false
  /// Unit up direction (-g) in world axes: z_w unless the world frame is not levelled (a motion-capture room).
  Vec3 up_w = Vec3::UnitZ();

  /// Gravity vector in world ENU at world height z (m above the origin), m/s^2.
  Vec3 gravity_w(double z) const {
    const double g = normal_gravity ? earth::normal_gravity(latitude, reference_height + z) : gravity_constant;
    return -g * up_w;
  }
  /// d g_z / d z of the model, 1/s^2.
  double gravity_gradient() const { return normal_gravity ? earth::kFreeAirGradient : 0.0; }
};

/// What one step hands to the error model: the linearisation point at the step's start, midpoint and end (F at
/// the midpoint, its change over the step for the Magnus correction; the paper's Q_d evaluates F(t_k) at the end).
struct StepLinearization {
  double dt = 0.0;                  ///< s
  Mat3 C_bw_start = Mat3::Identity();
  Vec3 f_w_start = Vec3::Zero();    ///< C_bw f^b at the start, bias-compensated, m/s^2
  Mat3 C_bw_mid = Mat3::Identity();
  Vec3 f_w_mid = Vec3::Zero();      ///< C_bw f^b at the midpoint, bias-compensated, m/s^2
  Mat3 C_bw_end = Mat3::Identity();
  Vec3 f_w_end = Vec3::Zero();
};

/// The Earth's rotation over a step and its half, Exp(-omega_ie T) and Exp(-omega_ie T/2): the same for every step
/// of one length, so a propagator keeps the last length's (the IMU's rate, most steps) instead of two SO(3)
/// exponentials per step. The matrices are those strapdown_step would compute, bit for bit.
struct EarthRotationCache {
  double T = -1.0;  ///< s; no step is negative, so the empty cache never matches
  Mat3 full = Mat3::Identity(), half = Mat3::Identity();
};

/// Advances x from a.t to b.t (b.t > a.t) in place and fills `lin`. Does not touch x.bias_*; no allocation.
/// `earth` (optional): the Earth-rotation matrices of the last step length, reused when this step has that length.
void strapdown_step(const MechanizationConfig& config, const ImuSample& a, const ImuSample& b, NavState& x,
                    StepLinearization& lin, EarthRotationCache* earth = nullptr);

}  // namespace slvnav::ins
