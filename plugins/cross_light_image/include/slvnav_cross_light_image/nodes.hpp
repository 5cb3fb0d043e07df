// The two node types of the slvnav_cross_light_image plugin library (registered in register.cpp):
//   cross_light_renderer  truth (pose)    -> images (image): the downward camera's view at about `rate` Hz
//   cross_light_detector  images (image)  -> observations (cross_light): paper Section 5 feature extraction
// (the third type, image_folder, is in image_folder.hpp). The renderer optionally records its frames
// (write_folder, cam_folder_writer.hpp); the detector optionally draws Figure 10 for chosen frames (figure10.hpp).
// Both declare the sensor parameters of cross_light_simulator / cross_light_solver (cross_light::kSensorParams),
// so one YAML anchor configures the renderer, the detector and the solver alike. The engine calls configure()
// once with SI values, start() with the RunContext (seed, reporter), consume() per input sample in time order,
// finish() and stop(). Counters are accumulated locally and reported once per run (CountingSource).
#pragma once

#include <slvnav/counting_source.hpp>
#include <slvnav/plugin.hpp>
#include <slvnav/random.hpp>
#include <slvnav_slv_geometry/exposure_clock.hpp>
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav_slv_geometry/sensor.hpp>
#include <slvnav_cross_light_image/cam_folder_writer.hpp>
#include <slvnav_cross_light_image/detector.hpp>
#include <slvnav_cross_light_image/renderer.hpp>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace slvnav::cross_light_image {

inline constexpr ParamSpec kRendererOwnParams[] = {
    {"floor_level", ParamType::kReal, "", "25", 0, 255, 0, nullptr, "grey level of the floor"},
    {"grid_level", ParamType::kReal, "", "110", 0, 255, 0, nullptr,
     "grey level of the pattern lines (bright lines on a dark floor)", 0, "> floor_level"},
    {"laser_level", ParamType::kReal, "", "235", 0, 255, 0, nullptr,
     "grey level of the laser lines (the brightest)", 0, "> grid_level"},
    {"grid_width", ParamType::kReal, "px", "2.5", 0.5, 50, 0, nullptr, "full width of the pattern lines"},
    {"laser_width", ParamType::kReal, "px", "3", 0.5, 50, 0, nullptr, "full width of the laser lines"},
    {"blur_sigma", ParamType::kReal, "px", "0", 0, 20, 0, nullptr, "Gaussian blur sigma before the noise; 0 = none"},
    {"noise_sigma", ParamType::kReal, "", "0", 0, 100, 0, nullptr,
     "Gaussian pixel noise sigma in grey levels (one draw per pixel); 0 = none"},
    // Defects of a real floor and camera (RenderDefects; all off by default).
    {"gap_length", ParamType::kReal, "m", "0", 0, 10, 0, nullptr,
     "broken pattern lines: length of each gap on the floor; 0 = none"},
    {"gaps_per_m", ParamType::kReal, "", "0", 0, 1000, 0, nullptr,
     "broken pattern lines: gaps per metre of line (one per 1 / gaps_per_m, fixed to the floor); 0 = none"},
    {"texture_sigma", ParamType::kReal, "", "0", 0, 100, 0, nullptr,
     "floor texture: RMS of the floor's albedo field in grey levels; 0 = none"},
    {"texture_length", ParamType::kReal, "m", "0.1", 0, 100, 0, nullptr,
     "floor texture: correlation length (value-noise lattice spacing) on the floor", kMinExclusive},
    {"stains_per_m2", ParamType::kReal, "", "0", 0, 1000, 0, nullptr, "stains: mean number per square metre of floor; 0 = none"},
    {"stain_radius", ParamType::kReal, "m", "0.1", 0, 10, 0, nullptr, "stains: radius on the floor", kMinExclusive},
    {"stain_depth", ParamType::kReal, "", "0", 0, 1, 0, nullptr,
     "stains: fraction of the reflectance lost at a stain's centre (0-1); 0 = none"},
    {"vignetting", ParamType::kReal, "", "0", 0, 1, 0, nullptr,
     "illumination: weight of the cos^4 falloff, I = 1 - a + a cos^4(theta); 0 = none"},
    {"illumination_gradient", ParamType::kReal, "", "0", -1, 1, 0, nullptr,
     "illumination: relative brightness change from the left to the right image edge; 0 = none"},
    {"exposure", ParamType::kReal, "s", "0", 0, 1, 0, nullptr,
     "motion blur: exposure time centred on the frame time, the mean of exposure_samples sub-renders; 0 = none"},
    {"exposure_samples", ParamType::kInt, "", "16", 2, 256, 0, nullptr,
     "motion blur: sub-renders spread evenly over the exposure"},
    {"speckle_contrast", ParamType::kReal, "", "0", 0, 1, 0, nullptr,
     "laser speckle: standard deviation / mean of the laser light per pixel (log-normal); 0 = none"},
    {"write_folder", ParamType::kPath, "", "", kNoMin, kNoMax, 0, nullptr,
     "also write every frame into this folder in EuRoC's camera layout (data.csv, data/<t>.png, sensor.yaml), "
     "swapped in whole at the end of the run; image_folder reads it back", kOutputPath},
};
inline constexpr auto kRendererParams = cross_light::concat_params(
    cross_light::kSensorParams, cross_light::kMountingErrorParams, cross_light::kFloorPatternParams,
    cross_light::kExposureClockParams, kRendererOwnParams);
inline constexpr PortDecl kRendererInputs[] = {{"truth", SampleKind::kPose}};
inline constexpr PortDecl kRendererOutputs[] = {{"images", SampleKind::kImage}};

/// Renders the camera image at each frame time from the truth pose interpolated to the exposure time (linear
/// position, geodesic attitude), like cross_light_simulator.
class CrossLightRendererNode final : public CountingSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  Status consume(int input_port, const Sample& sample, Emitter& out) override;
  const Renderer* renderer() const { return renderer_.get(); }

 private:
  /// Commits the write_folder recording (when set) after the last frame.
  Status end_of_input() override;
  /// Drops an uncommitted recording (a failed run leaves no folder behind).
  void stopped() override;
  /// `prev`, `next`: the truth samples around the frame, for the motion over the exposure (prev nullptr: none yet).
  Status render_at(Timestamp t_exposure, const Mat3& C_bw, const Vec3& p_w, const PoseSample* prev,
                   const PoseSample& next, Emitter& out);
  void report_counters(Reporter& reporter) override;

  std::unique_ptr<Renderer> renderer_;
  double exposure_s_ = 0.0;  ///< motion blur; 0 = one render at the frame pose
  int exposure_samples_ = 16;
  std::vector<cross_light::CameraPose> sub_poses_;
  bool have_prev_truth_ = false;
  PoseSample prev_truth_;  ///< the truth sample before the current one (motion over the exposure)
  cross_light::ExposureClock clock_;
  std::string write_folder_;  ///< "" = none
  double rate_hz_ = 0.0;
  CamFolderWriter writer_;

  Xoshiro256 jitter_rng_;
  NormalStream noise_;
  NormalStream speckle_;
  std::int64_t frames_rendered_ = 0;
};

inline constexpr ParamSpec kDetectorOwnParams[] = {
    {"pyramid_levels", ParamType::kInt, "", "1", 0, kMaxPyramidLevels, 0, nullptr,
     "Canny + Hough on the image halved this many times (speed); the sub-pixel refinement uses the full image"},
    {"canny_low", ParamType::kReal, "", "40", 0, kNoMax, 0, nullptr, "Canny lower hysteresis threshold",
     kMinExclusive, "<= canny_high"},
    {"canny_high", ParamType::kReal, "", "120", 0, kNoMax, 0, nullptr, "Canny upper hysteresis threshold"},
    {"hough_threshold", ParamType::kInt, "", "30", 1, 100000, 0, nullptr, "HoughLinesP accumulator threshold"},
    {"hough_rho", ParamType::kReal, "px", "1", 0, 100, 0, nullptr, "HoughLinesP distance resolution", kMinExclusive},
    {"hough_theta", ParamType::kReal, "deg", "2", 0, 90, 0, nullptr, "HoughLinesP angle resolution", kMinExclusive},
    {"hough_min_length", ParamType::kReal, "px", "25", 0, kNoMax, 0, nullptr, "shortest Hough piece"},
    {"hough_max_gap", ParamType::kReal, "px", "8", 0, kNoMax, 0, nullptr, "largest gap bridged inside a piece"},
    {"merge_angle", ParamType::kReal, "deg", "3", 0, 45, 0, nullptr,
     "pieces closer than this in direction and within merge_distance_px are one line"},
    {"merge_distance", ParamType::kReal, "px", "4", 0, kNoMax, 0, nullptr,
     "largest offset of a piece's end points from another piece's line to merge them", kMinExclusive},
    {"profile_half_width", ParamType::kReal, "px", "5", 2, 31, 0, nullptr,
     "half length of the intensity profile across a line (sub-pixel refinement); it must span a merged line's "
     "uncertainty", 0, "> merge_distance"},
    {"sample_step", ParamType::kReal, "px", "3", 0.5, kNoMax, 0, nullptr, "spacing of the profiles along a line"},
    {"min_contrast", ParamType::kReal, "", "20", 0, 255, 0, nullptr, "least ridge height above its profile's minimum"},
    {"laser_min_level", ParamType::kReal, "", "170", 0, 255, 0, nullptr,
     "grey level a laser line's median ridge peak must reach (between the grid and the laser levels)", 0,
     "> min_contrast"},
    {"laser_min_angle", ParamType::kReal, "deg", "30", 0, 90, 0, nullptr, "least angle between the two laser lines"},
    {"support", ParamType::kReal, "px", "12", 0, kNoMax, 0, nullptr,
     "an intersection is used only within this of where both lines were seen"},
    {"node_min_angle", ParamType::kReal, "deg", "30", 0, 90, 0, nullptr,
     "a node is a crossing of the segment with a line at least this far from it in angle"},
    {"keep_segment", ParamType::kBool, "", "true", 0, 0, 0, nullptr,
     "keep the tracked segment and node while they pass the gates (else: the largest triangle every frame)"},
    {"figure10_frames", ParamType::kRealVector, "", "", 0, 1.0e9, 0, nullptr,
     "frames (0-based index of the images this node receives) to draw as the paper's Figure 10 into figure10_folder"},
    {"figure10_folder", ParamType::kPath, "", "", kNoMin, kNoMax, 0, nullptr,
     "folder for the Figure 10 overlays figure10_frame<K>.png (created if missing); needs figure10_frames",
     kOutputPath},
};
inline constexpr auto kDetectorParams =
    cross_light::concat_params(cross_light::kSensorParams, kDetectorOwnParams, cross_light::kTrackParams);
inline constexpr PortDecl kDetectorInputs[] = {{"images", SampleKind::kImage}};
inline constexpr PortDecl kDetectorOutputs[] = {{"observations", SampleKind::kCrossLight}};

/// Reads the detector's own parameters (checked and SI by the engine, kDetectorParams) into settings.
DetectorSettings detector_settings_from_params(const Params& params);

/// Paper Section 5 on every image: features and an image-tracked identity for cross_light_solver.
class CrossLightDetectorNode final : public CountingSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  Status consume(int input_port, const Sample& sample, Emitter& out) override;

  CrossDetector* detector() { return detector_.get(); }

 private:
  void report_counters(Reporter& reporter) override;

  std::unique_ptr<CrossDetector> detector_;
  std::vector<std::int64_t> figure10_frames_;  ///< sorted
  std::string figure10_folder_;
  std::int64_t frame_index_ = 0;  ///< images consumed since start()
  std::int64_t figures_written_ = 0;
  std::array<std::int64_t, static_cast<int>(DetectReason::kCount)> reason_counts_{};
  std::int64_t frames_tracked_ = 0;
  std::int64_t tracks_at_start_ = 0;
};

}  // namespace slvnav::cross_light_image
