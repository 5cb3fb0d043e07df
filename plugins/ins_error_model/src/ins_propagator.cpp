#include <slvnav_ins/ins_propagator.hpp>

#include <cmath>
#include <string>

namespace slvnav::ins {
namespace {

Status missing(const std::string& key) { return Status::error("ins_error_model: parameter '" + key + "' has no value"); }

bool finite_nonnegative(double v) { return std::isfinite(v) && v >= 0.0; }

}  // namespace

Status InsConfig::validate() const {
  if (!std::isfinite(latitude) || std::abs(latitude) > 0.5 * kPi + 1e-12)
    return Status::error("latitude_deg must lie in [-90, 90]");
  if (!std::isfinite(reference_height)) return Status::error("reference_height_m must be finite");
  if (!normal_gravity && !(gravity_constant > 0.0 && std::isfinite(gravity_constant)))
    return Status::error("gravity_constant_m_s2 must be > 0 when gravity = constant");
  if (!gravity_tilt.allFinite() || gravity_tilt.cwiseAbs().maxCoeff() > 5.0 * kDegToRad)
    return Status::error("gravity_tilt_deg entries must lie in [-5, 5]");
  if (gravity_height_coupling && !normal_gravity)
    return Status::error(
        "gravity_height_coupling = true needs gravity = normal (constant gravity has no height gradient)");
  if (!(gyro_markov_tau > 0.0 && std::isfinite(gyro_markov_tau))) return Status::error("gyro_markov_tau_s must be > 0");
  if (!(accel_markov_tau > 0.0 && std::isfinite(accel_markov_tau)))
    return Status::error("accel_markov_tau_s must be > 0");
  if (!finite_nonnegative(gyro_arw)) return Status::error("gyro_arw_deg_sqrt_h must be >= 0");
  if (!finite_nonnegative(gyro_bias_sigma)) return Status::error("gyro_bias_sigma_deg_h must be >= 0");
  if (!finite_nonnegative(gyro_markov_sigma)) return Status::error("gyro_markov_sigma_deg_h must be >= 0");
  if (!finite_nonnegative(accel_markov_sigma)) return Status::error("accel_markov_sigma_mg must be >= 0");
  if (!finite_nonnegative(accel_white)) return Status::error("accel_white_ug_sqrt_hz must be >= 0");
  for (int i = 0; i < 3; ++i)
    if (!finite_nonnegative(initial_attitude_sigma[i]))
      return Status::error("initial_attitude_sigma_deg entries must be >= 0");
  if (!finite_nonnegative(initial_velocity_sigma)) return Status::error("initial_velocity_sigma_m_s must be >= 0");
  if (!finite_nonnegative(initial_position_sigma)) return Status::error("initial_position_sigma_m must be >= 0");
  if (orthonormalize_every < 1) return Status::error("orthonormalize_every must be >= 1");
  return Status::ok();
}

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
  p.q_g = gyro_arw * gyro_arw;                                              // math.md §4 PSDs
  p.q_r = 2.0 * gyro_markov_sigma * gyro_markov_sigma / gyro_markov_tau;
  p.q_a = 2.0 * accel_markov_sigma * accel_markov_sigma / accel_markov_tau;
  p.q_va = accel_white * accel_white;
  return p;
}

Status read_config(const Params& params, InsConfig& c) {
  const auto real = [&](const char* name, const char* key, double& out) -> Status {
    if (!params.has(name)) return missing(key);
    out = params.real(name);
    return Status::ok();
  };
  const auto flag = [&](const char* name, bool& out) -> Status {
    if (!params.has(name)) return missing(name);
    out = params.boolean(name);
    return Status::ok();
  };
  Status s;
  if (!(s = real("latitude", "latitude_deg", c.latitude))) return s;
  if (!(s = real("longitude", "longitude_deg", c.longitude))) return s;
  if (!(s = real("reference_height", "reference_height_m", c.reference_height))) return s;
  if (!(s = flag("earth_rate", c.earth_rate))) return s;
  if (!params.has("gravity")) return missing("gravity");
  const std::string& gravity = params.text("gravity");
  if (gravity != "normal" && gravity != "constant")
    return Status::error("gravity = '" + gravity + "'; expected normal or constant");
  c.normal_gravity = gravity == "normal";
  if (!(s = real("gravity_constant", "gravity_constant_m_s2", c.gravity_constant))) return s;
  if (!params.has("gravity_tilt")) return missing("gravity_tilt_deg");
  const std::vector<double>& tilt = params.reals("gravity_tilt");
  if (tilt.size() != 2) return Status::error("gravity_tilt_deg must have 2 entries, got " + std::to_string(tilt.size()));
  c.gravity_tilt = Vec2(tilt[0], tilt[1]);
  if (!(s = flag("gravity_height_coupling", c.gravity_height_coupling))) return s;
  if (!(s = real("gyro_arw", "gyro_arw_deg_sqrt_h", c.gyro_arw))) return s;
  if (!(s = real("gyro_bias_sigma", "gyro_bias_sigma_deg_h", c.gyro_bias_sigma))) return s;
  if (!(s = real("gyro_markov_sigma", "gyro_markov_sigma_deg_h", c.gyro_markov_sigma))) return s;
  if (!(s = real("gyro_markov_tau", "gyro_markov_tau_s", c.gyro_markov_tau))) return s;
  if (!(s = real("accel_markov_sigma", "accel_markov_sigma_mg", c.accel_markov_sigma))) return s;
  if (!(s = real("accel_markov_tau", "accel_markov_tau_s", c.accel_markov_tau))) return s;
  if (!(s = real("accel_white", "accel_white_ug_sqrt_hz", c.accel_white))) return s;
  if (!params.has("qd_method")) return missing("qd_method");
  const std::string& qd = params.text("qd_method");
  if (qd == "van_loan") c.qd_method = QdMethod::kVanLoan;
  else if (qd == "paper") c.qd_method = QdMethod::kPaper;
  else return Status::error("qd_method = '" + qd + "'; expected van_loan or paper");
  if (!params.has("initial_attitude_sigma")) return missing("initial_attitude_sigma_deg");
  const std::vector<double>& att = params.reals("initial_attitude_sigma");
  if (att.size() != 3)
    return Status::error("initial_attitude_sigma_deg must have 3 entries, got " + std::to_string(att.size()));
  c.initial_attitude_sigma = Vec3(att[0], att[1], att[2]);
  if (!(s = real("initial_velocity_sigma", "initial_velocity_sigma_m_s", c.initial_velocity_sigma))) return s;
  if (!(s = real("initial_position_sigma", "initial_position_sigma_m", c.initial_position_sigma))) return s;
  if (!params.has("orthonormalize_every")) return missing("orthonormalize_every");
  const std::int64_t every = params.integer("orthonormalize_every");
  if (every < 1 || every > 1000000000) return Status::error("orthonormalize_every must lie in [1, 1e9]");
  c.orthonormalize_every = static_cast<int>(every);
  return c.validate();
}

Status InsErrorModel::configure(const Params& params) {
  InsConfig c;
  Status s = read_config(params, c);
  if (!s) return s;
  return configure(c);
}

Status InsErrorModel::configure(const InsConfig& config) {
  Status s = config.validate();
  if (!s) return s;
  config_ = config;
  mech_ = config.mechanization();
  accumulator_.configure(config.error_model(), config.qd_method);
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
  strapdown_step(mech_, a, b, state_, lin);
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
  // nav_state.hpp / math.md §4: C_bw_est = (I + [phi x]) C_bw_true, so the truth is Exp(-phi) C_bw_est; dv, dP are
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
