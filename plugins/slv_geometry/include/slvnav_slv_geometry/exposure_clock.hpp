// Frame times of a simulated camera fed by a pose stream, shared by cross_light_simulator (cross_light) and
// cross_light_renderer (cross_light_image). Two schedules (`frames`):
//  * clock: exposures at t_n = n / rate + jitter_n, jitter_n uniform in [-j, j], the first at the first multiple of
//    the period at or after the first pose sample; the body pose at each exposure is interpolated between the two
//    pose samples around it (linear position, geodesic attitude, nav_math.hpp). Right for a dense simulated truth
//    (the paper's 50 Hz trajectory, where the interpolation error is nil).
//  * samples: an exposure exactly at every `decimation`-th pose sample (the 1st, the 1+d-th, ...), with that sample's
//    pose; rate_hz and timestamp_jitter_s are not used. Right for a measured pose stream (motion capture at 20 Hz):
//    interpolating its attitude to other times errs by more than the pixel noise at 50 deg/s (a 20 Hz vicon2gt
//    stream: 0.05 deg RMS, 0.2 deg max), so frames go where the reference is exact.
//
// The node calls configure() from its configure(), start() from its start() with the generator the jitter is
// drawn from, and advance() for every truth sample; advance() calls back (t_exposure ns, C_bw body->world,
// p_w world ENU m) for each exposure up to that sample's time. Random order: one jitter draw at the first truth
// sample, then one after each frame's callback has returned, so a node that draws its own noise from the same
// generator inside the callback keeps a fixed interleaving. Allocates nothing per sample.
#pragma once

#include <slvnav/params.hpp>
#include <slvnav/random.hpp>
#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>

#include <cstdint>

namespace slvnav::cross_light {

/// The clock's parameters, shared by cross_light_simulator and cross_light_renderer; configure() reads them.
inline constexpr const char* kFramesChoices = "clock|samples";  ///< words of `frames`
inline constexpr ParamSpec kExposureClockParams[] = {
    {"rate", ParamType::kReal, "hz", "10", 1e-3, 1e4, 0, nullptr, "nominal frame rate; frames at t = n / rate"},
    {"timestamp_jitter", ParamType::kReal, "s", "0.005", 0, kMaxSeconds, 0, nullptr,
     "exposure time jitter, uniform in [-j, j]; must be < 0.5 / rate"},
    {"latency", ParamType::kReal, "s", "0", 0, kMaxSeconds, 0, nullptr,
     "emitted timestamp = exposure time + latency (the engine, configured with the same latency, subtracts it)"},
    {"frames", ParamType::kChoice, "", "clock", 0, 0, 0, kFramesChoices,
     "clock: frames at n / rate_hz + jitter, pose interpolated; samples: a frame at every decimation-th pose sample, "
     "exactly at its time and pose (rate_hz and timestamp_jitter_s unused)"},
    {"decimation", ParamType::kInt, "", "1", 1, 1e6, 0, nullptr,
     "frames = samples: one frame per this many pose samples (a 20 Hz reference and 2 give 10 Hz)"},
};

class ExposureClock {
 public:
  /// Reads rate (Hz), timestamp_jitter (s) and latency (s) and checks them; errors name the YAML key.
  Status configure(const Params& params);

  /// Starts a run: forgets the previous truth, zeroes the counters; jitter is drawn from *jitter_rng from now on.
  void start(Xoshiro256& jitter_rng);

  /// Takes the next truth sample; calls on_exposure(Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w) for
  /// every exposure in (previous sample, this sample] (frames = samples: at this sample, when it is one of the
  /// decimated ones). A sample not newer than the previous one is counted and skipped.
  template <class OnExposure>
  void advance(const PoseSample& truth, OnExposure&& on_exposure);

  /// Emitted timestamp = exposure time + latency (the engine, configured with the same latency, subtracts it).
  Timestamp latency_ns() const { return latency_ns_; }
  /// Exposures jittered before the first truth sample (no pose to take).
  std::int64_t frames_outside_truth() const { return frames_outside_truth_; }
  std::int64_t truth_out_of_order() const { return truth_out_of_order_; }

 private:
  bool accept(const PoseSample& truth);
  void schedule_next();
  static void pose_at(const PoseSample& a, const PoseSample& b, Timestamp t, Mat3& C_bw, Vec3& p_w);

  bool at_samples_ = false;
  std::int64_t decimation_ = 1;
  std::int64_t samples_seen_ = 0;
  Timestamp period_ns_ = 100'000'000;
  double jitter_s_ = 0.0;
  Timestamp latency_ns_ = 0;

  Xoshiro256* jitter_rng_ = nullptr;
  bool have_truth_ = false;
  PoseSample prev_truth_;
  std::int64_t next_index_ = 0;
  Timestamp next_exposure_ = 0;
  std::int64_t frames_outside_truth_ = 0;
  std::int64_t truth_out_of_order_ = 0;
};

template <class OnExposure>
void ExposureClock::advance(const PoseSample& truth, OnExposure&& on_exposure) {
  if (!accept(truth)) return;
  if (at_samples_) {
    if (samples_seen_++ % decimation_ == 0) on_exposure(truth.t, truth.C_bw, truth.p_w);
    prev_truth_ = truth;
    return;
  }
  const PoseSample& a = prev_truth_;
  Mat3 C_bw;
  Vec3 p_w;
  while (next_exposure_ <= truth.t) {
    if (next_exposure_ < a.t) {
      ++frames_outside_truth_;
    } else {
      pose_at(a, truth, next_exposure_, C_bw, p_w);
      on_exposure(next_exposure_, C_bw, p_w);
    }
    ++next_index_;
    schedule_next();
  }
  prev_truth_ = truth;
}

}  // namespace slvnav::cross_light
