// Node behaviour: degenerate frames give no observation and a counted reason (never NaN), the detector's image
// tracks against the truth, bad parameters are configuration errors naming the key, the renderer gives the same
// bytes for the same seed, and the module exports its manifest.
#include "image_test_support.hpp"

#include <slvnav/register.hpp>
#include <slvnav/testing.hpp>
#include <slvnav_cross_light_image/image_folder.hpp>
#include <slvnav_cross_light_image/nodes.hpp>

#include <gtest/gtest.h>

#include <set>

#include <dlfcn.h>

#include <cstdio>
#include <cstring>
#include <vector>

namespace slvnav::cross_light_image::test {
namespace {

using slvnav::testing::param_errors;
using slvnav::testing::params_from_yaml;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;

/// The nodes' Params as the engine hands them for the YAML lines `yaml` (keys with units), defaults elsewhere.
Params renderer_params(const std::string& yaml = "") { return params_from_yaml(kRendererParams.items, yaml); }
Params detector_params() { return params_from_yaml(kDetectorParams.items); }

/// "[a, b, ...]" with every digit of the doubles: a vector parameter's YAML text.
std::string yaml_list(const std::vector<double>& v) {
  std::string text = "[";
  char number[32];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(number, sizeof number, "%.17g", v[i]);
    text += (i ? ", " : "") + std::string(number);
  }
  return text + "]";
}

GrayImage render_with(const Params& params, const Mat3& C_bw, const Vec3& p_w) {
  CrossLightRendererNode node;
  EXPECT_TRUE(node.configure(params).is_ok());
  GrayImage img;
  NormalStream noise(1);
  const_cast<Renderer*>(node.renderer())
      ->render(cross_light::camera_pose_from_body(node.renderer()->sensor(), C_bw, p_w), &noise, img);
  return img;
}

// Runs one image through a detector node; returns the observations and the counters.
std::vector<CrossLightObservation> detect_one(const Params& params, const GrayImage& img, RecordingReporter& rep) {
  CrossLightDetectorNode node;
  EXPECT_TRUE(node.configure(params).is_ok());
  RunContext ctx;
  ctx.reporter = &rep;
  EXPECT_TRUE(node.start(ctx).is_ok());
  RecordingEmitter out;
  EXPECT_TRUE(node.consume(0, img, out).is_ok());
  EXPECT_TRUE(node.finish(out).is_ok());
  return out.of<CrossLightObservation>();
}

TEST(Degenerate, BlankImageHasNoLines) {
  // Below the floor: nothing to see.
  const GrayImage img = render_with(renderer_params(), Mat3::Identity(), Vec3(0, 0, -1.0));
  RecordingReporter rep;
  EXPECT_TRUE(detect_one(detector_params(), img, rep).empty());
  EXPECT_EQ(rep.counter("frames_no_lines"), 1);
  EXPECT_EQ(rep.counter("frames_detected"), 0);
}

TEST(Degenerate, WrongImageSizeIsCounted) {
  GrayImage img;
  img.width = 320;
  img.height = 240;
  img.stride = 320;
  img.pixels.assign(320 * 240, 0);
  RecordingReporter rep;
  EXPECT_TRUE(detect_one(detector_params(), img, rep).empty());
  EXPECT_EQ(rep.counter("frames_bad_image"), 1);
}

TEST(Degenerate, GridWithoutABrightCrossHasNoCross) {
  // A laser as dim as the grid cannot be told from it (paper step 1 needs the two brightest lines).
  const GrayImage img =
      render_with(renderer_params("laser_level: 120"), dcm_from_euler(0, 0, 0.2), Vec3(0.3, 0.4, 2.0));
  RecordingReporter rep;
  EXPECT_TRUE(detect_one(detector_params(), img, rep).empty());
  EXPECT_EQ(rep.counter("frames_no_cross"), 1);
}

TEST(Degenerate, CrossWithoutSegmentHasNoSegment) {
  // Only a segment far outside the view: the detector sees the laser cross and nothing else.
  const Params rp = renderer_params("pattern: segments\nsegments_m: [50, 50, 51, 50]");
  const GrayImage img = render_with(rp, dcm_from_euler(0, 0, 0.2), Vec3(0.3, 0.4, 2.0));
  RecordingReporter rep;
  EXPECT_TRUE(detect_one(detector_params(), img, rep).empty());
  EXPECT_EQ(rep.counter("frames_no_segment"), 1);
}

TEST(Degenerate, SegmentThroughTheCrossCentreIsDegenerate) {
  // Level camera at 2 m, yaw 0: P0 is on the floor 0.2 m along camera x, i.e. at body -y (C_cb of docs/math.md §0), so
  // a world line through P0 has h = 0; a short crossing piece 0.5 m away gives it a node without itself reaching
  // the laser lines (which are 0.5 m away from that line there, at 45 deg).
  const cross_light::SensorConfig sensor = sensor_a();
  const Mat3 C_bw = Mat3::Identity();
  const Vec3 p_w(0.0, 0.0, 2.0);
  const cross_light::CameraPose pose = cross_light::camera_pose_from_body(sensor, C_bw, p_w);
  const Vec3 L_w = pose.p_w + pose.C_cw * sensor.exit_c;
  const Vec3 a_w = pose.C_cw * sensor.axis_c;
  const Vec3 P0_w = L_w + (-L_w.z() / a_w.z()) * a_w;
  const std::vector<double> segments = {P0_w.x() - 2.0, P0_w.y(),       P0_w.x() + 2.0, P0_w.y(),  // through P0
                                        P0_w.x() + 0.5, P0_w.y() - 0.3, P0_w.x() + 0.5, P0_w.y() + 0.3};
  const Params rp = renderer_params("pattern: segments\nsegments_m: " + yaml_list(segments));
  const GrayImage img = render_with(rp, C_bw, p_w);
  RecordingReporter rep;
  EXPECT_TRUE(detect_one(detector_params(), img, rep).empty());
  EXPECT_EQ(rep.counter("frames_degenerate"), 1);
}

TEST(Degenerate, ManyRandomPosesNeverGiveNonFiniteFeatures) {
  // Heights 0.3-12 m, tilts up to 50 deg: whatever the detector emits is finite and inside the image.
  const cross_light::SensorConfig sensor = sensor_a();
  Renderer renderer(sensor, cross_light::FloorPattern::grid(1.0), RenderStyle{});
  CrossDetector detector(sensor, DetectorSettings{});
  Xoshiro256 rng(5);
  GrayImage img;
  int counts[static_cast<int>(DetectReason::kCount)] = {};
  for (int i = 0; i < 300; ++i) {
    const BodyPose b = random_pose(rng, 0.3 + 11.7 * rng.uniform01(), 50.0);
    renderer.render(cross_light::camera_pose_from_body(sensor, b.C_bw, b.p_w), nullptr, img);
    Detection d;
    const DetectReason r = detector.detect(img, d);
    ++counts[static_cast<int>(r)];
    if (r != DetectReason::kOk) continue;
    for (const Vec2& p : {d.p0, d.p1, d.p2, d.origin}) {
      ASSERT_TRUE(p.allFinite());
      EXPECT_TRUE(cross_light::inside_image(sensor.camera, p, 0.0));
    }
    EXPECT_NE(d.track, 0u);
  }
  EXPECT_GT(counts[0], 30);  // some frames are usable ...
  EXPECT_GT(counts[static_cast<int>(DetectReason::kNoCross)] + counts[static_cast<int>(DetectReason::kDegenerate)] +
                counts[static_cast<int>(DetectReason::kNoSegment)],
            30);  // ... and many are not, for counted reasons
}

// Every cause of a frame without an observation is a counter of the node, reported in every run (0 included), under
// distinct names: one node run over five frames with five different outcomes counts each once, and the reason
// counters add up to the frames received.
TEST(Degenerate, NodeCountsEveryReasonUnderItsOwnName) {
  GrayImage wrong_size;
  wrong_size.width = 320;
  wrong_size.height = 240;
  wrong_size.stride = 320;
  wrong_size.pixels.assign(320 * 240, 0);
  const Mat3 C = dcm_from_euler(0, 0, 0.2);
  const std::vector<GrayImage> frames = {
      wrong_size,                                                                             // frames_bad_image
      render_with(renderer_params(), Mat3::Identity(), Vec3(0, 0, -1.0)),                     // frames_no_lines
      render_with(renderer_params("laser_level: 120"), C, Vec3(0.3, 0.4, 2.0)),               // frames_no_cross
      render_with(renderer_params("pattern: segments\nsegments_m: [50, 50, 51, 50]"), C, Vec3(0.3, 0.4, 2.0)),
      render_with(renderer_params(), C, Vec3(0.3, 0.4, 2.0)),                                 // frames_detected
  };
  CrossLightDetectorNode node;
  ASSERT_TRUE(node.configure(detector_params()).is_ok());
  RecordingReporter rep;
  RunContext ctx;
  ctx.reporter = &rep;
  ASSERT_TRUE(node.start(ctx).is_ok());
  RecordingEmitter out;
  for (const GrayImage& img : frames) ASSERT_TRUE(node.consume(0, img, out).is_ok());
  ASSERT_TRUE(node.finish(out).is_ok());
  EXPECT_EQ(out.of<CrossLightObservation>().size(), 1u);
  std::set<std::string> names;
  std::int64_t total = 0;
  for (int r = 0; r < static_cast<int>(DetectReason::kCount); ++r) {
    const std::string name = detect_reason_name(static_cast<DetectReason>(r));
    EXPECT_EQ(name.rfind("frames_", 0), 0u) << name;
    EXPECT_NE(name, "frames_unknown");
    EXPECT_TRUE(names.insert(name).second) << name << " twice";
    EXPECT_EQ(rep.counters.count(name), 1u) << name << " is not reported";
    total += rep.counter(name);
  }
  EXPECT_EQ(total, static_cast<std::int64_t>(frames.size()));
  for (const char* name : {"frames_bad_image", "frames_no_lines", "frames_no_cross", "frames_no_segment",
                           "frames_detected"}) {
    EXPECT_EQ(rep.counter(name), 1) << name;
  }
  EXPECT_EQ(rep.counter("frames_overlap"), 0);
  EXPECT_EQ(rep.counter("frames_degenerate"), 0);
}

TEST(Detector, TracksFollowImageContinuityAndAgreeWithTheTruth) {
  // A 1 m/s pass at 2 m with a slow yaw turn, clean renders at 10 Hz: every detection has a non-zero track
  // (cross_light::FeatureTracker, the simulator's), and consecutive detections share a track exactly when the grid
  // line and node they show (identified from the truth pose, image_test_support.hpp) are the same, except across
  // more than track_max_missed frames without a detection, after which the track has ended whatever the truth.
  const cross_light::SensorConfig sensor = sensor_a();
  const cross_light::ForwardModel model(sensor, cross_light::FloorPattern::grid(1.0));
  Renderer renderer(sensor, cross_light::FloorPattern::grid(1.0), RenderStyle{});
  for (bool keep : {true, false}) {
    DetectorSettings ds;
    ds.keep_segment = keep;
    CrossDetector detector(sensor, ds);
    GrayImage img;
    struct Seen {
      int frame;
      TrackId track;
      Vec3 key;  // node x, node y, family (0: line x = const, 1: line y = const)
      bool tracked;
    };
    std::vector<Seen> seen;
    for (int k = 0; k < 150; ++k) {
      const double t = 0.1 * k;
      const Mat3 C_bw = dcm_from_euler(0.02, -0.01, 0.1 + 0.02 * t);
      const Vec3 p_w(0.2 + 1.0 * t, 0.3 + 0.3 * t, 2.0);
      const cross_light::CameraPose pose = cross_light::camera_pose_from_body(sensor, C_bw, p_w);
      renderer.render(pose, nullptr, img);
      Detection d;
      if (detector.detect(img, d) != DetectReason::kOk) continue;
      ASSERT_NE(d.track, 0u) << k;
      cross_light::FrameFeatures f;
      double miss = 0.0;
      ASSERT_TRUE(truth_for_detection(model, pose, d, detector.lines(), f, miss)) << k;
      ASSERT_LT(miss, 0.05) << k << ": the detection is on a grid node";
      const double family = std::abs(f.dir_w.y()) > std::abs(f.dir_w.x()) ? 0.0 : 1.0;
      seen.push_back({k, d.track, Vec3(std::round(f.node_w.x()), std::round(f.node_w.y()), family), d.tracked});
    }
    ASSERT_GT(seen.size(), 120u) << keep;
    int kept = 0, changed = 0, after_gap = 0;
    for (std::size_t i = 1; i < seen.size(); ++i) {
      const bool same_track = seen[i].track == seen[i - 1].track;
      const bool same_truth = seen[i].key == seen[i - 1].key;
      const bool gap = seen[i].frame - seen[i - 1].frame > ds.track.max_missed + 1;
      after_gap += gap;
      if (gap) {
        EXPECT_FALSE(same_track) << "keep " << keep << " frame " << seen[i].frame << ": the track outlived the gap";
      } else {
        EXPECT_EQ(same_track, same_truth) << "keep " << keep << " frame " << seen[i].frame << ": tracks "
                                          << seen[i - 1].track << " -> " << seen[i].track;
      }
      EXPECT_EQ(seen[i].tracked, same_track) << i;
      kept += same_track;
      changed += !same_track;
    }
    std::printf("detector, keep_segment %d: %d detections of 150 frames, %d kept, %d new tracks (%d after a gap of "
                "more than track_max_missed frames); tracks started %lld\n",
                static_cast<int>(keep), static_cast<int>(seen.size()), kept, changed, after_gap,
                static_cast<long long>(detector.tracks_started()));
    EXPECT_GT(changed, 5) << keep;
    EXPECT_GT(kept, 50) << keep;
    EXPECT_EQ(detector.tracks_started(), changed + 1) << keep;
  }
}

/// The node's configure() message for its defaults with the YAML lines `yaml`, or "<ok>".
template <typename Node, std::size_t N>
std::string configure_error(const ParamSpec (&specs)[N], const std::string& yaml) {
  Node node;
  const Status st = node.configure(params_from_yaml(specs, yaml));
  return st.is_ok() ? std::string("<ok>") : st.message();
}

// What the declarations bound or tie together (ranges, the ordering rules between levels and widths), the engine
// refuses, naming the key and the violated constraint; what no declaration can say (the jitter against the rate, a
// light plane through the camera centre), the node does.
TEST(Params, BadRendererParametersNameTheKey) {
  const auto& specs = kRendererParams.items;
  EXPECT_NE(param_errors(specs, "laser_level: 100")
                .find("laser_level = 100 and grid_level = 110; violated constraint: laser_level > grid_level"),
            std::string::npos);
  EXPECT_NE(param_errors(specs, "grid_level: 10")
                .find("grid_level = 10 and floor_level = 25; violated constraint: grid_level > floor_level"),
            std::string::npos);
  EXPECT_NE(configure_error<CrossLightRendererNode>(specs, "timestamp_jitter_s: 0.06").find("timestamp_jitter_s"),
            std::string::npos);
  EXPECT_NE(param_errors(specs, "grid_spacing_m: 0")
                .find("grid_spacing_m = 0; violated constraint: grid_spacing_m >= 0.001"),
            std::string::npos);
  EXPECT_NE(param_errors(specs, "hfov_deg: 0").find("hfov_deg = 0; violated constraint: 0 < hfov_deg < 180"),
            std::string::npos);
  EXPECT_EQ(configure_error<CrossLightRendererNode>(specs, "noise_sigma: 3"), "<ok>");
}

TEST(Params, BadDetectorParametersNameTheKey) {
  const auto& specs = kDetectorParams.items;
  EXPECT_NE(param_errors(specs, "canny_low: 200")
                .find("canny_low = 200 and canny_high = 120; violated constraint: canny_low <= canny_high"),
            std::string::npos);
  EXPECT_NE(param_errors(specs, "profile_half_width_px: 3")
                .find("profile_half_width_px = 3 and merge_distance_px = 4; violated constraint: "
                      "profile_half_width_px > merge_distance_px"),
            std::string::npos);
  EXPECT_NE(param_errors(specs, "pyramid_levels: 5")
                .find("pyramid_levels = 5; violated constraint: 0 <= pyramid_levels <= " +
                      std::to_string(kMaxPyramidLevels)),
            std::string::npos);
  EXPECT_NE(param_errors(specs, "hough_theta_deg: 0")
                .find("hough_theta_deg = 0; violated constraint: 0 < hough_theta_deg <= 90"),
            std::string::npos);
  EXPECT_NE(param_errors(specs, "laser_min_level: 10")
                .find("laser_min_level = 10 and min_contrast = 20; violated constraint: laser_min_level > min_contrast"),
            std::string::npos);
  EXPECT_NE(configure_error<CrossLightDetectorNode>(specs, "plane_1: [1, 0, 0, 0]").find("plane_1"),
            std::string::npos);
  EXPECT_EQ(configure_error<CrossLightDetectorNode>(specs, "keep_segment: false"), "<ok>");
}

std::vector<GrayImage> render_run(std::uint64_t seed) {
  CrossLightRendererNode node;
  EXPECT_TRUE(node.configure(renderer_params("noise_sigma: 5\nblur_sigma_px: 0.7")).is_ok());
  RecordingReporter rep;
  RunContext ctx;
  ctx.seed = seed;
  ctx.reporter = &rep;
  EXPECT_TRUE(node.start(ctx).is_ok());
  RecordingEmitter out;
  for (int k = 0; k <= 25; ++k) {
    PoseSample truth;
    truth.t = k * (kNanosPerSecond / 50);
    truth.C_bw = rot_z(0.1 + 0.01 * k);
    truth.p_w = Vec3(0.02 * k, 0.3, 2.0);
    EXPECT_TRUE(node.consume(0, truth, out).is_ok());
  }
  EXPECT_TRUE(node.finish(out).is_ok());
  EXPECT_EQ(rep.counter("frames_rendered"), static_cast<std::int64_t>(out.samples.size()));
  return out.of<GrayImage>();
}

TEST(Renderer, SameSeedSameBytesOtherSeedOtherNoise) {
  const std::vector<GrayImage> a = render_run(42), b = render_run(42), c = render_run(43);
  ASSERT_EQ(a.size(), 5u);  // t = 0, 0.1, ..., 0.4 s (jitter 5 ms keeps them inside [0, 0.5 s])
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t);
    EXPECT_EQ(a[i].pixels, b[i].pixels) << "frame " << i;
    EXPECT_EQ(a[i].width, 640);
    EXPECT_EQ(a[i].height, 480);
    EXPECT_EQ(a[i].stride, 640);
  }
  ASSERT_EQ(c.size(), a.size());
  EXPECT_NE(a[0].pixels, c[0].pixels);
}

TEST(Renderer, LinesAreDrawnWhereTheForwardModelProjectsThem) {
  // Independent of the detector: at the noise-free pixels of p0, p1, p2 and O_o the image is a bright line (laser
  // or crossing), and 6 px beside a grid line it is the floor.
  const cross_light::SensorConfig sensor = sensor_a();
  const cross_light::ForwardModel model(sensor, cross_light::FloorPattern::grid(1.0));
  Renderer renderer(sensor, cross_light::FloorPattern::grid(1.0), RenderStyle{});
  const cross_light::CameraPose pose =
      cross_light::camera_pose_from_body(sensor, dcm_from_euler(0.05, -0.03, 0.3), Vec3(0.4, 0.2, 2.0));
  cross_light::FrameFeatures f;
  ASSERT_EQ(model.render(pose, nullptr, f), cross_light::FrameReason::kOk);
  GrayImage img;
  renderer.render(pose, nullptr, img);
  auto at = [&](const Vec2& p) {
    return img.pixels[static_cast<std::size_t>(std::lround(p.y())) * 640 + static_cast<std::size_t>(std::lround(p.x()))];
  };
  const RenderStyle style;
  EXPECT_GE(at(f.p0), style.laser_level - 40);
  EXPECT_GE(at(f.p1), style.laser_level - 40);
  EXPECT_GE(at(f.p2), style.laser_level - 40);
  EXPECT_GE(at(f.o), style.grid_level - 25);
  EXPECT_LT(at(f.o), style.laser_level - 40);  // a grid crossing, not a laser
  // Beside the node, off both grid lines through it (along the diagonal between them).
  const Vec2 beside = f.o + Vec2(6.0, 6.0);
  EXPECT_LE(at(beside), style.floor_level + 1);
}

TEST(Manifest, ModuleExportsTheThreeTypes) {
  const std::string path = std::string(SLVNAV_BINARY_DIR) + "/plugins/slvnav_cross_light_image.so";
  void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  using ManifestFn = const abi::Manifest* (*)();
  auto manifest_fn = reinterpret_cast<ManifestFn>(dlsym(lib, "slvnav_plugin_manifest"));
  ASSERT_NE(manifest_fn, nullptr);
  const abi::Manifest* m = manifest_fn();
  ASSERT_EQ(m->entry_count, 3u);
  EXPECT_STREQ(m->fingerprint, SLVNAV_BUILD_FINGERPRINT);
  EXPECT_STREQ(m->entries[0].type_name, "cross_light_renderer");
  EXPECT_STREQ(m->entries[1].type_name, "cross_light_detector");
  EXPECT_EQ(m->entries[0].outputs[0].kind, SampleKind::kImage);
  EXPECT_EQ(m->entries[1].inputs[0].kind, SampleKind::kImage);
  EXPECT_EQ(m->entries[1].outputs[0].kind, SampleKind::kCrossLight);
  EXPECT_EQ(m->entries[0].param_count, std::size(kRendererParams.items));
  EXPECT_EQ(m->entries[1].param_count, std::size(kDetectorParams.items));
  EXPECT_STREQ(m->entries[2].type_name, "image_folder");
  EXPECT_EQ(m->entries[2].input_count, 0u);
  EXPECT_EQ(m->entries[2].outputs[0].kind, SampleKind::kImage);  // the renderer's: it replaces the renderer
  EXPECT_EQ(m->entries[2].param_count, std::size(kImageFolderParams));
  for (std::uint32_t e = 0; e < 3; ++e) {
    Plugin* p = m->entries[e].create();
    ASSERT_NE(p, nullptr);
    m->entries[e].destroy(p);
  }
  dlclose(lib);
}

}  // namespace
}  // namespace slvnav::cross_light_image::test
