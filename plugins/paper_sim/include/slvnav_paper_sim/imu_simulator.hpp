// `imu_simulator`: turns truth rates into IMU readings with the gyro and accelerometer errors of docs/math.md §4
// (paper eqs 20-27: random-constant gyro bias eps_b, first-order Gauss-Markov gyro bias eps_r, gyro white noise
// w_g; first-order Gauss-Markov accelerometer bias nabla; plus an optional accelerometer random constant and
// white noise the paper does not model).
//
// A MeasurementSource with input port "truth" (PoseSample; must carry kHasRates) and output port "imu"
// (ImuSample). The engine calls configure(), start() (seeds the streams from RunContext::seed), consume() for
// every truth sample in time order, then finish(). Each kept truth sample (every `decimation`-th) becomes one
// ImuSample at the same time stamp, in the body frame (FLU):
//   gyro  = omega_b + b_g + m_g(t) + n_g      (rad/s)
//   accel = f_b     + b_a + m_a(t) + n_a      (m/s^2)
// b: random constant (drawn once per run, plus an optional fixed part); m: Gauss-Markov, stationary from the
// start, propagated with the exact discrete AR(1) over each sample interval; n: white noise with discrete
// standard deviation sqrt(PSD / dt), dt the interval the sample closes (the first sample uses the first interval,
// so it is emitted when the second truth sample arrives).
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav/random.hpp>

#include <cstdint>

namespace slvnav::paper_sim {

/// Error magnitudes in SI units. A zero sigma switches that error off (its stream is still drawn, so the
/// numbers of a source do not depend on whether another is on).
struct ImuErrorConfig {
  double gyro_bias_sigma = 0.0;    ///< rad/s, per axis
  Vec3 gyro_bias_fixed = Vec3::Zero();  ///< rad/s, added to the random draw
  double gyro_markov_sigma = 0.0;  ///< rad/s, stationary std
  double gyro_markov_tau = 300.0;  ///< s, correlation time T_g
  double gyro_arw = 0.0;           ///< rad/sqrt(s): sqrt of the white rate noise PSD
  double accel_bias_sigma = 0.0;   ///< m/s^2
  Vec3 accel_bias_fixed = Vec3::Zero();  ///< m/s^2
  double accel_markov_sigma = 0.0;  ///< m/s^2
  double accel_markov_tau = 300.0;  ///< s, correlation time T_a
  double accel_white = 0.0;         ///< m/s^2/sqrt(Hz): sqrt of the white specific-force noise PSD
};

/// The error processes of one IMU, one random stream per source (README "Random streams"). Used by
/// ImuSimulator; tests use it to look at each component.
class ImuErrorModel {
 public:
  /// Stream names; a stream's seed is stream_seed(run_seed, name).
  static constexpr const char* kStreamNames[6] = {"gyro_bias",  "gyro_markov",  "gyro_white",
                                                  "accel_bias", "accel_markov", "accel_white"};

  /// Draws the constant biases and the initial (stationary) Markov states for a run seeded with `seed`.
  void reset(const ImuErrorConfig& config, std::uint64_t seed);
  /// Advances to the next sample, which closes an interval of dt seconds (dt > 0); the first call after reset()
  /// keeps the initial Markov states. Then gyro_error() / accel_error() hold the errors of that sample.
  void step(double dt);

  Vec3 gyro_error() const { return gyro_bias_ + gyro_markov_ + gyro_white_; }
  Vec3 accel_error() const { return accel_bias_ + accel_markov_ + accel_white_; }
  const Vec3& gyro_bias() const { return gyro_bias_; }
  const Vec3& gyro_markov() const { return gyro_markov_; }
  const Vec3& gyro_white() const { return gyro_white_; }
  const Vec3& accel_bias() const { return accel_bias_; }
  const Vec3& accel_markov() const { return accel_markov_; }
  const Vec3& accel_white() const { return accel_white_; }

 private:
  static Vec3 draw3(NormalStream& s) {
    const double x = s.next(), y = s.next(), z = s.next();  // sequenced: x, y, z in this order
    return {x, y, z};
  }
  static void markov_step(Vec3& x, NormalStream& s, double sigma, double tau, double dt);

  ImuErrorConfig config_;
  NormalStream gyro_bias_stream_, gyro_markov_stream_, gyro_white_stream_;
  NormalStream accel_bias_stream_, accel_markov_stream_, accel_white_stream_;
  Vec3 gyro_bias_ = Vec3::Zero(), gyro_markov_ = Vec3::Zero(), gyro_white_ = Vec3::Zero();
  Vec3 accel_bias_ = Vec3::Zero(), accel_markov_ = Vec3::Zero(), accel_white_ = Vec3::Zero();
  bool first_ = true;
};

/// The `imu_simulator` source. Parameters: kParams (README lists them with their meaning).
class ImuSimulator final : public MeasurementSource {
 public:
  static constexpr ParamSpec kParams[] = {
      {"gyro_bias_sigma", ParamType::kReal, "deg_h", "1", 0.0, kNoMax, 0, nullptr,
       "gyro random-constant bias eps_b, 1-sigma per axis, drawn once per run"},
      {"gyro_bias_fixed", ParamType::kRealVector, "deg_h", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr,
       "fixed gyro bias added to the random draw, body axes"},
      {"gyro_markov_sigma", ParamType::kReal, "deg_h", "1", 0.0, kNoMax, 0, nullptr,
       "gyro first-order Gauss-Markov bias eps_r, stationary 1-sigma per axis"},
      {"gyro_markov_tau", ParamType::kReal, "s", "300", 1e-6, kNoMax, 0, nullptr,
       "gyro Gauss-Markov correlation time T_g"},
      {"gyro_arw", ParamType::kReal, "deg_sqrt_h", "0.05", 0.0, kNoMax, 0, nullptr,
       "gyro angle random walk (white rate noise w_g, sqrt of PSD)"},
      {"accel_bias_sigma", ParamType::kReal, "mg", "0", 0.0, kNoMax, 0, nullptr,
       "accelerometer random-constant bias, 1-sigma per axis (the paper has no such state)"},
      {"accel_bias_fixed", ParamType::kRealVector, "mg", "[0, 0, 0]", kNoMin, kNoMax, 3, nullptr,
       "fixed accelerometer bias added to the random draw, body axes"},
      {"accel_markov_sigma", ParamType::kReal, "mg", "1", 0.0, kNoMax, 0, nullptr,
       "accelerometer first-order Gauss-Markov bias nabla, stationary 1-sigma per axis"},
      {"accel_markov_tau", ParamType::kReal, "s", "300", 1e-6, kNoMax, 0, nullptr,
       "accelerometer Gauss-Markov correlation time T_a"},
      {"accel_white", ParamType::kReal, "ug_sqrt_hz", "0", 0.0, kNoMax, 0, nullptr,
       "accelerometer white noise (velocity random walk, sqrt of PSD); the paper's model has none"},
      {"ideal", ParamType::kBool, "", "false", 0, 0, 0, nullptr,
       "true: no errors at all, the output equals the truth rates (the sigmas are ignored)"},
      {"decimation", ParamType::kInt, "", "1", 1, 1000000, 0, nullptr,
       "keep every n-th truth sample (IMU rate = truth rate / n)"},
  };
  static constexpr PortDecl kInputs[] = {{"truth", SampleKind::kPose}};
  static constexpr PortDecl kOutputs[] = {{"imu", SampleKind::kImu}};

  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  Status consume(int input_port, const Sample& sample, Emitter& out) override;
  Status finish(Emitter& out) override;

 private:
  void emit_one(const PoseSample& truth, double dt, Emitter& out);

  ImuErrorConfig config_;
  bool ideal_ = false;
  std::int64_t decimation_ = 1;
  ImuErrorModel errors_;
  std::int64_t input_count_ = 0;
  bool have_pending_ = false;  // the first kept sample waits for the second to know its interval
  PoseSample pending_;
  bool have_last_ = false;
  Timestamp last_t_ = 0;
  Reporter* reporter_ = nullptr;
};

}  // namespace slvnav::paper_sim
