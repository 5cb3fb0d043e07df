#include <slvnav_paper_sim/imu_simulator.hpp>

#include <cmath>
#include <string>
#include <variant>

namespace slvnav::paper_sim {

void ImuErrorModel::reset(const ImuErrorConfig& config, std::uint64_t seed) {
  config_ = config;
  NormalStream* streams[6] = {&gyro_bias_stream_,  &gyro_markov_stream_,  &gyro_white_stream_,
                              &accel_bias_stream_, &accel_markov_stream_, &accel_white_stream_};
  for (int i = 0; i < 6; ++i) streams[i]->reseed(stream_seed(seed, kStreamNames[i]));
  // Every stream is drawn whatever its sigma, so a sigma of 0 and a sigma of 1 consume the same numbers.
  gyro_bias_ = config_.gyro_bias_sigma * draw3(gyro_bias_stream_) + config_.gyro_bias_fixed;
  accel_bias_ = config_.accel_bias_sigma * draw3(accel_bias_stream_) + config_.accel_bias_fixed;
  // Stationary start: the Markov biases have their steady-state variance sigma^2 at t = 0 (as the INS's P0 assumes).
  gyro_markov_ = config_.gyro_markov_sigma * draw3(gyro_markov_stream_);
  accel_markov_ = config_.accel_markov_sigma * draw3(accel_markov_stream_);
  gyro_white_.setZero();
  accel_white_.setZero();
  first_ = true;
}

void ImuErrorModel::markov_step(Vec3& x, NormalStream& s, double sigma, double tau, double dt) {
  // Exact discretisation of dx/dt = -x / tau + w, stationary std sigma (docs/math.md §4, F_M of eq 25):
  // x_k+1 = e^{-dt/tau} x_k + sigma sqrt(1 - e^{-2 dt/tau}) w_k.
  const double phi = std::exp(-dt / tau);
  const double q = sigma * std::sqrt(-std::expm1(-2.0 * dt / tau));  // expm1 keeps digits when dt << tau
  x = phi * x + q * draw3(s);
}

void ImuErrorModel::step(double dt) {
  if (!first_) {
    markov_step(gyro_markov_, gyro_markov_stream_, config_.gyro_markov_sigma, config_.gyro_markov_tau, dt);
    markov_step(accel_markov_, accel_markov_stream_, config_.accel_markov_sigma, config_.accel_markov_tau, dt);
  }
  first_ = false;
  // White noise of PSD q averaged over dt has variance q / dt.
  const double inv_sqrt_dt = 1.0 / std::sqrt(dt);
  gyro_white_ = (config_.gyro_arw * inv_sqrt_dt) * draw3(gyro_white_stream_);
  accel_white_ = (config_.accel_white * inv_sqrt_dt) * draw3(accel_white_stream_);
}

Status ImuSimulator::configure(const Params& params) {
  config_.gyro_bias_sigma = params.real("gyro_bias_sigma");
  const std::vector<double>& gb = params.reals("gyro_bias_fixed");
  const std::vector<double>& ab = params.reals("accel_bias_fixed");
  config_.gyro_bias_fixed = Vec3(gb[0], gb[1], gb[2]);
  config_.gyro_markov_sigma = params.real("gyro_markov_sigma");
  config_.gyro_markov_tau = params.real("gyro_markov_tau");
  config_.gyro_arw = params.real("gyro_arw");
  config_.accel_bias_sigma = params.real("accel_bias_sigma");
  config_.accel_bias_fixed = Vec3(ab[0], ab[1], ab[2]);
  config_.accel_markov_sigma = params.real("accel_markov_sigma");
  config_.accel_markov_tau = params.real("accel_markov_tau");
  config_.accel_white = params.real("accel_white");
  ideal_ = params.boolean("ideal");
  decimation_ = params.integer("decimation");
  return Status::ok();
}

Status ImuSimulator::start(const RunContext& context) {
  errors_.reset(config_, context.seed);
  reporter_ = context.reporter;
  input_count_ = 0;
  have_pending_ = false;
  have_last_ = false;
  return Status::ok();
}

void ImuSimulator::emit_one(const PoseSample& truth, double dt, Emitter& out) {
  ImuSample imu;
  imu.t = truth.t;
  imu.gyro = truth.omega_b;
  imu.accel = truth.f_b;
  if (!ideal_) {
    errors_.step(dt);
    imu.gyro += errors_.gyro_error();
    imu.accel += errors_.accel_error();
  }
  out.emit(0, imu);
}

Status ImuSimulator::consume(int input_port, const Sample& sample, Emitter& out) {
  const PoseSample* truth = std::get_if<PoseSample>(&sample);
  if (input_port != 0 || truth == nullptr) {
    return Status::error(std::string("input 'truth' must carry pose samples, got a '") +
                         kind_name(kind_of(sample)) + "' sample on port " + std::to_string(input_port));
  }
  if (!truth->has(PoseSample::kHasRates)) {
    return Status::error("input 'truth': the pose sample at t = " + std::to_string(to_seconds(truth->t)) +
                         " s has no angular rate / specific force (flag kHasRates); connect a truth source that "
                         "provides them, such as paper_trajectory");
  }
  if (input_count_++ % decimation_ != 0) return Status::ok();
  if (have_last_ && truth->t <= last_t_) {
    return Status::error("input 'truth': sample at t = " + std::to_string(to_seconds(truth->t)) +
                         " s is not after the previous kept sample at " + std::to_string(to_seconds(last_t_)) + " s");
  }
  if (!have_last_) {
    pending_ = *truth;
    have_pending_ = true;
  } else {
    const double dt = to_seconds(truth->t - last_t_);
    if (have_pending_) {
      emit_one(pending_, dt, out);  // the first sample's white noise spans the first interval
      have_pending_ = false;
    }
    emit_one(*truth, dt, out);
  }
  have_last_ = true;
  last_t_ = truth->t;
  return Status::ok();
}

Status ImuSimulator::finish(Emitter& out) {
  if (have_pending_) {
    // A single truth sample: no interval to scale white noise by. Emit it with bias and Markov errors only.
    if (reporter_ != nullptr) reporter_->warn("only one truth sample: emitted without white noise");
    ImuSample imu;
    imu.t = pending_.t;
    imu.gyro = pending_.omega_b;
    imu.accel = pending_.f_b;
    if (!ideal_) {
      imu.gyro += errors_.gyro_bias() + errors_.gyro_markov();
      imu.accel += errors_.accel_bias() + errors_.accel_markov();
    }
    out.emit(0, imu);
    have_pending_ = false;
  }
  return Status::ok();
}

}  // namespace slvnav::paper_sim
