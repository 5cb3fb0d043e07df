// The renderer's defects (issue 16 item 3, RenderDefects in renderer.hpp): each one changes the image the way its
// physics says, against formulas written out here, and the random streams stay independent. "Defects off = the
// bytes of today" is test_image_folder's ImageReplay.ShippedRecordingIsTheRender: it renders
// config/paper/images.yaml's first second (blur and noise on, every defect off) and compares it byte for byte with
// the PNGs recorded before the defects existed.
#include "image_test_support.hpp"

#include <slvnav/nav_math.hpp>
#include <slvnav/testing.hpp>
#include <slvnav_cross_light_image/nodes.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace slvnav::cross_light_image::test {
namespace {

using cross_light::CameraPose;
using slvnav::testing::params_from_yaml;
using slvnav::testing::param_errors;
using slvnav::testing::RecordingEmitter;
using slvnav::testing::RecordingReporter;

// Levels far from 0 and 255 so that the measured ratios are not limited by rounding or clipping.
RenderStyle plain_style() {
  RenderStyle s;
  s.floor_level = 60.0;
  s.grid_level = 140.0;
  s.laser_level = 200.0;
  return s;
}

CameraPose camera_at(const cross_light::SensorConfig& sensor, const Vec3& p_w, double yaw_deg) {
  return cross_light::camera_pose_from_body(sensor, rot_z(yaw_deg * kDegToRad), p_w);
}

GrayImage render(Renderer& r, const CameraPose& pose, NormalStream* speckle = nullptr) {
  GrayImage img;
  r.render(&pose, 1, nullptr, speckle, img);
  return img;
}

int at(const GrayImage& img, const Vec2& p) {
  const int u = static_cast<int>(std::lround(p.x())), v = static_cast<int>(std::lround(p.y()));
  return img.pixels[static_cast<std::size_t>(v) * static_cast<std::size_t>(img.width) + static_cast<std::size_t>(u)];
}

bool inside(const GrayImage& img, const Vec2& p, double margin) {
  return p.x() >= margin && p.y() >= margin && p.x() <= img.width - 1 - margin && p.y() <= img.height - 1 - margin;
}

// ---- broken segments ----------------------------------------------------------------------------------------

// Along the grid line x_w = 0: inside a gap (by more than the stripe's half width on the floor) the pixel is the
// floor level; outside every gap it is what the unbroken render has. Two poses: the gaps stay on the floor.
TEST(Defects, GapsLeaveTheFloorLevelOverTheirExtentAndStayOnTheFloor) {
  const cross_light::SensorConfig sensor = sensor_a();
  RenderDefects d;
  d.gap_length_m = 0.08;
  d.gaps_per_m = 3.0;
  Renderer broken(sensor, cross_light::FloorPattern(), plain_style(), d);
  broken.set_floor_seeds(FloorSeeds::from_run_seed(5));
  Renderer whole(sensor, cross_light::FloorPattern(), plain_style());
  std::vector<LineGap> gaps;
  broken.line_gaps(0, 0, -5.0, 5.0, gaps);
  ASSERT_GE(gaps.size(), 25u);  // 3 per metre over 10 m
  int in_gap = 0, outside = 0;
  for (const Vec3& p_w : {Vec3(0.3, 0.2, 1.5), Vec3(-0.2, 0.55, 1.3)}) {
    const CameraPose pose = camera_at(sensor, p_w, 7.0);
    const GrayImage a = render(broken, pose), b = render(whole, pose);
    const double margin_m = 0.02;  // 2.5 px stripe and its ramp at 1.5 m: ~0.5 cm on the floor
    for (double y = -3.0; y <= 3.0; y += 0.004) {
      const Vec3 X(0.0, y, 0.0);
      const Vec3 Xc = pose.C_cw.transpose() * (X - pose.p_w);
      if (Xc.z() <= 0.0) continue;
      const Vec2 px = cross_light::project(sensor.camera, Xc);
      if (!inside(a, px, 3.0) || at(b, px) != static_cast<int>(plain_style().grid_level)) continue;  // laser, crossing
      if (std::abs(y - std::round(y)) < 0.03) continue;  // a crossing grid line
      bool in = false, near = false;
      for (const LineGap& g : gaps) {
        in = in || (y > g.s_begin + margin_m && y < g.s_end - margin_m);
        near = near || (y > g.s_begin - margin_m && y < g.s_end + margin_m);
      }
      if (in) {
        ++in_gap;
        EXPECT_EQ(at(a, px), static_cast<int>(plain_style().floor_level)) << "y = " << y;
      } else if (!near) {
        ++outside;
        EXPECT_EQ(at(a, px), at(b, px)) << "y = " << y;
      }
    }
  }
  EXPECT_GT(in_gap, 20);
  EXPECT_GT(outside, 100);
}

// ---- segment ends --------------------------------------------------------------------------------------------

// A finite segment seen from straight above, with no laser light on it: along the image row
// nearest its centre line (full coverage across) the summed coverage is its projected length, and the row is the
// grid level 3 px inside each end and the floor level 3 px beyond it.
TEST(Defects, SegmentEndsInViewAreDrawnWhereTheyAre) {
  const cross_light::SensorConfig sensor = sensor_a();
  RenderStyle style = plain_style();
  for (const auto& [y0, y1] : {std::pair<double, double>{-0.3, 0.2}, {-0.52, 0.13}}) {
    cross_light::FloorPattern seg;
    ASSERT_TRUE(cross_light::FloorPattern::make_segments({-0.1, y0, -0.1, y1}, seg).is_ok());
    Renderer r(sensor, seg, style);
    // A camera position whose laser lines miss the segment's row within 8 px of its ends (the laser lines run
    // diagonally through the whole image).
    CameraPose pose;
    GrayImage img;
    Vec2 a, b;
    int v = -1, u_lo = 0, u_hi = 0;
    for (double x = -0.5; x <= 0.5 && v < 0; x += 0.05) {
      for (double y = -0.6; y <= 0.6 && v < 0; y += 0.05) {
        pose = cross_light::camera_pose_from_body(sensor, Mat3::Identity(), Vec3(x, y, 1.5));
        auto px_of = [&](double s) {
          return cross_light::project(sensor.camera, pose.C_cw.transpose() * (Vec3(-0.1, s, 0.0) - pose.p_w));
        };
        a = px_of(y0);
        b = px_of(y1);
        img = render(r, pose);
        if (!inside(img, a, 10.0) || !inside(img, b, 10.0)) continue;  // both ends in view
        ASSERT_LT(std::abs(a.y() - b.y()), 1e-6) << "the segment should lie along an image row";
        const int row = static_cast<int>(std::lround(a.y()));
        u_lo = static_cast<int>(std::min(a.x(), b.x())) - 8;
        u_hi = static_cast<int>(std::max(a.x(), b.x())) + 8;
        const auto first = img.pixels.begin() + row * img.width;
        if (*std::max_element(first + u_lo, first + u_hi + 1) <= style.grid_level) v = row;
      }
    }
    ASSERT_GE(v, 0) << "no view of the segment without laser light on it";
    double sum = 0.0;
    for (int u = u_lo; u <= u_hi; ++u) {
      const int p = img.pixels[static_cast<std::size_t>(v * img.width + u)];
      sum += (p - style.floor_level) / (style.grid_level - style.floor_level);
    }
    const double lo = std::min(a.x(), b.x()), hi = std::max(a.x(), b.x());
    EXPECT_NEAR(sum, hi - lo, 0.3) << "summed coverage against the projected length";
    EXPECT_EQ(at(img, Vec2(lo + 3.0, v)), style.grid_level);
    EXPECT_EQ(at(img, Vec2(hi - 3.0, v)), style.grid_level);
    EXPECT_EQ(at(img, Vec2(lo - 3.0, v)), style.floor_level);
    EXPECT_EQ(at(img, Vec2(hi + 3.0, v)), style.floor_level);
  }
}

// ---- illumination ---------------------------------------------------------------------------------------------

// A camera below the floor sees only the floor level, so the image is floor_level x I(u, v). With the pinhole of
// hfov 60 deg on 640 px, f = 320 / tan(30 deg): the corner's cos^2 theta = 1 / (1 + (319.5^2 + 239.5^2) / f^2).
TEST(Defects, VignettingAndGradientFollowTheirFormulas) {
  const cross_light::SensorConfig sensor = sensor_a();
  const double f = 320.0 / std::tan(30.0 * kDegToRad);
  ASSERT_NEAR(sensor.camera.fx, f, 1.0);  // the formula's assumption about the sensor
  const double cos2 = 1.0 / (1.0 + (319.5 * 319.5 + 239.5 * 239.5) / (sensor.camera.fx * sensor.camera.fx));
  RenderStyle style = plain_style();
  style.floor_level = 220.0;
  const CameraPose below = camera_at(sensor, Vec3(0.0, 0.0, -1.0), 0.0);
  for (double a : {1.0, 0.4}) {
    RenderDefects d;
    d.vignetting = a;
    Renderer r(sensor, cross_light::FloorPattern(), style, d);
    const GrayImage img = render(r, below);
    const double corner = at(img, Vec2(0, 0)), centre = (at(img, Vec2(319, 239)) + at(img, Vec2(320, 240))) / 2.0;
    const double expected = 1.0 - a + a * cos2 * cos2;
    EXPECT_NEAR(corner / centre, expected, 1.0 / 220.0) << "vignetting " << a;
    EXPECT_LT(corner / centre, 0.8 + 0.2 * (1.0 - a));  // the law is strong at this field of view: a broken falloff cannot pass
  }
  RenderDefects d;
  d.gradient = 0.3;
  Renderer r(sensor, cross_light::FloorPattern(), style, d);
  const GrayImage img = render(r, below);
  // Left edge 1 - g/2, right edge 1 + g/2 (clipped at 255, so compare the left edge with the centre).
  EXPECT_NEAR(at(img, Vec2(0, 240)) / 220.0, 0.85, 1.0 / 220.0);
  EXPECT_NEAR(at(img, Vec2(639, 240)), std::min(255.0, std::round(220.0 * 1.15)), 0.5);
}

// ---- motion blur --------------------------------------------------------------------------------------------

// Intensity-weighted variance across a line along one image row, over a window around the line.
double row_variance(const GrayImage& img, int v, int u_lo, int u_hi, double floor_level) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0;
  for (int u = u_lo; u <= u_hi; ++u) {
    const double w = img.pixels[static_cast<std::size_t>(v * img.width + u)] - floor_level;
    s0 += w;
    s1 += w * u;
  }
  const double mean = s1 / s0;
  for (int u = u_lo; u <= u_hi; ++u) {
    const double w = img.pixels[static_cast<std::size_t>(v * img.width + u)] - floor_level;
    s2 += w * (u - mean) * (u - mean);
  }
  return s2 / s0;
}

// A camera moving at constant velocity across the grid line x_w = 0 smears it over L px, the line's image
// displacement during the exposure: N evenly spread sub-renders convolve it with N deltas over L, which adds
// L^2 / 12 (1 - 1 / N^2) to the profile's variance.
TEST(Defects, MotionBlurSpreadsALineByItsImageDisplacement) {
  const cross_light::SensorConfig sensor = sensor_a();
  RenderStyle style = plain_style();
  style.grid_width_px = 2.0;
  Renderer r(sensor, cross_light::FloorPattern(), style);
  const int N = 16;
  for (double L_target : {6.0, 14.0}) {
    // The line y_w = 0 (along world x) seen from straight above, body axes = world axes: world y runs along the
    // image rows, so the line is a column and a motion along y moves it along the rows.
    const CameraPose mid = cross_light::camera_pose_from_body(sensor, Mat3::Identity(), Vec3(0.37, 0.01, 1.5));
    const Vec3 Xc = mid.C_cw.transpose() * (Vec3(0.37, 0.0, 0.0) - mid.p_w);
    const Vec2 px_mid = cross_light::project(sensor.camera, Xc);
    const Vec3 Xc2 = mid.C_cw.transpose() * (Vec3(0.37, 0.1, 0.0) - mid.p_w);
    const Vec2 step = cross_light::project(sensor.camera, Xc2) - px_mid;  // image motion of +0.1 m on the floor
    ASSERT_GT(std::abs(step.x()), 10.0 * std::abs(step.y())) << "world y should run along the image rows";
    const double dx = L_target / std::abs(step.x()) * 0.1;  // camera travel (m) that moves the line L px
    // Body attitude identity (camera looking down, image rows along world x); moving the body moves the camera
    // alike (the lever arm is fixed).
    std::vector<CameraPose> poses;
    for (int k = 0; k < N; ++k)
      poses.push_back(cross_light::camera_pose_from_body(
          sensor, Mat3::Identity(), Vec3(0.37, 0.01 + dx * ((k + 0.5) / N - 0.5), 1.5)));
    const CameraPose still = cross_light::camera_pose_from_body(sensor, Mat3::Identity(), Vec3(0.37, 0.01, 1.5));
    GrayImage sharp, blurred;
    r.render(&still, 1, nullptr, nullptr, sharp);
    r.render(poses.data(), poses.size(), nullptr, nullptr, blurred);
    const Vec3 Xs = still.C_cw.transpose() * (Vec3(0.37, 0.0, 0.0) - still.p_w);
    const Vec2 px = cross_light::project(sensor.camera, Xs);
    // Measured displacement of the line's image between the first and last sub-pose (independent of the blur).
    const Vec2 first = cross_light::project(sensor.camera, poses.front().C_cw.transpose() * (Vec3(0.37, 0.0, 0.0) - poses.front().p_w));
    const Vec2 last = cross_light::project(sensor.camera, poses.back().C_cw.transpose() * (Vec3(0.37, 0.0, 0.0) - poses.back().p_w));
    const double L = (last - first).norm() * N / (N - 1);  // the N deltas span (N-1)/N of L
    int rows = 0;
    for (int v = 20; v < sensor.camera.height - 20; v += 7) {
      const int u0 = static_cast<int>(px.x()) - 14, u1 = static_cast<int>(px.x()) + 14;
      if (u0 < 0 || u1 >= sensor.camera.width) continue;
      bool clean = true;  // no laser and no crossing line in the window
      for (int u = u0; u <= u1; ++u) {
        for (int dv = -1; dv <= 1; ++dv) {
          const int b = blurred.pixels[static_cast<std::size_t>((v + dv) * sensor.camera.width + u)];
          const int s = sharp.pixels[static_cast<std::size_t>((v + dv) * sensor.camera.width + u)];
          if (b > style.grid_level + 0.5 || s > style.grid_level + 0.5) clean = false;
        }
        if (std::abs(u - px.x()) > 4.0 && sharp.pixels[static_cast<std::size_t>(v * sensor.camera.width + u)] != style.floor_level)
          clean = false;
      }
      if (!clean) continue;
      ++rows;
      const double added = row_variance(blurred, v, u0, u1, style.floor_level) -
                           row_variance(sharp, v, u0, u1, style.floor_level);
      EXPECT_NEAR(added, L * L / 12.0 * (1.0 - 1.0 / (N * N)), 0.25 + 0.03 * L * L / 12.0) << "row " << v << ", L " << L;
    }
    EXPECT_GT(rows, 20);
  }
}

// The node's exposure: the frame's pose moved at the truth's constant velocity and yaw rate over [t - T/2, t + T/2].
// The same sub-poses computed here from the analytic flight give the node's image (to a rounding of the last bit
// in a few pixels), and the blurred frame differs from the sharp one.
TEST(Defects, NodeExposureFollowsTheTruthsMotion) {
  const cross_light::SensorConfig sensor = sensor_a();
  auto body_at = [](double s, Mat3& C, Vec3& p) {
    C = rot_z(0.2 + 0.6 * s);
    p = Vec3(0.2 + 1.2 * s, 0.1 - 0.4 * s, 1.6);
  };
  auto run = [&](const std::string& yaml) {
    CrossLightRendererNode node;
    EXPECT_TRUE(node.configure(params_from_yaml(kRendererParams.items, "timestamp_jitter_s: 0\n" + yaml)).is_ok());
    RecordingReporter reporter;
    RunContext ctx;
    ctx.reporter = &reporter;
    EXPECT_TRUE(node.start(ctx).is_ok());
    RecordingEmitter out;
    for (int k = 0; k <= 20; ++k) {
      PoseSample p;
      p.t = k * (kNanosPerSecond / 50);
      body_at(to_seconds(p.t), p.C_bw, p.p_w);
      EXPECT_TRUE(node.consume(0, p, out).is_ok());
    }
    return out.of<GrayImage>();
  };
  const std::vector<GrayImage> blurred = run("exposure_s: 0.03\nexposure_samples: 6\n"), sharp = run("");
  ASSERT_EQ(blurred.size(), 5u);  // 0, 0.1, ..., 0.4 s
  Renderer r(sensor, cross_light::FloorPattern(), RenderStyle());
  for (std::size_t f = 1; f < blurred.size(); ++f) {  // the first frame has no earlier truth sample: rendered sharp
    std::vector<CameraPose> poses;
    for (int k = 0; k < 6; ++k) {
      Mat3 C;
      Vec3 p;
      body_at(to_seconds(blurred[f].t) + 0.03 * ((k + 0.5) / 6.0 - 0.5), C, p);
      poses.push_back(cross_light::camera_pose_from_body(sensor, C, p));
    }
    GrayImage expected;
    r.render(poses.data(), poses.size(), nullptr, nullptr, expected);
    std::size_t differ = 0, moved = 0;
    int worst = 0;
    for (std::size_t i = 0; i < expected.pixels.size(); ++i) {
      const int d = std::abs(expected.pixels[i] - blurred[f].pixels[i]);
      differ += d != 0;
      worst = std::max(worst, d);
      moved += blurred[f].pixels[i] != sharp[f].pixels[i];
    }
    EXPECT_LE(worst, 1) << "frame " << f;
    EXPECT_LT(differ, expected.pixels.size() / 1000) << "frame " << f;
    EXPECT_GT(moved, 2000u) << "frame " << f << ": the exposure did not blur";
  }
  EXPECT_EQ(blurred[0].pixels, sharp[0].pixels);
}

// ---- speckle --------------------------------------------------------------------------------------------------

// On the laser stripe's core (full coverage) the pixel is F + (laser - F) k: the measured std / mean of k is the
// contrast asked for.
TEST(Defects, SpeckleContrastOnTheLaserStripeIsTheParameter) {
  const cross_light::SensorConfig sensor = sensor_a();
  RenderStyle style = plain_style();
  style.floor_level = 20.0;
  style.grid_level = 50.0;
  style.laser_level = 90.0;  // headroom to 255: k up to 3.3 is not clipped
  style.laser_width_px = 7.0;
  const CameraPose pose = camera_at(sensor, Vec3(0.5, 0.5, 1.6), 20.0);
  Renderer clean(sensor, cross_light::FloorPattern(), style);
  const GrayImage ref = render(clean, pose);
  for (double contrast : {0.2, 0.5}) {
    RenderDefects d;
    d.speckle_contrast = contrast;
    Renderer r(sensor, cross_light::FloorPattern(), style, d);
    NormalStream speckle(99);
    const GrayImage img = render(r, pose, &speckle);
    std::vector<double> k;
    for (std::size_t i = 0; i < img.pixels.size(); ++i) {
      if (ref.pixels[i] == style.laser_level) {
        k.push_back((img.pixels[i] - style.floor_level) / (style.laser_level - style.floor_level));
      } else if (ref.pixels[i] == style.floor_level) {
        EXPECT_EQ(img.pixels[i], ref.pixels[i]);  // no laser light: untouched
      }
    }
    ASSERT_GT(k.size(), 3000u);
    const double mean = std::accumulate(k.begin(), k.end(), 0.0) / static_cast<double>(k.size());
    double var = 0.0;
    for (double x : k) var += (x - mean) * (x - mean);
    const double measured = std::sqrt(var / static_cast<double>(k.size() - 1)) / mean;
    EXPECT_NEAR(mean, 1.0, 0.03);
    EXPECT_NEAR(measured, contrast, 0.08 * contrast) << "speckle contrast";
  }
}

// ---- floor texture and stains -------------------------------------------------------------------------------

// A pattern far off (only the laser cross in view) over a textured floor: the floor pixels have RMS texture_sigma
// about floor_level, and each is the albedo of its own floor point at either pose (the field is on the floor).
TEST(Defects, FloorTextureHasItsRmsAndIsFixedToTheFloor) {
  const cross_light::SensorConfig sensor = sensor_a();
  cross_light::FloorPattern far;
  far.kind = cross_light::FloorPattern::Kind::kSegments;
  far.segments.push_back({Vec2(100.0, 100.0), Vec2::UnitX(), 0.0, 1.0});
  RenderStyle style = plain_style();
  style.floor_level = 100.0;
  RenderDefects d;
  d.texture_sigma = 8.0;
  d.texture_length_m = 0.04;
  Renderer r(sensor, far, style, d);
  r.set_floor_seeds(FloorSeeds::from_run_seed(3));
  Renderer clean(sensor, far, style);
  for (const auto& [p_w, yaw] : {std::pair<Vec3, double>{Vec3(0.1, 0.2, 1.5), 0.0}, {Vec3(0.4, 0.1, 1.4), 25.0}}) {
    const CameraPose pose = camera_at(sensor, p_w, yaw);
    const GrayImage img = render(r, pose), ref = render(clean, pose);
    double s2 = 0.0;
    std::size_t n = 0;
    int mismatches = 0;
    for (int v = 0; v < img.height; v += 2) {
      for (int u = 0; u < img.width; u += 2) {
        const std::size_t i = static_cast<std::size_t>(v * img.width + u);
        if (ref.pixels[i] != style.floor_level) continue;  // the laser
        const double e = img.pixels[i] - style.floor_level;
        s2 += e * e;
        ++n;
        Vec2 xy;
        ASSERT_TRUE(floor_point_of_pixel(sensor, pose, Vec2(u, v), xy));
        if (std::abs(img.pixels[i] - r.floor_albedo(xy)) > 0.5 + 1e-9) ++mismatches;
      }
    }
    EXPECT_EQ(mismatches, 0);
    EXPECT_NEAR(std::sqrt(s2 / static_cast<double>(n)), 8.0, 1.2) << "texture RMS";
  }
}

// Stains darken by stain_depth at their centre and cover about pi R^2 stains_per_m2 of the floor.
TEST(Defects, StainsDarkenByTheirDepthOverTheirShare) {
  const cross_light::SensorConfig sensor = sensor_a();
  cross_light::FloorPattern far;
  far.kind = cross_light::FloorPattern::Kind::kSegments;
  far.segments.push_back({Vec2(100.0, 100.0), Vec2::UnitX(), 0.0, 1.0});
  RenderStyle style = plain_style();
  style.floor_level = 200.0;
  RenderDefects d;
  d.stains_per_m2 = 3.0;
  d.stain_radius_m = 0.1;
  d.stain_depth = 0.4;
  Renderer r(sensor, far, style, d);
  r.set_floor_seeds(FloorSeeds::from_run_seed(8));
  Renderer clean(sensor, far, style);
  std::size_t n = 0, stained = 0, centres = 0;
  int darkest = 255;
  for (double x = 0.0; x < 6.0; x += 1.5) {
    const CameraPose pose = camera_at(sensor, Vec3(x, 0.3 * x, 1.5), 0.0);
    const GrayImage img = render(r, pose), ref = render(clean, pose);
    for (std::size_t i = 0; i < img.pixels.size(); ++i) {
      if (ref.pixels[i] != style.floor_level) continue;
      ++n;
      if (img.pixels[i] < style.floor_level) ++stained;
      darkest = std::min<int>(darkest, img.pixels[i]);
      centres += std::abs(img.pixels[i] - 200.0 * 0.6) <= 1.0;
    }
  }
  const double share = static_cast<double>(stained) / static_cast<double>(n);
  EXPECT_NEAR(share, kPi * 0.01 * 3.0, 0.35 * kPi * 0.01 * 3.0) << "stained share";
  // A stain's centre is 1 - depth of the floor; two overlapping stains at most (1 - depth)^2.
  EXPECT_GT(centres, 0u);
  EXPECT_GE(darkest, 200.0 * 0.6 * 0.6 - 1.0);
  EXPECT_LT(darkest, 200.0 * 0.6 + 1.0);
}

// ---- the node: parameters, seeds and independence -----------------------------------------------------------

constexpr const char* kAllDefects =
    "gap_length_m: 0.05\ngaps_per_m: 2\ntexture_sigma: 5\ntexture_length_m: 0.05\nstains_per_m2: 1\n"
    "stain_depth: 0.3\nvignetting: 0.5\nillumination_gradient: 0.1\nexposure_s: 0.01\nexposure_samples: 4\n"
    "speckle_contrast: 0.3\nnoise_sigma: 3\n";

struct NodeRun {
  std::vector<GrayImage> images;
};

NodeRun run_node(const std::string& yaml, std::uint64_t seed) {
  CrossLightRendererNode node;
  const Status st = node.configure(params_from_yaml(kRendererParams.items, yaml));
  EXPECT_TRUE(st.is_ok()) << st.message();
  RecordingReporter reporter;
  RunContext ctx;
  ctx.seed = seed;
  ctx.reporter = &reporter;
  EXPECT_TRUE(node.start(ctx).is_ok());
  RecordingEmitter out;
  for (int k = 0; k <= 25; ++k) {  // 0.5 s at 50 Hz, moving and turning
    PoseSample p;
    p.t = k * (kNanosPerSecond / 50);
    const double s = to_seconds(p.t);
    p.C_bw = rot_z(0.3 + 0.5 * s);
    p.p_w = Vec3(0.2 + 0.8 * s, 0.1, 1.5);
    EXPECT_TRUE(node.consume(0, p, out).is_ok());
  }
  NodeRun r;
  r.images = out.of<GrayImage>();
  return r;
}

TEST(Defects, SameSeedSameBytesAndOneDefectMovesNoOtherDraw) {
  const NodeRun a = run_node(kAllDefects, 4), b = run_node(kAllDefects, 4), plain = run_node("noise_sigma: 3\n", 4);
  ASSERT_EQ(a.images.size(), 6u);  // 0, 0.1, ..., 0.5 s
  ASSERT_EQ(plain.images.size(), a.images.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    EXPECT_EQ(a.images[i].pixels, b.images[i].pixels) << "frame " << i;
    EXPECT_EQ(a.images[i].t, plain.images[i].t) << "the defects moved the frame times";
    differs = differs || a.images[i].pixels != plain.images[i].pixels;
  }
  EXPECT_TRUE(differs);
  // Speckle on: the pixel noise draws are unchanged, so every pixel off the laser lines keeps its bytes.
  const NodeRun speckled = run_node("noise_sigma: 3\nspeckle_contrast: 0.5\n", 4);
  const NodeRun clean = run_node("", 4);  // no noise: tells the laser pixels
  for (std::size_t i = 0; i < plain.images.size(); ++i) {
    const GrayImage& c = clean.images[i];
    std::size_t same = 0, off_laser = 0;
    for (int v = 0; v < c.height; ++v) {
      for (int u = 0; u < c.width; ++u) {
        bool near_laser = false;  // a laser core pixel (> grid level) within 3 px: the stripe's partial coverage
        for (int dv = -3; dv <= 3 && !near_laser; ++dv)
          for (int du = -3; du <= 3 && !near_laser; ++du) {
            const int uu = u + du, vv = v + dv;
            near_laser = uu >= 0 && vv >= 0 && uu < c.width && vv < c.height && c.pixels[static_cast<std::size_t>(vv * c.width + uu)] > 110;
          }
        if (near_laser) continue;
        const auto p = static_cast<std::size_t>(v * c.width + u);
        ++off_laser;
        same += plain.images[i].pixels[p] == speckled.images[i].pixels[p];
      }
    }
    EXPECT_GT(off_laser, c.pixels.size() / 2);
    EXPECT_EQ(same, off_laser) << "frame " << i;
  }
  // A different seed moves the floor-fixed gaps too.
  const NodeRun other = run_node(kAllDefects, 5);
  EXPECT_NE(other.images[0].pixels, a.images[0].pixels);
}

TEST(Defects, BadValuesAreRefusedNamingTheKey) {
  for (const char* bad : {"stain_depth: 1.5", "speckle_contrast: -0.1", "vignetting: 2", "illumination_gradient: 1.5",
                          "texture_length_m: 0", "gap_length_m: -1", "exposure_samples: 1", "exposure_s: -0.01"}) {
    const std::string key = std::string(bad).substr(0, std::string(bad).find(':'));
    const std::string msg = param_errors(kRendererParams.items, bad);
    EXPECT_NE(msg.find(key), std::string::npos) << bad << " -> " << msg;
  }
  struct Case {
    const char* yaml;
    const char* key;
  };
  for (const Case& c : {Case{"gap_length_m: 0.5\ngaps_per_m: 2", "gap_length_m x gaps_per_m"},
                        Case{"stains_per_m2: 100\nstain_radius_m: 2", "stain_radius_m x sqrt(stains_per_m2)"},
                        Case{"exposure_s: 0.2\nrate_hz: 10", "exposure_s"}}) {
    CrossLightRendererNode node;
    const Status st = node.configure(params_from_yaml(kRendererParams.items, c.yaml));
    ASSERT_FALSE(st.is_ok()) << c.yaml;
    EXPECT_NE(st.message().find(c.key), std::string::npos) << st.message();
  }
}

}  // namespace
}  // namespace slvnav::cross_light_image::test
