// cross_light_renderer node: truth poses -> camera images at about `rate` Hz.
#include <slvnav_cross_light_image/nodes.hpp>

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
  renderer_ = std::make_unique<Renderer>(sensor, std::move(pattern), style);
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
  clock_.start(jitter_rng_);
  frames_rendered_ = 0;
  if (!write_folder_.empty()) return writer_.open(write_folder_, renderer_->sensor(), rate_hz_);
  return Status::ok();
}

Status CrossLightRendererNode::render_at(Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w, Emitter& out) {
  GrayImage image;
  renderer_->render(cross_light::camera_pose_from_body(renderer_->sensor(), C_bw, p_w), &noise_, image);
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
  clock_.advance(*truth, [&](Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w) {
    if (status) status = render_at(t_exposure, C_bw, p_w, out);
  });
  return status;
}

void CrossLightRendererNode::report_counters(Reporter& reporter) {
  reporter.count("frames_rendered", frames_rendered_);
  reporter.count("frames_outside_truth", clock_.frames_outside_truth());
  reporter.count("truth_out_of_order", clock_.truth_out_of_order());
}

}  // namespace slvnav::cross_light_image
