// cross_light_simulator node: truth poses -> cross-light observations at about `rate` Hz.
#include <slvnav_cross_light/nodes.hpp>

#include <cmath>
#include <string>

namespace slvnav::cross_light {

Status CrossLightSimulatorNode::configure(const Params& params) {
  const SensorSettings settings = sensor_settings_from_params(params);
  SensorConfig sensor;
  if (Status st = build_sensor(settings, sensor); !st) return st;
  apply_mounting_error(params, sensor);

  FloorPattern pattern;
  if (Status st = floor_pattern_from_params(params, pattern); !st) return st;
  if (Status st = clock_.configure(params); !st) return st;
  pixel_noise_ = params.real("pixel_noise");
  keep_segment_ = params.boolean("keep_segment");
  floor_features_ = params.boolean("floor_features");
  feature_max_incidence_ = params.real("feature_max_incidence");
  feature_node_clearance_ = params.real("feature_node_clearance");
  track_gates_ = track_gates_from_params(params);
  model_ = std::make_unique<ForwardModel>(sensor, std::move(pattern));
  return Status::ok();
}

Status CrossLightSimulatorNode::start(const RunContext& context) {
  if (!model_) return Status::error("cross_light_simulator: start() before a successful configure()");
  count_into(context.reporter);
  // One generator for the frame-time jitter and the pixel noise (the clock draws between frames).
  rng_.reseed(context.seed);
  feature_rng_.reseed(stream_seed(context.seed, "floor_features"));
  feature_frames_ = 0;
  clock_.start(rng_);
  tracker_ = FeatureTracker(track_gates_);
  reason_counts_.fill(0);
  return Status::ok();
}

void CrossLightSimulatorNode::render_at(Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w, Emitter& out) {
  // Draw the noise first so the random stream does not depend on which frames turn out valid.
  double noise[8];
  for (double& n : noise) n = pixel_noise_ > 0.0 ? rng_.uniform_symmetric(pixel_noise_) : 0.0;
  const CameraPose pose = camera_pose_from_body(model_->sensor(), C_bw, p_w);
  if (floor_features_) emit_floor_features(t_exposure, pose, out);
  FrameFeatures f;
  const FrameReason reason = model_->render(pose, keep_segment_ ? &tracker_ : nullptr, f);
  ++reason_counts_[static_cast<int>(reason)];
  if (reason != FrameReason::kOk) {
    tracker_.miss();
    return;
  }
  CrossLightObservation obs;
  obs.t = t_exposure + clock_.latency_ns();
  obs.p0_px = f.p0 + Vec2(noise[0], noise[1]);
  obs.p1_px = f.p1 + Vec2(noise[2], noise[3]);
  obs.p2_px = f.p2 + Vec2(noise[4], noise[5]);
  obs.origin_px = f.o + Vec2(noise[6], noise[7]);
  // The track from the pixels the camera delivers, as the detector makes it.
  FrameFeatures seen = f;
  seen.p1 = obs.p1_px;
  seen.p2 = obs.p2_px;
  seen.o = obs.origin_px;
  obs.track = tracker_.accept(seen.track_candidate());
  FeatureTruth truth;
  truth.t = obs.t;
  truth.segment = f.segment;
  truth.x_sign = f.x_sign;
  truth.node_w = f.node_w.head<2>();
  truth.direction = std::atan2(f.dir_w.y(), f.dir_w.x());
  truth.track = obs.track;
  out.emit(0, obs);
  out.emit(1, truth);
}

void CrossLightSimulatorNode::emit_floor_features(Timestamp t_exposure, const CameraPose& pose, Emitter& out) {
  FloorFeatures ff;
  if (!model_->floor_features(pose, feature_max_incidence_, feature_node_clearance_, ff)) return;
  if (ff.nodes_px.empty() && ff.crossings.empty() && !ff.has_centre) return;
  const auto noisy = [&](Vec2& p) {
    if (pixel_noise_ <= 0.0) return;
    p.x() += feature_rng_.uniform_symmetric(pixel_noise_);
    p.y() += feature_rng_.uniform_symmetric(pixel_noise_);
  };
  ff.t = t_exposure + clock_.latency_ns();
  if (ff.has_centre) noisy(ff.centre_px);
  for (Vec2& n : ff.nodes_px) noisy(n);
  for (FloorFeatures::Crossing& c : ff.crossings) noisy(c.px);
  ++feature_frames_;
  out.emit(2, std::move(ff));
}

Status CrossLightSimulatorNode::consume(int input_port, const Sample& sample, Emitter& out) {
  const PoseSample* truth = std::get_if<PoseSample>(&sample);
  if (input_port != 0 || truth == nullptr) {
    return Status::error("cross_light_simulator: input 'truth' expects pose samples");
  }
  clock_.advance(*truth, [&](Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w) {
    render_at(t_exposure, C_bw, p_w, out);
  });
  return Status::ok();
}

void CrossLightSimulatorNode::report_counters(Reporter& reporter) {
  for (int r = 0; r < static_cast<int>(FrameReason::kCount); ++r) {
    reporter.count(frame_reason_name(static_cast<FrameReason>(r)), reason_counts_[r]);
  }
  reporter.count("frames_outside_truth", clock_.frames_outside_truth());
  reporter.count("floor_feature_frames", feature_frames_);
  reporter.count("truth_out_of_order", clock_.truth_out_of_order());
}

}  // namespace slvnav::cross_light
