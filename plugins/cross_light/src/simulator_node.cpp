// cross_light_simulator node: truth poses -> cross-light observations at about `rate` Hz.
#include <slvnav_cross_light/nodes.hpp>

#include <cmath>
#include <string>

namespace slvnav::cross_light {

Status CrossLightSimulatorNode::configure(const Params& params) {
  SensorSettings settings;
  if (Status st = sensor_settings_from_params(params, settings); !st) return st;
  SensorConfig sensor;
  if (Status st = build_sensor(settings, sensor); !st) return st;

  FloorPattern pattern;
  if (params.text("pattern") == "segments") {
    if (Status st = FloorPattern::make_segments(params.reals("segments"), pattern); !st) return st;
  } else {
    const double s = params.real("grid_spacing");
    if (!(s > 0.0) || !std::isfinite(s)) return Status::error("grid_spacing_m: must be > 0 (an empty pattern)");
    pattern = FloorPattern::grid(s);
  }

  const double rate = params.real("rate");
  if (!(rate > 0.0) || !std::isfinite(rate)) return Status::error("rate_hz: must be > 0");
  period_ns_ = std::llround(1e9 / rate);
  if (period_ns_ < 1) return Status::error("rate_hz: too high (period below 1 ns)");
  jitter_s_ = params.real("timestamp_jitter");
  if (!(jitter_s_ >= 0.0) || !(jitter_s_ * 1e9 < 0.5 * static_cast<double>(period_ns_))) {
    return Status::error("timestamp_jitter_s = " + std::to_string(jitter_s_) +
                         "; violated constraint: 0 <= timestamp_jitter_s < 0.5 / rate_hz (frames must stay in order)");
  }
  const double latency = params.real("latency");
  if (!(latency >= 0.0) || !std::isfinite(latency)) return Status::error("latency_s: must be >= 0");
  latency_ns_ = from_seconds(latency);
  pixel_noise_ = params.real("pixel_noise");
  if (!(pixel_noise_ >= 0.0) || !std::isfinite(pixel_noise_)) {
    return Status::error("pixel_noise_px = " + std::to_string(pixel_noise_) + "; violated constraint: pixel_noise_px >= 0");
  }
  keep_segment_ = params.boolean("keep_segment");
  model_ = std::make_unique<ForwardModel>(sensor, std::move(pattern));
  return Status::ok();
}

Status CrossLightSimulatorNode::start(const RunContext& context) {
  if (!model_) return Status::error("cross_light_simulator: start() before a successful configure()");
  reporter_ = context.reporter;
  rng_.reseed(context.seed);
  have_truth_ = false;
  last_segment_ = SegmentId{};
  reason_counts_.fill(0);
  truth_out_of_order_ = 0;
  frames_outside_truth_ = 0;
  flushed_ = false;
  return Status::ok();
}

void CrossLightSimulatorNode::schedule_next() {
  const double jitter = jitter_s_ > 0.0 ? rng_.uniform_symmetric(jitter_s_) : 0.0;
  next_exposure_ = next_index_ * period_ns_ + std::llround(jitter * 1e9);
}

void CrossLightSimulatorNode::render_at(Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w, Emitter& out) {
  // Draw the noise first so the random stream does not depend on which frames turn out valid.
  double noise[8];
  for (double& n : noise) n = pixel_noise_ > 0.0 ? rng_.uniform_symmetric(pixel_noise_) : 0.0;
  const CameraPose pose = camera_pose_from_body(model_->sensor(), C_bw, p_w);
  FrameFeatures f;
  const FrameReason reason = model_->render(pose, keep_segment_ ? &last_segment_ : nullptr, f);
  ++reason_counts_[static_cast<int>(reason)];
  if (reason != FrameReason::kOk) return;
  last_segment_ = f.segment;
  CrossLightObservation obs;
  obs.t = t_exposure + latency_ns_;
  obs.p0_px = f.p0 + Vec2(noise[0], noise[1]);
  obs.p1_px = f.p1 + Vec2(noise[2], noise[3]);
  obs.p2_px = f.p2 + Vec2(noise[4], noise[5]);
  obs.origin_px = f.o + Vec2(noise[6], noise[7]);
  obs.segment = f.segment;
  obs.x_sign = f.x_sign;
  out.emit(0, obs);
}

Status CrossLightSimulatorNode::consume(int input_port, const Sample& sample, Emitter& out) {
  const PoseSample* truth = std::get_if<PoseSample>(&sample);
  if (input_port != 0 || truth == nullptr) {
    return Status::error("cross_light_simulator: input 'truth' expects pose samples");
  }
  if (!have_truth_) {
    have_truth_ = true;
    prev_truth_ = *truth;
    // The first frame is the first multiple of the period at or after the first truth sample.
    next_index_ = truth->t >= 0 ? (truth->t + period_ns_ - 1) / period_ns_ : -((-truth->t) / period_ns_);
    schedule_next();
  } else if (truth->t < prev_truth_.t) {
    ++truth_out_of_order_;
    return Status::ok();
  }
  const PoseSample& a = prev_truth_;
  const PoseSample& b = *truth;
  while (next_exposure_ <= b.t) {
    if (next_exposure_ < a.t) {
      ++frames_outside_truth_;  // jittered before the first truth sample: no pose to take
    } else if (b.t == a.t) {
      render_at(next_exposure_, b.C_bw, b.p_w, out);
    } else {
      // The pose at the exposure time, interpolated between the two truth samples around it.
      const double s = static_cast<double>(next_exposure_ - a.t) / static_cast<double>(b.t - a.t);
      render_at(next_exposure_, interpolate_rotation(a.C_bw, b.C_bw, s), a.p_w + s * (b.p_w - a.p_w), out);
    }
    ++next_index_;
    schedule_next();
  }
  prev_truth_ = b;
  return Status::ok();
}

void CrossLightSimulatorNode::flush_counters() {
  if (flushed_ || reporter_ == nullptr) return;
  for (int r = 0; r < static_cast<int>(FrameReason::kCount); ++r) {
    reporter_->count(frame_reason_name(static_cast<FrameReason>(r)), reason_counts_[r]);
  }
  reporter_->count("frames_outside_truth", frames_outside_truth_);
  reporter_->count("truth_out_of_order", truth_out_of_order_);
  flushed_ = true;
}

Status CrossLightSimulatorNode::finish(Emitter& out) {
  (void)out;
  flush_counters();
  return Status::ok();
}

void CrossLightSimulatorNode::stop() { flush_counters(); }

}  // namespace slvnav::cross_light
