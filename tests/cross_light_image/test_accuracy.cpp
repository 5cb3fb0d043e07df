// Render -> detect against the forward model's noise-free features (plugins/cross_light ForwardModel): clean
// renders at heights 1-4 m must give p0, p1, p2 and O_o within a fraction of a pixel, on the right grid node.
#include "image_test_support.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdlib>
#include <cstdio>

namespace slvnav::cross_light_image::test {
namespace {

struct Stats {
  int frames = 0, detected = 0, simulator_ok = 0, wrong_node = 0;
  int missed[static_cast<int>(DetectReason::kCount)] = {};  // simulator valid, detector not, by reason
  double ss[4] = {0, 0, 0, 0};
  double worst = 0.0;
};

void write_debug_png(const GrayImage& img, const std::string& name) {
  if (std::getenv("SLVNAV_DEBUG_PNG") == nullptr) return;
  const cv::Mat view(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()),
                     static_cast<std::size_t>(img.stride));
  cv::imwrite("/tmp/" + name + ".png", view);
}

Stats run_height(double H, const RenderStyle& style, std::uint64_t seed, int frames) {
  const cross_light::SensorConfig sensor = sensor_a();
  const cross_light::ForwardModel model(sensor, cross_light::FloorPattern::grid(1.0));
  Renderer renderer(sensor, cross_light::FloorPattern::grid(1.0), style);
  DetectorSettings ds;
  ds.keep_segment = false;  // independent frames: per-frame selection of docs/math.md §2.6
  CrossDetector detector(sensor, ds);
  Xoshiro256 rng(seed);
  NormalStream noise(seed + 1);
  Stats st;
  GrayImage img;
  for (int i = 0; i < frames; ++i) {
    const BodyPose b = random_pose(rng, H, 10.0);
    const cross_light::CameraPose pose = cross_light::camera_pose_from_body(sensor, b.C_bw, b.p_w);
    renderer.render(pose, &noise, img);
    detector.reset_track();
    Detection d;
    ++st.frames;
    cross_light::FrameFeatures sim;
    const bool sim_ok = model.render(pose, nullptr, sim) == cross_light::FrameReason::kOk;
    if (sim_ok) ++st.simulator_ok;
    const DetectReason reason = detector.detect(img, d);
    if (reason != DetectReason::kOk) {
      if (sim_ok) {
        ++st.missed[static_cast<int>(reason)];
        write_debug_png(img, std::string("missed_") + detect_reason_name(reason) + "_H" + std::to_string(H) + "_" + std::to_string(i));
      }
      continue;
    }
    ++st.detected;
    cross_light::FrameFeatures f;
    double miss = 0.0;
    EXPECT_TRUE(truth_for_detection(model, pose, d, detector.lines(), f, miss));
    if (miss > 0.1) {
      ++st.wrong_node;
      write_debug_png(img, "wrong_node_H" + std::to_string(H) + "_" + std::to_string(i));
      continue;
    }
    const Vec2 e[4] = {d.p0 - f.p0, d.p1 - f.p1, d.p2 - f.p2, d.origin - f.o};
    for (int k = 0; k < 4; ++k) {
      st.ss[k] += e[k].squaredNorm();
      st.worst = std::max(st.worst, e[k].norm());
    }
    if (std::max({e[0].norm(), e[1].norm(), e[2].norm(), e[3].norm()}) > 2.0) {
      write_debug_png(img, "large_error_H" + std::to_string(H) + "_" + std::to_string(i));
    }
  }
  return st;
}

double rms(const Stats& s, int k) { return std::sqrt(s.ss[k] / std::max(1, s.detected - s.wrong_node)); }

void check_height(double H, const RenderStyle& style, double rms_tol, double worst_tol, double detected_fraction) {
  const Stats s = run_height(H, style, 100 + static_cast<std::uint64_t>(H), 300);
  std::printf("H = %.0f m: frames %d, simulator valid %d, detected %d, wrong node %d, RMS px p0 %.3f p1 %.3f "
              "p2 %.3f O %.3f, worst %.2f\n",
              H, s.frames, s.simulator_ok, s.detected, s.wrong_node, rms(s, 0), rms(s, 1), rms(s, 2), rms(s, 3),
              s.worst);
  for (int r = 1; r < static_cast<int>(DetectReason::kCount); ++r) {
    if (s.missed[r] > 0) {
      std::printf("  simulator valid, detector %s: %d\n", detect_reason_name(static_cast<DetectReason>(r)), s.missed[r]);
    }
  }
  EXPECT_EQ(s.wrong_node, 0) << "H = " << H;
  // The detector finds (nearly) every frame the geometric simulator finds valid with the same gates.
  EXPECT_GE(s.detected, static_cast<int>(detected_fraction * s.simulator_ok)) << "H = " << H;
  for (int k = 0; k < 4; ++k) EXPECT_LT(rms(s, k), rms_tol) << "H = " << H << " feature " << k;
  EXPECT_LT(s.worst, worst_tol) << "H = " << H;
}

// Tolerance for clean renders: 0.1 px RMS per feature, 0.5 px worst (8-bit quantisation of the anti-aliased
// stripes is the only error source left).
TEST(Accuracy, CleanRendersGiveSubPixelFeaturesAtOneToFourMetres) {
  for (double H : {1.0, 2.0, 3.0, 4.0}) check_height(H, RenderStyle{}, 0.1, 0.5, 0.95);
}

// Blur sigma 0.8 px and Gaussian noise sigma 4 grey levels: the same tolerances.
TEST(Accuracy, NoisyBlurredRendersGiveSubPixelFeatures) {
  RenderStyle style;
  style.blur_sigma_px = 0.8;
  style.noise_sigma = 4.0;
  for (double H : {1.0, 2.0, 4.0}) check_height(H, style, 0.1, 0.5, 0.95);
}

}  // namespace
}  // namespace slvnav::cross_light_image::test
