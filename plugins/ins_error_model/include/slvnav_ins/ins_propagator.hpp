// InsErrorModel: the `ins_error_model` propagator (role Propagator, sdk plugin.hpp).
//
// The engine calls, for one method: configure(params) -> start(context) -> initialize(x0) -> { propagate(a, b)
// per IMU interval ... take_transition() before each filter time update, correct(dx) after an accepted update }
// -> stop(). One thread at a time. Frames: world Earth-fixed ENU, body FLU (docs/math.md §0); all values SI.
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav_ins/mechanization.hpp>
#include <slvnav_ins/transition_accumulator.hpp>

namespace slvnav::ins {

/// The propagator's configuration in SI, as read from its parameters (see kInsErrorModelParams). The values must
/// satisfy that declaration (the engine checks YAML against it); configure(const InsConfig&) trusts them.
struct InsConfig {
  double latitude = 20.0 * kDegToRad;  ///< rad
  double longitude = 110.0 * kDegToRad;  ///< rad, informative only (ENU is local)
  double reference_height = 10.0;      ///< m
  bool earth_rate = true;
  bool normal_gravity = true;
  double gravity_constant = 9.80665;   ///< m/s^2
  Vec2 gravity_tilt = Vec2::Zero();      ///< rad: up (-g) leans from z_w by these angles towards +x_w, +y_w
  bool gravity_height_coupling = false;  ///< add d g_z/d z to F (the paper omits it)
  double gyro_arw = 0.05 * kDegToRad / 60.0;       ///< rad/sqrt(s)
  double gyro_bias_sigma = kDegToRad / 3600.0;     ///< rad/s, P0 of eps_b
  double gyro_markov_sigma = kDegToRad / 3600.0;   ///< rad/s, steady state and P0 of eps_r
  double gyro_markov_tau = 300.0;                  ///< s
  double accel_markov_sigma = 9.80665e-3;          ///< m/s^2 (1 mg), steady state and P0 of nabla
  double accel_markov_tau = 300.0;                 ///< s
  double accel_white = 0.0;                        ///< m/s^2/sqrt(Hz)
  QdMethod qd_method = QdMethod::kVanLoan;
  double linearization_interval = 0.0;   ///< s; 0 = linearise every IMU step (transition_accumulator.hpp)
  Vec3 initial_attitude_sigma = Vec3(0.1, 0.1, 0.5) * kDegToRad;  ///< rad, phi (world E, N, U)
  double initial_velocity_sigma = 0.05;  ///< m/s
  double initial_position_sigma = 0.1;   ///< m
  int orthonormalize_every = 100;        ///< steps between re-orthonormalisations of C_bw

  MechanizationConfig mechanization() const;
  ErrorModelParams error_model() const;
};

/// Reads an InsConfig from engine-validated SI parameters (names as in kInsErrorModelParams).
InsConfig read_config(const Params& params);

class InsErrorModel final : public Propagator {
 public:
  Status configure(const Params& params) override;
  /// Direct configuration, for tests and hosts that embed the class.
  Status configure(const InsConfig& config);
  Status start(const RunContext& context) override;
  void stop() override;

  Status initialize(const NavState& x0) override;
  void propagate(const ImuSample& a, const ImuSample& b) override;
  ErrorTransition take_transition() override;
  const NavState& state() const override { return state_; }
  void correct(const ErrorVector& dx) override;
  ErrorMatrix initial_covariance() const override;

  const InsConfig& config() const { return config_; }
  /// The accumulation in progress (not reset), for tests.
  ErrorTransition peek_transition() const { return accumulator_.peek(); }

 private:
  InsConfig config_;
  MechanizationConfig mech_;
  EarthRotationCache earth_rotation_;  ///< the last step length's Earth rotation (reset by configure)
  TransitionAccumulator accumulator_;
  NavState state_;
  Reporter* reporter_ = nullptr;
  int steps_since_orthonormalize_ = 0;
  bool accumulate_ = true;  ///< RunContext::transitions_used: skip the error-state accumulation when nobody takes it
};

}  // namespace slvnav::ins
