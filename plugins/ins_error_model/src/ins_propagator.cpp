#include <slvnav_ins/ins_propagator.hpp>
#include <slvnav_ins/params.hpp>

#include <cmath>
#include <string>

namespace slvnav::ins {

// The declared choice words and the enums they become.
static_assert(choice_index(kQdMethodChoices, "van_loan") == static_cast<int>(QdMethod::kVanLoan));
static_assert(choice_index(kQdMethodChoices, "paper") == static_cast<int>(QdMethod::kPaper));
static_assert(choice_index(kGravityChoices, "normal") == 0 && choice_index(kGravityChoices, "constant") == 1);

MechanizationConfig InsConfig::mechanization() const {
  MechanizationConfig m;
  m.omega_ie_w = earth_rate ? earth::rotation_rate_enu(latitude) : Vec3::Zero();
  m.normal_gravity = normal_gravity;
  m.latitude = latitude;
  m.reference_height = reference_height;
  m.gravity_constant = gravity_constant;
  m.up_w = Vec3(std::tan(gravity_tilt.x()), std::tan(gravity_tilt.y()), 1.0).normalized();
  return m;
}

ErrorModelParams InsConfig::error_model() const {
  ErrorModelParams p;
  p.omega_ie_w = earth_rate ? earth::rotation_rate_enu(latitude) : Vec3::Zero();
  p.tau_g = gyro_markov_tau;
  p.tau_a = accel_markov_tau;
  p.gravity_gradient = gravity_height_coupling ? mechanization().gravity_gradient() : 0.0;
  p.q_g = gyro_arw * gyro_arw;                                              // docs/math.md §4 PSDs
  p.q_r = 2.0 * gyro_markov_sigma * gyro_markov_sigma / gyro_markov_tau;
  p.q_a = 2.0 * accel_markov_sigma * accel_markov_sigma / accel_markov_tau;
  p.q_va = accel_white * accel_white;
  return p;
}

InsConfig read_config(const Params& params) {
  const auto vec = [&](const char* name) -> const std::vector<double>& { return params.reals(name); };
  InsConfig c;
  c.latitude = params.real("latitude");
  c.longitude = params.real("longitude");
  c.reference_height = params.real("reference_height");
  c.earth_rate = params.boolean("earth_rate");
  c.normal_gravity = params.choice<int>("gravity") == choice_index(kGravityChoices, "normal");
  c.gravity_constant = params.real("gravity_constant");
  c.gravity_tilt = Vec2(vec("gravity_tilt")[0], vec("gravity_tilt")[1]);
  c.gravity_height_coupling = params.boolean("gravity_height_coupling");
  c.gyro_arw = params.real("gyro_arw");
  c.gyro_bias_sigma = params.real("gyro_bias_sigma");
  c.gyro_markov_sigma = params.real("gyro_markov_sigma");
  c.gyro_markov_tau = params.real("gyro_markov_tau");
  c.accel_markov_sigma = params.real("accel_markov_sigma");
  c.accel_markov_tau = params.real("accel_markov_tau");
  c.accel_white = params.real("accel_white");
  c.qd_method = params.choice<QdMethod>("qd_method");
  c.linearization_interval = params.real("linearization_interval");
  const std::vector<double>& att = vec("initial_attitude_sigma");
  c.initial_attitude_sigma = Vec3(att[0], att[1], att[2]);
  c.initial_velocity_sigma = params.real("initial_velocity_sigma");
  c.initial_position_sigma = params.real("initial_position_sigma");
  c.orthonormalize_every = static_cast<int>(params.integer("orthonormalize_every"));
  return c;
}

Status InsErrorModel::configure(const Params& params) { return configure(read_config(params)); }

Status InsErrorModel::configure(const InsConfig& config) {
  config_ = config;
  mech_ = config.mechanization();
  earth_rotation_ = EarthRotationCache{};
  accumulator_.configure(config.error_model(), config.qd_method, config.linearization_interval);
  return Status::ok();
}

Status InsErrorModel::start(const RunContext& context) {
  reporter_ = context.reporter;
  accumulate_ = context.transitions_used;
  return Status::ok();
}

void InsErrorModel::stop() { reporter_ = nullptr; }

Status InsErrorModel::initialize(const NavState& x0) {
  if (!x0.C_bw.allFinite() || !x0.v_w.allFinite() || !x0.p_w.allFinite() || !x0.bias_gyro.allFinite() ||
      !x0.bias_accel.allFinite())
    return Status::error("ins_error_model: initial state is not finite");
  state_ = x0;
  state_.C_bw = orthonormalize(x0.C_bw);
  accumulator_.reset(x0.t);
  steps_since_orthonormalize_ = 0;
  return Status::ok();
}

void InsErrorModel::propagate(const ImuSample& a, const ImuSample& b) {
  if (b.t <= a.t) {
    if (reporter_ != nullptr) reporter_->count("imu_interval_not_positive");
    return;
  }
  if (a.t != state_.t && reporter_ != nullptr) reporter_->count("imu_interval_start_mismatch");
  StepLinearization lin;
  strapdown_step(mech_, a, b, state_, lin, &earth_rotation_);
  if (accumulate_) accumulator_.add_step(lin, b.t);  // nearly all of the step: 2.4 us with it, 0.16 us without
  // The attitude update multiplies exact rotations, so only rounding drifts from SO(3); a periodic projection
  // keeps it at machine precision without paying for it every step.
  if (++steps_since_orthonormalize_ >= config_.orthonormalize_every) {
    state_.C_bw = orthonormalize(state_.C_bw);
    steps_since_orthonormalize_ = 0;
  }
}

ErrorTransition InsErrorModel::take_transition() {
  ErrorTransition out = accumulator_.take();
  if (out.t_to != state_.t) {
    // initialize() without steps: the accumulation's times are already state_.t.
    out.t_to = state_.t;
  }
  return out;
}

void InsErrorModel::correct(const ErrorVector& dx) {
  // nav_state.hpp / docs/math.md §4: C_bw_est = (I + [phi x]) C_bw_true, so the truth is Exp(-phi) C_bw_est; dv, dP are
  // estimate minus truth. The bias states are the sensor's residual bias (reading minus truth after the current
  // compensation), so the compensation, which is subtracted from the reading, grows by the estimate.
  state_.C_bw = so3_exp(-dx.segment<3>(err::kAtt)) * state_.C_bw;
  state_.v_w -= dx.segment<3>(err::kVel);
  state_.p_w -= dx.segment<3>(err::kPos);
  state_.bias_gyro += dx.segment<3>(err::kGyroBias) + dx.segment<3>(err::kGyroMarkov);
  state_.bias_accel += dx.segment<3>(err::kAccelMarkov);
}

ErrorMatrix InsErrorModel::initial_covariance() const {
  ErrorVector sigma;
  sigma.segment<3>(err::kAtt) = config_.initial_attitude_sigma;
  sigma.segment<3>(err::kVel).setConstant(config_.initial_velocity_sigma);
  sigma.segment<3>(err::kPos).setConstant(config_.initial_position_sigma);
  sigma.segment<3>(err::kGyroBias).setConstant(config_.gyro_bias_sigma);
  sigma.segment<3>(err::kGyroMarkov).setConstant(config_.gyro_markov_sigma);
  sigma.segment<3>(err::kAccelMarkov).setConstant(config_.accel_markov_sigma);
  return sigma.cwiseProduct(sigma).asDiagonal();
}

}  // namespace slvnav::ins
