// cross_light_detector node: camera images -> cross-light observations (paper Section 5, docs/math.md §1, §2.5-2.6).
#include <slvnav_cross_light_image/figure10.hpp>
#include <slvnav_cross_light_image/nodes.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <system_error>

namespace slvnav::cross_light_image {

DetectorSettings detector_settings_from_params(const Params& p) {
  DetectorSettings s;
  s.pyramid_levels = static_cast<int>(p.integer("pyramid_levels"));
  s.canny_low = p.real("canny_low");
  s.canny_high = p.real("canny_high");
  s.hough_threshold = static_cast<int>(p.integer("hough_threshold"));
  s.hough_rho_px = p.real("hough_rho");
  s.hough_theta = p.real("hough_theta");
  s.hough_min_length_px = p.real("hough_min_length");
  s.hough_max_gap_px = p.real("hough_max_gap");
  s.merge_angle = p.real("merge_angle");
  s.merge_distance_px = p.real("merge_distance");
  s.profile_half_width_px = p.real("profile_half_width");
  s.sample_step_px = p.real("sample_step");
  s.min_contrast = p.real("min_contrast");
  s.laser_min_level = p.real("laser_min_level");
  s.laser_min_angle = p.real("laser_min_angle");
  s.support_px = p.real("support");
  s.node_min_angle = p.real("node_min_angle");
  s.track = cross_light::track_gates_from_params(p);
  s.keep_segment = p.boolean("keep_segment");
  return s;
}

Status CrossLightDetectorNode::configure(const Params& params) {
  const cross_light::SensorSettings settings = cross_light::sensor_settings_from_params(params);
  cross_light::SensorConfig sensor;
  if (Status st = cross_light::build_sensor(settings, sensor); !st) return st;
  detector_ = std::make_unique<CrossDetector>(sensor, detector_settings_from_params(params));
  figure10_frames_.clear();
  figure10_folder_ = params.has("figure10_folder") ? params.text("figure10_folder") : std::string();
  if (params.has("figure10_frames")) {
    for (double k : params.reals("figure10_frames")) {
      if (k != std::floor(k))
        return Status::error("figure10_frames: " + std::to_string(k) + " is not a frame index (a whole number >= 0)");
      figure10_frames_.push_back(static_cast<std::int64_t>(k));
    }
    std::sort(figure10_frames_.begin(), figure10_frames_.end());
  }
  const bool has_folder = params.has("figure10_folder");
  if (figure10_frames_.empty() == has_folder)
    return Status::error(has_folder ? "figure10_folder: needs figure10_frames (which frames to draw)"
                                    : "figure10_frames: needs figure10_folder (where the PNGs go)");
  // An empty folder (the YAML cannot write one: `validate --dry-run` clears every output path) draws nothing.
  if (figure10_folder_.empty()) figure10_frames_.clear();
  return Status::ok();
}

Status CrossLightDetectorNode::start(const RunContext& context) {
  if (!detector_) return Status::error("cross_light_detector: start() before a successful configure()");
  count_into(context.reporter);
  detector_->reset_track();
  reason_counts_.fill(0);
  frames_tracked_ = 0;
  tracks_at_start_ = detector_->tracks_started();
  frame_index_ = 0;
  figures_written_ = 0;
  return Status::ok();
}

Status CrossLightDetectorNode::consume(int input_port, const Sample& sample, Emitter& out) {
  const GrayImage* image = std::get_if<GrayImage>(&sample);
  if (input_port != 0 || image == nullptr) return Status::error("cross_light_detector: input 'images' expects images");
  Detection d;
  const DetectReason reason = detector_->detect(*image, d);
  ++reason_counts_[static_cast<int>(reason)];
  const std::int64_t frame = frame_index_++;
  if (std::binary_search(figure10_frames_.begin(), figure10_frames_.end(), frame)) {
    // Drawn now, while the detector holds this frame's Hough pieces and lines (figure10.hpp).
    std::error_code ec;
    std::filesystem::create_directories(figure10_folder_, ec);
    if (ec) return Status::error("figure10_folder: cannot create '" + figure10_folder_ + "': " + ec.message());
    char title[96];
    std::snprintf(title, sizeof title, "frame %lld, t = %.3f s", static_cast<long long>(frame), to_seconds(image->t));
    const std::string file =
        (std::filesystem::path(figure10_folder_) / ("figure10_frame" + std::to_string(frame) + ".png")).string();
    if (Status s = write_figure10(file, *image, *detector_, reason, d, title); !s)
      return Status::error("figure10_folder: " + s.message());
    ++figures_written_;
  }
  if (reason != DetectReason::kOk) return Status::ok();
  if (d.tracked) ++frames_tracked_;
  CrossLightObservation obs;
  obs.t = image->t;
  obs.p0_px = d.p0;
  obs.p1_px = d.p1;
  obs.p2_px = d.p2;
  obs.origin_px = d.origin;
  obs.track = d.track;  // image continuity only; the solver keeps X_o continuous along the track (solver.hpp)
  out.emit(0, obs);
  return Status::ok();
}

void CrossLightDetectorNode::report_counters(Reporter& reporter) {
  for (int r = 0; r < static_cast<int>(DetectReason::kCount); ++r) {
    reporter.count(detect_reason_name(static_cast<DetectReason>(r)), reason_counts_[r]);
  }
  reporter.count("frames_tracked", frames_tracked_);
  reporter.count("tracks_started", detector_->tracks_started() - tracks_at_start_);
  if (!figure10_frames_.empty()) reporter.count("figure10_written", figures_written_);
}

}  // namespace slvnav::cross_light_image
