// slvnav pose_aiding: `pose_degrader`, a scenario node that turns a pose stream (motion capture, a simulated truth)
// into what a real motion-capture link delivers to the vehicle: fewer samples, each with attitude and position
// noise, some of them lost, and all of them late.
//
// Who calls what: the engine calls configure() once with SI values, start() with the node's RunContext (its seed
// feeds the random streams below), consume() for every sample of the input port `pose` in time order, and
// finish() after the last one. Every sample that survives is emitted on the output port `pose`.
//
// Per input sample, in this order:
//   1. selection: every `decimation`-th sample (the first one kept), or, with `rate_hz` > 0, for each tick
//      t_first + k / rate_hz the input sample nearest to it (ties: the earlier one; a sample serves one tick at
//      most), so that a jittered input is sub-sampled regularly. Never both. Samples not selected are counted
//      `samples_decimated`.
//   2. noise: C_out = Exp(n_att) C_in, n_att a rotation vector in WORLD axes (E, N, U) with independent N(0,
//      sigma_i^2) components (`attitude_noise_deg`); p_out = p_in + n_pos, world axes (`position_noise_mm`).
//      This is the error convention of `absolute_pose`'s R (and of the SDK's phi), so a model configured with the
//      same sigmas is consistent with this node by construction.
//   3. dropouts: a selected sample inside a configured window [start, end) (seconds after the first INPUT sample,
//      `dropout_windows_s`) is counted `dropouts_window`; otherwise it is lost with probability
//      `dropout_probability`, independently of every other (`dropouts_random`).
//   4. latency: the emitted timestamp is t_in + `latency_s` (the link's transport and processing delay). A method
//      compensates it with its aiding entry's own `latency_s` (the engine subtracts it, method_runner.cpp).
// The emitted sample carries the pose only (C_bw, p_w): velocity, rates and IMU biases of the input (vicon2gt has
// them) are cleared, because a motion-capture link does not deliver them and they must not leak to a consumer.
//
// Random streams (slvnav/random.hpp): "attitude_noise", "position_noise", "dropouts", each seeded with
// stream_seed(RunContext::seed, name). The noise of a selected sample is drawn whether or not the sample is then
// dropped, and the dropout uniform is drawn for every selected sample, inside a window or not: switching dropouts
// on or moving a window leaves the noise of every kept sample unchanged, and vice versa.
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav/random.hpp>
#include <slvnav/time_windows.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace slvnav::pose_aiding {

inline constexpr PortDecl kPoseDegraderInputs[] = {{"pose", SampleKind::kPose}};
inline constexpr PortDecl kPoseDegraderOutputs[] = {{"pose", SampleKind::kPose}};

inline constexpr ParamSpec kPoseDegraderParams[] = {
    {"attitude_noise", ParamType::kRealVector, "deg", "[0, 0, 0]", 0, 180, 3, nullptr,
     "1-sigma of the attitude error, a rotation vector in world axes E, N, U: C_out = Exp(n) C_in"},
    {"position_noise", ParamType::kRealVector, "mm", "[0, 0, 0]", 0, 1e9, 3, nullptr,
     "1-sigma of the position error per world axis E, N, U"},
    {"decimation", ParamType::kInt, "", "1", 1, 1e9, 0, nullptr,
     "keep every n-th input sample, the first one included (1 = all); not with rate_hz"},
    {"rate", ParamType::kReal, "hz", "0", 0, 1e6, 0, nullptr,
     "0 = off; else the input sample nearest to each 1/rate tick from the first sample; not with decimation"},
    {"dropout_probability", ParamType::kReal, "", "0", 0, 1, 0, nullptr,
     "probability that a selected sample is lost, independently of the others"},
    {"dropout_windows", ParamType::kRealVector, "s", "", 0, kMaxSeconds, 0, nullptr,
     "pairs [start, end, ...] in seconds after the first input sample: every sample inside [start, end) is lost"},
    {"latency", ParamType::kReal, "s", "0", 0, 10, 0, nullptr,
     "added to every emitted timestamp (the link's delay); compensate with the aiding entry's latency_s"},
};

/// What the node did, for tests (the same numbers go to the Reporter as counters of the same names).
struct PoseDegraderCounters {
  std::int64_t samples_in = 0;
  std::int64_t samples_decimated = 0;
  std::int64_t dropouts_random = 0;
  std::int64_t dropouts_window = 0;
  std::int64_t samples_out = 0;
};

class PoseDegrader final : public MeasurementSource {
 public:
  /// Rejects (naming the key) decimation > 1 together with rate_hz > 0, an odd-length dropout_windows_s, and a
  /// window that does not end after it starts.
  Status configure(const Params& params) override;
  /// Seeds the three random streams from context.seed and resets the counters.
  Status start(const RunContext& context) override;
  /// Input port 0 (`pose`): one PoseSample; emits at most one PoseSample on output port 0 (in rate mode possibly
  /// the previous input sample, when it is nearer to the tick than this one).
  Status consume(int input_port, const Sample& sample, Emitter& out) override;
  /// Settles the last pending sample, reports the counters, and warns about windows after the last input sample.
  Status finish(Emitter& out) override;

  const PoseDegraderCounters& counters() const { return counters_; }

 private:
  /// Steps 2-4 for a selected sample.
  void degrade_and_emit(const PoseSample& in, Emitter& out);

  Vec3 attitude_sigma_ = Vec3::Zero();  ///< rad
  Vec3 position_sigma_ = Vec3::Zero();  ///< m
  std::int64_t decimation_ = 1;
  Timestamp rate_period_ = 0;  ///< ns; 0 = decimation mode
  double dropout_probability_ = 0.0;
  TimeWindows windows_;  ///< ns after the first input sample, [start, end)
  Timestamp latency_ = 0;  ///< ns

  NormalStream attitude_noise_, position_noise_;
  Xoshiro256 dropouts_;
  Reporter* reporter_ = nullptr;
  bool have_first_ = false;
  Timestamp t_first_ = 0;
  Timestamp t_last_ = 0;
  std::int64_t index_ = 0;      ///< decimation mode: index of the next input sample
  std::int64_t next_tick_ = 0;  ///< rate mode: k of the next tick t_first + k * period
  bool have_pending_ = false;   ///< rate mode: the previous input sample, not yet selected
  PoseSample pending_;
  PoseDegraderCounters counters_;
};

}  // namespace slvnav::pose_aiding
