// ExposureClock: frame scheduling and truth interpolation of the simulated cameras (see exposure_clock.hpp).
#include <slvnav_slv_geometry/exposure_clock.hpp>

#include <slvnav/nav_math.hpp>

#include <cmath>
#include <string>

namespace slvnav::cross_light {

Status ExposureClock::configure(const Params& params) {
  // rate_hz <= 1e4 (declared): the period is at least 1e5 ns.
  period_ns_ = std::llround(1e9 / params.real("rate"));
  jitter_s_ = params.real("timestamp_jitter");
  // The one rule no declaration can say: it ties the jitter to the rate's period.
  if (!(jitter_s_ * 1e9 < 0.5 * static_cast<double>(period_ns_))) {
    return Status::error("timestamp_jitter_s = " + std::to_string(jitter_s_) +
                         "; violated constraint: 0 <= timestamp_jitter_s < 0.5 / rate_hz (frames must stay in order)");
  }
  latency_ns_ = from_seconds(params.real("latency"));
  at_samples_ = params.choice<int>("frames") == choice_index(kFramesChoices, "samples");
  decimation_ = params.integer("decimation");
  return Status::ok();
}

void ExposureClock::start(Xoshiro256& jitter_rng) {
  jitter_rng_ = &jitter_rng;
  have_truth_ = false;
  samples_seen_ = 0;
  frames_outside_truth_ = 0;
  truth_out_of_order_ = 0;
}

void ExposureClock::schedule_next() {
  const double jitter = jitter_s_ > 0.0 ? jitter_rng_->uniform_symmetric(jitter_s_) : 0.0;
  next_exposure_ = next_index_ * period_ns_ + std::llround(jitter * 1e9);
}

bool ExposureClock::accept(const PoseSample& truth) {
  if (!have_truth_) {
    have_truth_ = true;
    prev_truth_ = truth;
    // The first frame is the first multiple of the period at or after the first truth sample.
    next_index_ = truth.t >= 0 ? (truth.t + period_ns_ - 1) / period_ns_ : -((-truth.t) / period_ns_);
    schedule_next();
    return true;
  }
  // frames = samples: a repeated time would give two frames at one instant.
  if (truth.t < prev_truth_.t || (at_samples_ && truth.t == prev_truth_.t)) {
    ++truth_out_of_order_;
    return false;
  }
  return true;
}

void ExposureClock::pose_at(const PoseSample& a, const PoseSample& b, Timestamp t, Mat3& C_bw, Vec3& p_w) {
  if (b.t == a.t) {
    C_bw = b.C_bw;
    p_w = b.p_w;
    return;
  }
  const double s = static_cast<double>(t - a.t) / static_cast<double>(b.t - a.t);
  C_bw = interpolate_rotation(a.C_bw, b.C_bw, s);
  p_w = a.p_w + s * (b.p_w - a.p_w);
}

}  // namespace slvnav::cross_light
