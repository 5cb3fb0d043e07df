// imu_faults, slv_faults: see fault_injector.hpp.
#include <slvnav_fault_injection/fault_injector.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

namespace slvnav::fault_injection {

namespace {

/// A stalled link delivers the samples queued behind the stalled one this far apart (ns): after it, in order.
constexpr Timestamp kQueueStep = 1000;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A [min, max] range parameter in ns; an error naming the key when min > max.
Status read_range(const Params& params, const char* name, Timestamp& lo, Timestamp& hi) {
  const std::vector<double>& v = params.reals(name);
  if (v[0] > v[1]) {
    return Status::error(std::string(name) + "_s: expected [min, max] with min <= max, found [" +
                         std::to_string(v[0]) + ", " + std::to_string(v[1]) + "]");
  }
  lo = from_seconds(v[0]);
  hi = from_seconds(v[1]);
  return Status::ok();
}

// The per-type parts: which value a NaN sample carries, and what a frozen sensor repeats.
void poison(ImuSample& s) { s.gyro.x() = kNaN; }
void poison(CrossLightObservation& s) { s.p0_px.x() = kNaN; }

/// A frozen sensor repeats every value but the timestamp; a frozen camera also its track.
template <typename T>
void hold(T& s, const T& held) {
  const Timestamp t = s.t;
  s = held;
  s.t = t;
}

template <typename T>
const char* port_name();
template <>
const char* port_name<ImuSample>() { return "imu"; }
template <>
const char* port_name<CrossLightObservation>() { return "observations"; }

template <typename T>
const char* type_name();
template <>
const char* type_name<ImuSample>() { return "imu_faults"; }
template <>
const char* type_name<CrossLightObservation>() { return "slv_faults"; }

}  // namespace

template <typename T>
bool FaultInjector<T>::Episodes::draw(Timestamp t, Timestamp dt) {
  const double u = stream.uniform01();
  const double v = stream.uniform01();
  if (t < end) return false;  // inside the current episode: no new one
  if (!(u < rate * to_seconds(dt))) return false;
  end = t + min_length + static_cast<Timestamp>(v * static_cast<double>(max_length - min_length));
  return true;
}

template <typename T>
Status FaultInjector<T>::configure(const Params& params) {
  const Status windows = read_time_windows(params, "gap_windows", windows_);
  if (!windows) return windows;
  gaps_.rate = params.real("gap_rate");
  stuck_.rate = params.real("stuck_rate");
  nan_probability_ = params.real("nan_probability");
  jump_rate_ = params.real("time_jump_rate");
  latency_rate_ = params.real("latency_spike_rate");
  for (const Status& s : {read_range(params, "gap_length", gaps_.min_length, gaps_.max_length),
                          read_range(params, "stuck_length", stuck_.min_length, stuck_.max_length),
                          read_range(params, "time_jump", jump_min_, jump_max_),
                          read_range(params, "latency_spike", latency_min_, latency_max_)}) {
    if (!s) return s;
  }
  if constexpr (std::is_same_v<T, CrossLightObservation>) {
    association_.rate = params.real("association_burst_rate");
    association_shift_px_ = params.real("association_shift");
    const Status s = read_range(params, "association_burst_length", association_.min_length, association_.max_length);
    if (!s) return s;
  }
  return Status::ok();
}

template <typename T>
Status FaultInjector<T>::start(const RunContext& context) {
  gaps_.stream.reseed(stream_seed(context.seed, "gaps"));
  stuck_.stream.reseed(stream_seed(context.seed, "stuck"));
  association_.stream.reseed(stream_seed(context.seed, "association"));
  nan_.reseed(stream_seed(context.seed, "nan"));
  jumps_.reseed(stream_seed(context.seed, "time_jumps"));
  latency_.reseed(stream_seed(context.seed, "latency"));
  gaps_.end = stuck_.end = association_.end = std::numeric_limits<Timestamp>::min();
  reporter_ = context.reporter;
  window_hit_.assign(windows_.size(), false);
  have_first_ = have_held_ = stalled_ = have_kept_ = false;
  clock_offset_ = 0;
  association_sign_ = 1.0;
  counters_ = FaultCounters{};
  return Status::ok();
}

template <typename T>
Status FaultInjector<T>::consume(int input_port, const Sample& sample, Emitter& out) {
  const T* in = std::get_if<T>(&sample);
  if (input_port != 0 || in == nullptr) {
    return Status::error(std::string(type_name<T>()) + ": expected a " + port_name<T>() +
                         " sample on input port 0, got a " + kind_name(kind_of(sample)) + " sample on port " +
                         std::to_string(input_port));
  }
  ++counters_.samples_in;
  if (!have_first_) {
    have_first_ = true;
    t_first_ = t_prev_ = in->t;
  }
  const Timestamp t = in->t;
  const Timestamp dt = t - t_prev_;
  t_prev_ = t;
  // Every stream draws for every sample (header): events of one kind do not depend on the others.
  const bool gap_starts = gaps_.draw(t, dt);
  const bool stuck_starts = stuck_.draw(t, dt);
  const bool burst_starts = association_.draw(t, dt);
  const double sign_u = association_.stream.uniform01();
  const bool nan = nan_.uniform01() < nan_probability_;
  const double jump_u = jumps_.uniform01(), jump_v = jumps_.uniform01();
  const double latency_u = latency_.uniform01(), latency_v = latency_.uniform01();

  T s = *in;
  const T previous = last_in_;
  last_in_ = *in;
  const bool had_previous = counters_.samples_in > 1;

  // Episodes start whatever happens to this sample (a stuck episode that starts inside a gap still freezes the
  // values from before it, and is counted).
  if (gap_starts) ++counters_.gaps;
  if (stuck_starts) {
    ++counters_.stuck_episodes;
    held_ = had_previous ? previous : *in;
    have_held_ = true;
  }
  if (burst_starts) {
    ++counters_.association_bursts;
    association_sign_ = sign_u < 0.5 ? -1.0 : 1.0;
  }
  // 1. gaps
  bool in_window = false;
  for (std::size_t i = 0; i < windows_.size(); ++i) {
    if (t - t_first_ >= windows_[i].first && t - t_first_ < windows_[i].second) {
      in_window = true;
      if (!window_hit_[i]) ++counters_.gap_windows_hit;
      window_hit_[i] = true;
    }
  }
  if (in_window || t < gaps_.end) {
    ++counters_.gap_samples;
    return Status::ok();
  }
  // 2. stuck: the values of the sample before the episode started
  if (t < stuck_.end && have_held_) {
    hold(s, held_);
    ++counters_.stuck_samples;
  }
  // 3. wrong association (the camera's stream only)
  if constexpr (std::is_same_v<T, CrossLightObservation>) {
    if (t < association_.end) {
      Vec2 along = s.p1_px - s.p2_px;  // the segment's image line runs through both laser/segment intersections
      along = along.norm() > 0.0 ? Vec2(along / along.norm()) : Vec2(1.0, 0.0);
      s.origin_px += association_sign_ * association_shift_px_ * along;
      ++counters_.association_samples;
    }
  }
  // 4. NaN
  if (nan) {
    poison(s);
    ++counters_.nan_samples;
  }
  // 5. time jumps: the clock stays stepped
  if (jump_u < jump_rate_ * to_seconds(dt)) {
    clock_offset_ += jump_min_ + static_cast<Timestamp>(jump_v * static_cast<double>(jump_max_ - jump_min_));
    ++counters_.time_jumps;
  }
  s.t = t + clock_offset_;
  // 6. latency: a stall stamps this sample late; samples behind it arrive right after it
  if (stalled_ && s.t <= stall_stamp_) {
    s.t = stall_stamp_ + kQueueStep;
    stall_stamp_ = s.t;
    ++counters_.latency_samples;
  } else {
    stalled_ = false;
    if (latency_u < latency_rate_ * to_seconds(dt)) {
      s.t += latency_min_ + static_cast<Timestamp>(latency_v * static_cast<double>(latency_max_ - latency_min_));
      stalled_ = true;
      stall_stamp_ = s.t;
      ++counters_.latency_spikes;
      ++counters_.latency_samples;
    }
  }
  // What the engine will keep (scenario.cpp: a non-finite sample is dropped first, then one not after the last kept)
  if (!nan) {
    if (have_kept_ && s.t <= last_kept_) {
      ++counters_.time_jump_out_of_order;
    } else {
      have_kept_ = true;
      last_kept_ = s.t;
    }
  }
  ++counters_.samples_out;
  out.emit(0, std::move(s));
  return Status::ok();
}

template <typename T>
Status FaultInjector<T>::finish(Emitter& out) {
  (void)out;
  if (reporter_ == nullptr) return Status::ok();
  const FaultCounters& c = counters_;
  const std::pair<const char*, std::int64_t> reported[] = {
      {"samples_in", c.samples_in},
      {"samples_out", c.samples_out},
      {"faults_gap_samples", c.gap_samples},
      {"faults_gaps", c.gaps},
      {"faults_gap_windows_hit", c.gap_windows_hit},
      {"faults_stuck_samples", c.stuck_samples},
      {"faults_stuck_episodes", c.stuck_episodes},
      {"faults_association_samples", c.association_samples},
      {"faults_association_bursts", c.association_bursts},
      {"faults_nan_samples", c.nan_samples},
      {"faults_time_jumps", c.time_jumps},
      {"faults_time_jump_out_of_order", c.time_jump_out_of_order},
      {"faults_latency_spikes", c.latency_spikes},
      {"faults_latency_samples", c.latency_samples},
  };
  for (const auto& [name, n] : reported) {
    if constexpr (!std::is_same_v<T, CrossLightObservation>) {
      if (std::string(name).rfind("faults_association", 0) == 0) continue;  // no such fault on an IMU
    }
    reporter_->count(name, n);
  }
  for (std::size_t i = 0; i < windows_.size(); ++i) {
    if (!window_hit_[i]) {
      reporter_->warn("gap window " + std::to_string(i) + " [" + std::to_string(to_seconds(windows_[i].first)) + ", " +
                      std::to_string(to_seconds(windows_[i].second)) + ") s dropped no sample (the input spans " +
                      std::to_string(have_first_ ? to_seconds(t_prev_ - t_first_) : 0.0) + " s)");
    }
  }
  return Status::ok();
}

template class FaultInjector<ImuSample>;
template class FaultInjector<CrossLightObservation>;

}  // namespace slvnav::fault_injection
