// The detector against the defects of real floors (paper Section 5; issue 16 item 4), on clean renders with the
// defect drawn into the image here (the renderer draws ideal lines):
//   * a grid line broken into pieces (gaps cut into its stripe): the pieces are one line again, and the features
//     stay at the forward model's pixels;
//   * a laser line lying along a grid line (the overlap): the grid line and its node hide under the laser, so the
//     frame is refused as frames_overlap instead of giving another node; a quarter cell beside it, it is detected.
#include "image_test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace slvnav::cross_light_image::test {
namespace {

/// Sets the pixels within `half_width` of the line c + s d to `level` where keep(s) is false.
template <typename Keep>
void paint_along(GrayImage& img, const Vec2& c, const Vec2& d, double half_width, std::uint8_t level, Keep keep) {
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const Vec2 q = Vec2(u, v) - c;
      if (std::abs(d.x() * q.y() - d.y() * q.x()) > half_width) continue;
      if (!keep(q.dot(d))) img.pixels[static_cast<std::size_t>(v) * img.stride + u] = level;
    }
}

// Gaps of 8 px every 24 px cut into the chosen segment's stripe (away from the laser crossings and the node, which
// the forward model's features are): the segment is found in pieces by Hough, merged into one line, and p1, p2,
// O_o stay within the accuracy test's margins (0.1 px RMS, 0.5 px worst) of the truth.
TEST(FloorDefects, BrokenGridLineIsMergedIntoOneLine) {
  const cross_light::SensorConfig sensor = sensor_a();
  const cross_light::ForwardModel model(sensor, cross_light::FloorPattern::grid(1.0));
  Renderer renderer(sensor, cross_light::FloorPattern::grid(1.0), RenderStyle{});
  DetectorSettings ds;
  ds.keep_segment = false;
  CrossDetector detector(sensor, ds);
  Xoshiro256 rng(41);
  int clean = 0, broken_found = 0, pieces_more = 0;
  double ss = 0.0, worst = 0.0;
  int terms = 0;
  GrayImage img;
  for (int i = 0; i < 120; ++i) {
    const BodyPose b = random_pose(rng, 1.5 + 2.0 * rng.uniform01(), 10.0);
    const cross_light::CameraPose pose = cross_light::camera_pose_from_body(sensor, b.C_bw, b.p_w);
    renderer.render(pose, nullptr, img);
    detector.reset_track();
    Detection d;
    if (detector.detect(img, d) != DetectReason::kOk) continue;
    ++clean;
    const std::size_t pieces_clean = detector.hough_pieces().size();
    const DetectedLine seg = detector.lines()[static_cast<std::size_t>(d.segment_line)];
    const double s1 = (d.p1 - seg.centre).dot(seg.dir), s2 = (d.p2 - seg.centre).dot(seg.dir);
    const double so = (d.origin - seg.centre).dot(seg.dir);
    paint_along(img, seg.centre, seg.dir, 2.5, 25, [&](double s) {
      const bool near = std::abs(s - s1) < 10 || std::abs(s - s2) < 10 || std::abs(s - so) < 10;
      return near || std::fmod(s + 1e4, 24.0) >= 8.0;
    });
    detector.reset_track();
    Detection e;
    if (detector.detect(img, e) != DetectReason::kOk) continue;
    ++broken_found;
    if (detector.hough_pieces().size() > pieces_clean) ++pieces_more;
    cross_light::FrameFeatures f;
    double miss = 0.0;
    ASSERT_TRUE(truth_for_detection(model, pose, e, detector.lines(), f, miss));
    ASSERT_LT(miss, 0.1) << "frame " << i << ": the broken line led to another node";
    const Vec2 errs[4] = {e.p0 - f.p0, e.p1 - f.p1, e.p2 - f.p2, e.origin - f.o};
    for (const Vec2& err : errs) {
      ss += err.squaredNorm();
      worst = std::max(worst, err.norm());
      ++terms;
    }
  }
  const double rms = std::sqrt(ss / std::max(1, terms));
  std::printf("broken grid line: %d clean detections, %d with the gaps (%d with more Hough pieces), RMS %.3f px, "
              "worst %.3f px\n", clean, broken_found, pieces_more, rms, worst);
  ASSERT_GE(clean, 40);
  EXPECT_GE(broken_found, static_cast<int>(0.95 * clean));
  EXPECT_GE(pieces_more, clean / 2) << "the gaps must break the Hough pieces, or this test tests nothing";
  EXPECT_LT(rms, 0.1);
  EXPECT_LT(worst, 0.5);
}

// A grid line lying along the s1 laser line (paper Section 5's overlap). The renderer's lasers cross the whole
// image, so the grid line under one is invisible; here the laser is made to end in view (its stripe beyond a cut
// 40 px past P0 and P1, on the side with room, is painted back to the floor) and the grid line it lay on is drawn
// on from there at the grid level and width. Every such frame is refused as frames_overlap. The same cut without
// the grid line (a laser ending in view on bare floor) is no overlap and is detected, with the same P0.
TEST(FloorDefects, LaserAlongAGridLineIsRefusedAsOverlap) {
  const cross_light::SensorConfig sensor = sensor_a();
  Renderer renderer(sensor, cross_light::FloorPattern::grid(1.0), RenderStyle{});
  DetectorSettings ds;
  ds.keep_segment = false;
  CrossDetector detector(sensor, ds);
  Xoshiro256 rng(43);
  int cases = 0, overlaps = 0, cut_ok = 0;
  GrayImage clean, img;
  for (int i = 0; i < 150; ++i) {
    const BodyPose b = random_pose(rng, 1.0 + 3.0 * rng.uniform01(), 10.0);
    renderer.render(cross_light::camera_pose_from_body(sensor, b.C_bw, b.p_w), nullptr, clean);
    detector.reset_track();
    Detection d;
    if (detector.detect(clean, d) != DetectReason::kOk) continue;
    const DetectedLine laser = detector.lines()[static_cast<std::size_t>(d.laser[0])];
    EXPECT_LT(laser.dim_collinear, kOverlapMinProfiles) << "frame " << i << ": a clean frame is no overlap";
    const double s_p0 = (d.p0 - laser.centre).dot(laser.dir), s_p1 = (d.p1 - laser.centre).dot(laser.dir);
    // The cut: 40 px beyond both features on the side where the laser runs on for at least 80 px more.
    double cut = 0.0, side = 0.0;
    if (laser.s_max - std::max(s_p0, s_p1) > 120.0) {
      cut = std::max(s_p0, s_p1) + 40.0;
      side = 1.0;
    } else if (std::min(s_p0, s_p1) - laser.s_min > 120.0) {
      cut = std::min(s_p0, s_p1) - 40.0;
      side = -1.0;
    } else {
      continue;
    }
    const auto beyond = [&](const Vec2& px) { return side * ((px - laser.centre).dot(laser.dir) - cut) > 0.0; };
    const auto distance = [&](const Vec2& px) {
      const Vec2 q = px - laser.centre;
      return std::abs(laser.dir.x() * q.y() - laser.dir.y() * q.x());
    };
    for (bool with_grid_line : {true, false}) {
      img = clean;
      for (int v = 0; v < img.height; ++v)
        for (int u = 0; u < img.width; ++u) {
          const Vec2 px(u, v);
          if (!beyond(px)) continue;
          std::uint8_t& value = img.pixels[static_cast<std::size_t>(v) * img.stride + u];
          const double dist = distance(px);
          if (dist <= 3.0) value = 25;  // the laser's stripe (3 px, anti-aliased: 1 px of ramp) back to floor
          if (with_grid_line && dist <= 1.25) value = 110;  // the 2.5 px grid line it lay on
        }
      detector.reset_track();
      Detection e;
      const DetectReason r = detector.detect(img, e);
      if (with_grid_line) {
        ++cases;
        if (r == DetectReason::kOverlap) ++overlaps;
        EXPECT_EQ(r, DetectReason::kOverlap) << "frame " << i << ": " << detect_reason_name(r);
      } else {
        EXPECT_NE(r, DetectReason::kOverlap) << "frame " << i << ": a laser ending on bare floor is no overlap";
        if (r == DetectReason::kOk) {
          ++cut_ok;
          EXPECT_LT((e.p0 - d.p0).norm(), 0.05) << "frame " << i;
        }
      }
    }
  }
  std::printf("laser along a grid line: %d of %d frames refused as frames_overlap; the laser ending on bare floor: "
              "%d detected\n", overlaps, cases, cut_ok);
  ASSERT_GE(cases, 20);
  EXPECT_GE(cut_ok, static_cast<int>(0.9 * cases));
  EXPECT_STREQ(detect_reason_name(DetectReason::kOverlap), "frames_overlap");
}

// `pattern: segments`: one finite segment across both laser lines whose first end point lies in view (the forward
// model's node for segments, docs/math.md §2.5) and whose other end is far outside. Nothing else crosses the
// segment, so the end point is its only node: a detector without end points finds no segment (frames_no_segment).
// The end is found to a fraction of a pixel of the truth (the stripe's end ramp is one pixel long).
TEST(FloorDefects, FiniteSegmentEndIsTheNode) {
  const cross_light::SensorConfig sensor = sensor_a();
  const cross_light::ForwardModel grid_model(sensor, cross_light::FloorPattern::grid(1.0));
  int cases = 0, found = 0;
  double worst_o = 0.0, worst_p = 0.0;
  for (double H : {1.5, 2.5, 3.5}) {
    for (double yaw : {0.2, 1.3, -2.5}) {
      for (double back : {0.04, 0.08, 0.12}) {  // the end's distance beyond the s1 crossing, in units of H
        const BodyPose b{dcm_from_euler(0.03, -0.02, yaw), Vec3(0.3, -0.2, H)};
        const cross_light::CameraPose pose = cross_light::camera_pose_from_body(sensor, b.C_bw, b.p_w);
        // The laser traces on the floor: P0 and the unit directions towards P1 and P2 of the floor line y = 0 (its
        // crossings with the traces, wherever they are).
        cross_light::FrameFeatures g;
        const cross_light::FloorSegment x_axis{Vec2::Zero(), Vec2::UnitX(), -1e9, 1e9};
        ASSERT_TRUE(grid_model.features_on_line(pose, x_axis, Vec3::Zero(), g));
        Vec2 a, f1, f2;
        ASSERT_TRUE(floor_point_of_pixel(sensor, pose, g.p0, a));
        ASSERT_TRUE(floor_point_of_pixel(sensor, pose, g.p1, f1));
        ASSERT_TRUE(floor_point_of_pixel(sensor, pose, g.p2, f2));
        const Vec2 u1 = (f1 - a).normalized(), u2 = (f2 - a).normalized();
        const double r = 0.22 * H;  // P1, P2 this far from P0: b ~ 170 px, h ~ 85 px, above the §2.6 gates
        const Vec2 q1 = a + r * u1, q2 = a + r * u2;
        const Vec2 dir = (q2 - q1).normalized();
        const Vec2 first = q1 - back * H * dir, second = q2 + 20.0 * dir;
        cross_light::FloorPattern pattern;
        ASSERT_TRUE(cross_light::FloorPattern::make_segments({first.x(), first.y(), second.x(), second.y()}, pattern));
        const cross_light::ForwardModel model(sensor, pattern);
        cross_light::FrameFeatures f;
        const cross_light::FrameReason fr = model.render(pose, nullptr, f);
        if (fr != cross_light::FrameReason::kOk) {
          std::printf("  H %.1f yaw %.1f back %.2f: the forward model gives %s\n", H, yaw, back,
                      cross_light::frame_reason_name(fr));
          continue;
        }
        ++cases;
        Renderer renderer(sensor, pattern, RenderStyle{});
        GrayImage img;
        renderer.render(pose, nullptr, img);
        CrossDetector detector(sensor, DetectorSettings{});
        Detection d;
        const DetectReason reason = detector.detect(img, d);
        EXPECT_EQ(reason, DetectReason::kOk) << "H " << H << " yaw " << yaw << " back " << back << ": " << detect_reason_name(reason) << ", end at " << f.o.transpose();
        if (reason != DetectReason::kOk) continue;
        ++found;
        EXPECT_EQ(d.node_line, d.segment_line) << "the node is the segment's own end";
        worst_o = std::max(worst_o, (d.origin - f.o).norm());
        worst_p = std::max({worst_p, (d.p0 - f.p0).norm(), (d.p1 - f.p1).norm(), (d.p2 - f.p2).norm()});
      }
    }
  }
  std::printf("finite segment end as the node: %d of %d frames, worst O_o error %.3f px, worst p0/p1/p2 %.3f px\n",
              found, cases, worst_o, worst_p);
  ASSERT_GE(cases, 15);
  EXPECT_EQ(found, cases);
  EXPECT_LT(worst_o, 0.25);
  EXPECT_LT(worst_p, 0.25);
}

}  // namespace
}  // namespace slvnav::cross_light_image::test
