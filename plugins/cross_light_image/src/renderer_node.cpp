// cross_light_renderer node: truth poses -> camera images at about `rate` Hz.
#include <slvnav_cross_light_image/nodes.hpp>

#include <slvnav/nav_math.hpp>

#include <cmath>
#include <string>

namespace slvnav::cross_light_image {

Status CrossLightRendererNode::configure(const Params& params) {
  const cross_light::SensorSettings settings = cross_light::sensor_settings_from_params(params);
  cross_light::SensorConfig sensor;
  if (Status st = cross_light::build_sensor(settings, sensor); !st) return st;
  cross_light::apply_mounting_error(params, sensor);

  cross_light::FloorPattern pattern;
  if (Status st = cross_light::floor_pattern_from_params(params, pattern); !st) return st;
  if (Status st = clock_.configure(params); !st) return st;

  RenderStyle style;
  style.floor_level = params.real("floor_level");
  style.grid_level = params.real("grid_level");
  style.laser_level = params.real("laser_level");
  style.grid_width_px = params.real("grid_width");
  style.laser_width_px = params.real("laser_width");
  style.blur_sigma_px = params.real("blur_sigma");
  style.noise_sigma = params.real("noise_sigma");
  RenderDefects defects;
  defects.gap_length_m = params.real("gap_length");
  defects.gaps_per_m = params.real("gaps_per_m");
  defects.texture_sigma = params.real("texture_sigma");
  defects.texture_length_m = params.real("texture_length");
  defects.stains_per_m2 = params.real("stains_per_m2");
  defects.stain_radius_m = params.real("stain_radius");
  defects.stain_depth = params.real("stain_depth");
  defects.vignetting = params.real("vignetting");
  defects.gradient = params.real("illumination_gradient");
  defects.speckle_contrast = params.real("speckle_contrast");
  // Cross-parameter limits (the single keys' ranges are checked by the engine from kRendererOwnParams).
  if (defects.gaps_per_m * defects.gap_length_m >= 1.0)
    return Status::error("gap_length_m x gaps_per_m = " + std::to_string(defects.gaps_per_m * defects.gap_length_m) +
                         ": the gaps would cover the whole line; must be < 1");
  // A stain reaches ceil(radius / cell) cells around a floor point's cell: bound the work per pixel.
  if (defects.stain_radius_m * std::sqrt(defects.stains_per_m2) > 10.0)
    return Status::error("stain_radius_m x sqrt(stains_per_m2) = " +
                         std::to_string(defects.stain_radius_m * std::sqrt(defects.stains_per_m2)) +
                         ": stains overlap by more than 10 cells; must be <= 10");
  exposure_s_ = params.real("exposure");
  exposure_samples_ = static_cast<int>(params.integer("exposure_samples"));
  if (exposure_s_ * params.real("rate") > 1.0 && params.choice<int>("frames") == choice_index(cross_light::kFramesChoices, "clock"))
    return Status::error("exposure_s = " + std::to_string(exposure_s_) + " s is longer than the frame period 1 / rate_hz = " +
                         std::to_string(1.0 / params.real("rate")) + " s");
  renderer_ = std::make_unique<Renderer>(sensor, std::move(pattern), style, defects);
  write_folder_ = params.has("write_folder") ? params.text("write_folder") : std::string();
  rate_hz_ = params.real("rate");
  // The engine's output-folder rules, checked before anything runs (a configuration error naming the key).
  if (!write_folder_.empty()) return check_write_folder(write_folder_, "write_folder");
  return Status::ok();
}

Status CrossLightRendererNode::start(const RunContext& context) {
  if (!renderer_) return Status::error("cross_light_renderer: start() before a successful configure()");
  count_into(context.reporter);
  // Independent streams (random.hpp): switching the noise on or off leaves the frame times unchanged.
  jitter_rng_.reseed(stream_seed(context.seed, "timestamp_jitter"));
  noise_.reseed(stream_seed(context.seed, "pixel_noise"));
  speckle_.reseed(stream_seed(context.seed, "laser_speckle"));
  renderer_->set_floor_seeds(FloorSeeds::from_run_seed(context.seed));
  have_prev_truth_ = false;
  clock_.start(jitter_rng_);
  frames_rendered_ = 0;
  if (!write_folder_.empty()) return writer_.open(write_folder_, renderer_->sensor(), rate_hz_);
  return Status::ok();
}

Status CrossLightRendererNode::render_at(Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w,
                                         const PoseSample* prev, const PoseSample& next, Emitter& out) {
  GrayImage image;
  const cross_light::SensorConfig& sensor = renderer_->sensor();
  if (exposure_s_ > 0.0 && prev != nullptr && next.t > prev->t) {
    // The exposure [t - T/2, t + T/2] at the constant body rate and velocity of the two truth samples around the
    // frame (the clock's own interpolation, continued past them when the exposure reaches beyond a sample).
    const double dt = to_seconds(next.t - prev->t);
    const Vec3 rate = so3_log(prev->C_bw.transpose() * next.C_bw) / dt;  // body frame, rad/s
    const Vec3 velocity = (next.p_w - prev->p_w) / dt;
    sub_poses_.resize(static_cast<std::size_t>(exposure_samples_));
    for (int k = 0; k < exposure_samples_; ++k) {
      const double tau = exposure_s_ * ((k + 0.5) / exposure_samples_ - 0.5);  // s from the frame time
      sub_poses_[static_cast<std::size_t>(k)] =
          cross_light::camera_pose_from_body(sensor, C_bw * so3_exp(tau * rate), p_w + tau * velocity);
    }
    renderer_->render(sub_poses_.data(), sub_poses_.size(), &noise_, &speckle_, image);
  } else {
    const cross_light::CameraPose pose = cross_light::camera_pose_from_body(sensor, C_bw, p_w);
    renderer_->render(&pose, 1, &noise_, &speckle_, image);
  }
  image.t = t_exposure + clock_.latency_ns();
  ++frames_rendered_;
  if (writer_.is_open())
    if (Status s = writer_.add(image); !s) return s;
  out.emit(0, std::move(image));
  return Status::ok();
}

Status CrossLightRendererNode::end_of_input() { return writer_.is_open() ? writer_.commit() : Status::ok(); }

void CrossLightRendererNode::stopped() { writer_.abandon(); }

Status CrossLightRendererNode::consume(int input_port, const Sample& sample, Emitter& out) {
  const PoseSample* truth = std::get_if<PoseSample>(&sample);
  if (input_port != 0 || truth == nullptr) return Status::error("cross_light_renderer: input 'truth' expects pose samples");
  Status status = Status::ok();
  const PoseSample* prev = have_prev_truth_ ? &prev_truth_ : nullptr;
  clock_.advance(*truth, [&](Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w) {
    if (status) status = render_at(t_exposure, C_bw, p_w, prev, *truth, out);
  });
  // The clock skips a sample not newer than the previous one; so does the motion.
  if (!have_prev_truth_ || truth->t > prev_truth_.t) {
    prev_truth_ = *truth;
    have_prev_truth_ = true;
  }
  return status;
}

void CrossLightRendererNode::report_counters(Reporter& reporter) {
  reporter.count("frames_rendered", frames_rendered_);
  reporter.count("frames_outside_truth", clock_.frames_outside_truth());
  reporter.count("truth_out_of_order", clock_.truth_out_of_order());
}

}  // namespace slvnav::cross_light_image
