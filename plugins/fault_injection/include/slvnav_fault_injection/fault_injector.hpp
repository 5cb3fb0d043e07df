// slvnav fault_injection: scenario nodes that put sensor faults into a stream, as configuration, so that a soak (or a
// user) can see what the engine, the models and the filters do with them. Two types, one per stream a method
// consumes:
//   imu_faults  input `imu` (imu) -> output `imu` (imu): between an IMU source and the methods;
//   slv_faults  input `observations` (cross_light) -> output `observations` (cross_light): between
//               cross_light_simulator (or a detector) and cross_light_solver, i.e. on the pixels a camera gives.
//
// Who calls what: the engine calls configure() once with SI values, start() with the node's RunContext (its seed
// feeds one random stream per fault kind: "gaps", "nan", "stuck", "time_jumps", "latency", "association"), consume()
// for every input sample in time order and finish() after the last one, which reports the counters below.
// Times: nanoseconds on the run's clock; windows in seconds after the first INPUT sample; rates in events per
// second of input time (an event starts at a sample with probability rate x the step since the previous sample).
//
// Per input sample, in this order (each fault kind's uniforms are drawn for every sample, whatever happens to it,
// so switching one kind on or off leaves every other kind's events unchanged; an episode that starts at a sample
// a gap drops still starts there and is counted):
//   1. gap: inside a `gap_windows_s` window, or inside a random gap (starts at `gap_rate_hz`, length uniform in
//      `gap_length_s` [min, max]): the sample is not emitted (faults_gap_samples; faults_gaps counts random gaps
//      started, faults_gap_windows_hit the windows that dropped at least one sample). Any length: a window may span
//      the whole run.
//   2. stuck: inside a stuck episode (starts at `stuck_rate_hz`, length in `stuck_length_s`), the sample carries the
//      values of the last sample before the episode (a frozen sensor), its own timestamp (faults_stuck_samples,
//      faults_stuck_episodes).
//   3. wrong association (slv_faults only): inside a burst (`association_burst_rate_hz`, length in
//      `association_burst_length_s`), the node pixel is moved along the segment's image line (p2 -> p1) by
//      +-`association_shift_px` (sign drawn per burst), the track kept: the solver pairs the frame with its
//      predecessor as the same node although it is another one, as a tracker that jumped a node does
//      (faults_association_samples, faults_association_bursts).
//   4. NaN: with probability `nan_probability` one value of the sample becomes NaN (faults_nan_samples). The engine
//      drops such a sample and counts it samples_dropped_nonfinite on this node (scenario.cpp).
//   5. time jump: at `time_jump_rate_hz` the clock steps by J uniform in `time_jump_s` [min, max] (may be negative)
//      and stays stepped: every later stamp is t + sum of the jumps so far (faults_time_jumps). A backward step
//      makes samples that are not after the last one the engine kept; they are still emitted (the fault is that
//      the sensor sends them) and counted faults_time_jump_out_of_order, which equals the engine's
//      samples_dropped_out_of_order + samples_dropped_repeated on this node.
//   6. latency spike: at `latency_spike_rate_hz` the link stalls for L uniform in `latency_spike_s`: the sample is
//      stamped t + L, and every later sample whose stamp would not be after the last stalled one arrives right
//      behind it (FIFO), stamped 1 us after the previous (faults_latency_spikes, faults_latency_samples: samples
//      whose stamp the stall changed).
// Also counted: samples_in, samples_out (emitted, NaN and out-of-order ones included).
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav/random.hpp>
#include <slvnav/time_windows.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace slvnav::fault_injection {

// The parameters both types share (a macro, because ParamSpec tables are static aggregates of one type each).
#define SLVNAV_FAULT_COMMON_PARAMS                                                                                  \
  {"gap_windows", ParamType::kRealVector, "s", "", 0, kMaxSeconds, 0, nullptr,                                     \
   "pairs [start, end, ...] in seconds after the first input sample: every sample inside [start, end) is lost"},  \
  {"gap_rate", ParamType::kReal, "hz", "0", 0, 1e3, 0, nullptr, "random gaps started per second of input"},         \
  {"gap_length", ParamType::kRealVector, "s", "[0.1, 1]", 0, kMaxSeconds, 2, nullptr,                               \
   "[min, max] length of a random gap, uniform"},                                                                  \
  {"nan_probability", ParamType::kReal, "", "0", 0, 1, 0, nullptr,                                                 \
   "probability that a sample carries a NaN (the engine drops it)"},                                              \
  {"stuck_rate", ParamType::kReal, "hz", "0", 0, 1e3, 0, nullptr,                                                  \
   "stuck-sensor episodes started per second of input"},                                                          \
  {"stuck_length", ParamType::kRealVector, "s", "[0.1, 1]", 0, kMaxSeconds, 2, nullptr,                             \
   "[min, max] length of a stuck episode, uniform"},                                                               \
  {"time_jump_rate", ParamType::kReal, "hz", "0", 0, 1e3, 0, nullptr, "clock steps per second of input"},           \
  {"time_jump", ParamType::kRealVector, "s", "[-0.05, 0.05]", -10, 10, 2, nullptr,                                  \
   "[min, max] of a clock step, uniform; negative steps send samples out of order"},                              \
  {"latency_spike_rate", ParamType::kReal, "hz", "0", 0, 1e3, 0, nullptr, "link stalls per second of input"},       \
  {"latency_spike", ParamType::kRealVector, "s", "[0.05, 0.5]", 0, 10, 2, nullptr,                                  \
   "[min, max] length of a stall, uniform: the stalled sample is stamped this much late"}

inline constexpr PortDecl kImuFaultsInputs[] = {{"imu", SampleKind::kImu}};
inline constexpr PortDecl kImuFaultsOutputs[] = {{"imu", SampleKind::kImu}};
inline constexpr ParamSpec kImuFaultsParams[] = {SLVNAV_FAULT_COMMON_PARAMS};

inline constexpr PortDecl kSlvFaultsInputs[] = {{"observations", SampleKind::kCrossLight}};
inline constexpr PortDecl kSlvFaultsOutputs[] = {{"observations", SampleKind::kCrossLight}};
inline constexpr ParamSpec kSlvFaultsParams[] = {
    SLVNAV_FAULT_COMMON_PARAMS,
    {"association_burst_rate", ParamType::kReal, "hz", "0", 0, 1e3, 0, nullptr,
     "wrong-association bursts started per second of input"},
    {"association_burst_length", ParamType::kRealVector, "s", "[0.2, 1]", 0, kMaxSeconds, 2, nullptr,
     "[min, max] length of a wrong-association burst, uniform"},
    {"association_shift", ParamType::kReal, "px", "50", 0, 1e4, 0, nullptr,
     "how far the node pixel moves along the segment's image line in a burst (about one grid cell's image)"},
};

#undef SLVNAV_FAULT_COMMON_PARAMS

/// What a node injected (the same numbers go to the Reporter as counters of the same names).
struct FaultCounters {
  std::int64_t samples_in = 0;
  std::int64_t samples_out = 0;
  std::int64_t gap_samples = 0;
  std::int64_t gaps = 0;
  std::int64_t gap_windows_hit = 0;
  std::int64_t stuck_samples = 0;
  std::int64_t stuck_episodes = 0;
  std::int64_t association_samples = 0;
  std::int64_t association_bursts = 0;
  std::int64_t nan_samples = 0;
  std::int64_t time_jumps = 0;
  std::int64_t time_jump_out_of_order = 0;
  std::int64_t latency_spikes = 0;
  std::int64_t latency_samples = 0;
};

/// Steps 1-6 of the header for one sample type T (ImuSample or CrossLightObservation; the per-type parts are
/// specialised in fault_injector.cpp).
template <typename T>
class FaultInjector : public MeasurementSource {
 public:
  /// Rejects (naming the key) a [min, max] with min > max and an odd-length or empty gap window.
  Status configure(const Params& params) override;
  /// Seeds the random streams from context.seed and resets the counters and episodes.
  Status start(const RunContext& context) override;
  /// Input port 0: one sample of kind T; emits at most one on output port 0.
  Status consume(int input_port, const Sample& sample, Emitter& out) override;
  /// Reports the counters (samples are never held back, so nothing is left to emit).
  Status finish(Emitter& out) override;

  const FaultCounters& counters() const { return counters_; }

 private:
  /// A fault kind that comes in episodes: its rate, length range, stream and the end of the current episode.
  struct Episodes {
    double rate = 0.0;                 ///< per second
    Timestamp min_length = 0, max_length = 0;  ///< ns
    Xoshiro256 stream;
    Timestamp end = 0;                 ///< the current episode covers input times < end
    /// Draws for the sample at `t` after a step `dt` (ns); true when a new episode starts here.
    bool draw(Timestamp t, Timestamp dt);
  };

  TimeWindows windows_;  ///< ns after the first input sample, [start, end)
  std::vector<bool> window_hit_;
  Episodes gaps_, stuck_, association_;
  double nan_probability_ = 0.0;
  double jump_rate_ = 0.0;
  Timestamp jump_min_ = 0, jump_max_ = 0;
  double latency_rate_ = 0.0;
  Timestamp latency_min_ = 0, latency_max_ = 0;
  double association_shift_px_ = 0.0;

  Xoshiro256 nan_, jumps_, latency_;
  Reporter* reporter_ = nullptr;
  bool have_first_ = false;
  Timestamp t_first_ = 0, t_prev_ = 0;
  bool have_held_ = false;
  T held_;                      ///< stuck: the values of the last sample before the episode
  T last_in_;                   ///< the previous input sample (the held values of the next episode)
  double association_sign_ = 1.0;
  Timestamp clock_offset_ = 0;  ///< sum of the time jumps so far, ns
  bool stalled_ = false;
  Timestamp stall_stamp_ = 0;   ///< the last stamp a stall gave
  bool have_kept_ = false;
  Timestamp last_kept_ = 0;     ///< the last stamp the engine keeps (finite and increasing), as scenario.cpp judges
  FaultCounters counters_;
};

using ImuFaults = FaultInjector<ImuSample>;
using SlvFaults = FaultInjector<CrossLightObservation>;

}  // namespace slvnav::fault_injection
