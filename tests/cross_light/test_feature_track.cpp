// The image-continuity tracker shared by cross_light_simulator and cross_light_detector (feature_track.hpp): what
// keeps a track (the node moving less than min(track_max, 0.4 x node spacing), the direction within
// track_max_angle, either sign), what starts a new one (a larger motion, a parallel line one spacing away, a
// perpendicular line through the same node, max_missed frames without features), that ids are never 0, the
// parameters, and the forward model's candidate in the tracker's terms.
#include <slvnav_slv_geometry/feature_track.hpp>
#include <slvnav_slv_geometry/forward_model.hpp>
#include <slvnav/random.hpp>

#include <slvnav/testing.hpp>

#include <gtest/gtest.h>

#include <limits>
#include <set>
#include <vector>

namespace slvnav::cross_light {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// A candidate of a line through `node` along `dir` (any length), with the line point placed `along` px from
/// the node so that the tracker cannot rely on line_point == node.
TrackCandidate candidate(const Vec2& node, const Vec2& dir, double spacing = kInfinity, double along = 57.0) {
  TrackCandidate c;
  c.node = node;
  c.line_dir = dir;
  c.line_point = node + along * dir.normalized();
  c.node_spacing_px = spacing;
  return c;
}

Vec2 unit(double angle) { return Vec2(std::cos(angle), std::sin(angle)); }

const Vec2 kNode(320.0, 240.0);
const Vec2 kDir = unit(0.3);                       // the segment's image direction
const Vec2 kAcross(-kDir.y(), kDir.x());           // perpendicular to it

TEST(FeatureTracker, DefaultGatesAreThoseOfTheParameters) {
  const TrackGates g;
  EXPECT_DOUBLE_EQ(g.max_px, 40.0);
  EXPECT_DOUBLE_EQ(g.max_angle, 10.0 * kDegToRad);
  EXPECT_EQ(g.max_missed, 2);
  const TrackGates from_params = track_gates_from_params(slvnav::testing::params_from_yaml(kTrackParams));
  EXPECT_DOUBLE_EQ(from_params.max_px, g.max_px);
  EXPECT_NEAR(from_params.max_angle, g.max_angle, 1e-15);
  EXPECT_EQ(from_params.max_missed, g.max_missed);
  // A gate of 0 px would keep no track: the declaration refuses it, naming the key and the bound.
  const std::string errors = slvnav::testing::param_errors(kTrackParams, "track_max_px: 0");
  EXPECT_NE(errors.find("track_max_px = 0; violated constraint: track_max_px > 0"), std::string::npos) << errors;
}

TEST(FeatureTracker, ANodeMovingLessThanTheGateKeepsItsId) {
  FeatureTracker t;
  EXPECT_FALSE(t.active());
  EXPECT_FALSE(t.continues(candidate(kNode, kDir)));  // nothing to continue yet
  const TrackId id = t.accept(candidate(kNode, kDir));
  EXPECT_NE(id, 0u);
  EXPECT_TRUE(t.active());
  EXPECT_EQ(t.tracks_started(), 1);
  // 30 frames each moving the node 39 px (under the 40 px gate) along, across and diagonally, with the line's
  // direction turning 9 deg either way (under 10 deg) and its sign flipping (a direction has either sign).
  Vec2 node = kNode;
  double angle = 0.3;
  for (int k = 0; k < 30; ++k) {
    const Vec2 step = 39.0 * unit(0.7 * k);
    node += step;
    angle += (k % 2 == 0 ? 9.0 : -9.0) * kDegToRad;
    const Vec2 dir = (k % 3 == 0 ? -1.0 : 1.0) * unit(angle);
    // The new line passes through the new node; the old node is within 39 px of it.
    const TrackCandidate c = candidate(node, dir);
    ASSERT_TRUE(t.continues(c)) << k;
    EXPECT_EQ(t.accept(c), id) << k;
    EXPECT_EQ(t.node(), node);
    EXPECT_NEAR(std::abs(t.dir().dot(dir.normalized())), 1.0, 1e-12);
    EXPECT_NEAR(t.dir().norm(), 1.0, 1e-12);
  }
  EXPECT_EQ(t.tracks_started(), 1);
}

TEST(FeatureTracker, MovingMoreThanMinOfTrackMaxAndFourTenthsOfTheSpacingStartsANewId) {
  struct Case {
    double spacing;  // node spacing in the image, px
    double gate;     // min(track_max = 40, 0.4 x spacing)
  };
  for (const Case& c : {Case{kInfinity, 40.0}, Case{200.0, 40.0}, Case{100.0, 40.0}, Case{60.0, 24.0},
                        Case{30.0, 12.0}}) {
    for (const Vec2& direction : {kDir, kAcross, Vec2((kDir + kAcross).normalized())}) {
      {  // just inside the gate: the same id
        FeatureTracker t;
        const TrackId id = t.accept(candidate(kNode, kDir, c.spacing));
        EXPECT_EQ(t.accept(candidate(kNode + (c.gate - 0.5) * direction, kDir, c.spacing)), id)
            << "spacing " << c.spacing << " gate " << c.gate;
      }
      {  // just outside: a new id, which the next frame continues
        FeatureTracker t;
        const TrackId id = t.accept(candidate(kNode, kDir, c.spacing));
        const Vec2 moved = kNode + (c.gate + 0.5) * direction;
        EXPECT_FALSE(t.continues(candidate(moved, kDir, c.spacing)));
        const TrackId next = t.accept(candidate(moved, kDir, c.spacing));
        EXPECT_NE(next, id) << "spacing " << c.spacing << " gate " << c.gate;
        EXPECT_NE(next, 0u);
        EXPECT_EQ(t.accept(candidate(moved + Vec2(1.0, -1.0), kDir, c.spacing)), next);
        EXPECT_EQ(t.tracks_started(), 2);
      }
    }
  }
  // The gate follows track_max when it is the smaller.
  TrackGates tight;
  tight.max_px = 10.0;
  FeatureTracker t(tight);
  const TrackId id = t.accept(candidate(kNode, kDir, 200.0));
  EXPECT_EQ(t.accept(candidate(kNode + 9.5 * kDir, kDir, 200.0)), id);
  EXPECT_NE(t.accept(candidate(kNode + 9.5 * kDir + 10.5 * kDir, kDir, 200.0)), id);
}

TEST(FeatureTracker, AParallelLineOneSpacingAwayStartsANewId) {
  // A grid seen at ~2.8 m: neighbouring nodes and lines 200 px apart in the image.
  const double spacing = 200.0;
  FeatureTracker t;
  const TrackId id = t.accept(candidate(kNode, kDir, spacing));
  // The parallel neighbour line, with its node beside the tracked one.
  const TrackCandidate parallel = candidate(kNode + spacing * kAcross, kDir, spacing);
  EXPECT_FALSE(t.continues(parallel));
  EXPECT_NE(t.accept(parallel), id);
  // The next node along the same line.
  FeatureTracker u;
  const TrackId id_u = u.accept(candidate(kNode, kDir, spacing));
  const TrackCandidate next_node = candidate(kNode + spacing * kDir, kDir, spacing);
  EXPECT_FALSE(u.continues(next_node));
  EXPECT_NE(u.accept(next_node), id_u);
  // A candidate whose node is near the tracked one but whose line is a spacing away (the line test alone).
  FeatureTracker v;
  const TrackId id_v = v.accept(candidate(kNode, kDir, spacing));
  TrackCandidate off_line = candidate(kNode + Vec2(5.0, 5.0), kDir, spacing);
  off_line.line_point = kNode + spacing * kAcross;
  EXPECT_FALSE(v.continues(off_line));
  EXPECT_NE(v.accept(off_line), id_v);
}

TEST(FeatureTracker, APerpendicularLineThroughTheSameNodeStartsANewId) {
  FeatureTracker t;
  const TrackId id = t.accept(candidate(kNode, kDir, 200.0));
  // The other grid family's line through the very same node: only the direction differs.
  const TrackCandidate across = candidate(kNode, kAcross, 200.0);
  EXPECT_FALSE(t.continues(across));
  const TrackId other = t.accept(across);
  EXPECT_NE(other, id);
  // ... and back: a new id again, not the first one.
  const TrackId back = t.accept(candidate(kNode, kDir, 200.0));
  EXPECT_NE(back, other);
  EXPECT_NE(back, id);
  // The angle gate itself: 9.5 deg keeps, 10.5 deg does not (default track_max_angle 10 deg).
  FeatureTracker u;
  const TrackId id_u = u.accept(candidate(kNode, kDir));
  EXPECT_EQ(u.accept(candidate(kNode, unit(0.3 + 9.5 * kDegToRad))), id_u);
  EXPECT_NE(u.accept(candidate(kNode, unit(0.3 + 9.5 * kDegToRad + 10.5 * kDegToRad))), id_u);
}

TEST(FeatureTracker, MaxMissedMissesInARowEndTheTrack) {
  for (int max_missed : {0, 1, 2, 5}) {
    TrackGates g;
    g.max_missed = max_missed;
    FeatureTracker t(g);
    const TrackId id = t.accept(candidate(kNode, kDir));
    // max_missed misses: the track survives and the same node continues it.
    for (int k = 0; k < max_missed; ++k) t.miss();
    EXPECT_TRUE(t.active()) << max_missed;
    EXPECT_EQ(t.accept(candidate(kNode + Vec2(3.0, 0.0), kDir)), id) << max_missed;
    // A detection in between resets the count: max_missed again, still the same track.
    for (int k = 0; k < max_missed; ++k) t.miss();
    EXPECT_EQ(t.accept(candidate(kNode, kDir)), id) << max_missed;
    // One more than max_missed: the track ends, and the very same node starts a new one.
    for (int k = 0; k <= max_missed; ++k) t.miss();
    EXPECT_FALSE(t.active()) << max_missed;
    EXPECT_FALSE(t.continues(candidate(kNode, kDir)));
    const TrackId next = t.accept(candidate(kNode, kDir));
    EXPECT_NE(next, id) << max_missed;
    EXPECT_NE(next, 0u);
    EXPECT_EQ(t.tracks_started(), 2);
  }
  // Misses without a track do nothing; reset() ends the track but keeps the count of tracks started.
  FeatureTracker t;
  t.miss();
  EXPECT_FALSE(t.active());
  const TrackId id = t.accept(candidate(kNode, kDir));
  t.reset();
  EXPECT_FALSE(t.active());
  const TrackId after_reset = t.accept(candidate(kNode, kDir));
  EXPECT_NE(after_reset, id);
  EXPECT_EQ(t.tracks_started(), 2);
}

TEST(FeatureTracker, IdsAreNeverZeroAndNeverRepeatBetweenTracks) {
  FeatureTracker t;
  std::set<TrackId> seen;
  TrackId previous = 0;
  Xoshiro256 rng(3);
  for (int k = 0; k < 20000; ++k) {
    // Alternate kept frames and jumps of 100 px (new tracks), with misses now and then.
    const bool jump = k % 3 == 0;
    const Vec2 node = jump ? Vec2(rng.uniform_symmetric(300.0) + 320.0, rng.uniform_symmetric(200.0) + 240.0)
                           : t.node() + Vec2(rng.uniform_symmetric(5.0), rng.uniform_symmetric(5.0));
    if (jump && t.active() && (node - t.node()).norm() < 45.0) continue;  // not a jump after all
    if (k % 17 == 0) t.miss();
    const bool continues = t.continues(candidate(node, kDir));
    const TrackId id = t.accept(candidate(node, kDir));
    ASSERT_NE(id, 0u) << k;
    if (continues) {
      EXPECT_EQ(id, previous) << k;
    } else {
      EXPECT_TRUE(seen.insert(id).second) << "id " << id << " reused at frame " << k;
    }
    previous = id;
  }
  EXPECT_EQ(static_cast<std::int64_t>(seen.size()), t.tracks_started());
  EXPECT_GT(t.tracks_started(), 6000);
}

// ---- the forward model's candidate in the tracker's terms ----

TEST(FeatureTracker, ForwardModelCandidateIsTheFramesPixelsAndNodeSpacing) {
  SensorConfig sensor;
  ASSERT_TRUE(build_sensor(sensor_a_settings(), sensor).is_ok());
  const double s = 1.0;
  const ForwardModel model(sensor, FloorPattern::grid(s));
  Xoshiro256 rng(21);
  int checked = 0, with_neighbour = 0;
  for (int i = 0; i < 400; ++i) {
    const double h = 1.5 + 8.0 * rng.uniform01();
    const Mat3 C_bw = dcm_from_euler(rng.uniform_symmetric(0.15), rng.uniform_symmetric(0.15), rng.uniform_symmetric(kPi));
    const CameraPose cam = camera_pose_from_body(sensor, C_bw, Vec3(rng.uniform_symmetric(3.0), rng.uniform_symmetric(3.0), h));
    FrameFeatures f;
    if (model.render(cam, nullptr, f) != FrameReason::kOk) continue;
    ++checked;
    const TrackCandidate c = f.track_candidate();
    EXPECT_EQ(c.node, f.o);
    EXPECT_NEAR(c.line_dir.norm(), 1.0, 1e-12);
    // p1 and p2 lie on the candidate's line, and so does the node (all three are on the segment's image line).
    const Vec2 n(-c.line_dir.y(), c.line_dir.x());
    EXPECT_LT(std::abs(n.dot(f.p1 - c.line_point)), 1e-9);
    EXPECT_LT(std::abs(n.dot(f.p2 - c.line_point)), 1e-9);
    EXPECT_LT(std::abs(n.dot(f.o - c.line_point)), 1e-6 * (f.o - c.line_point).norm() + 1e-9);
    // The spacing is the image distance to the nearer in-view neighbour node along the line (the truth's
    // node_w +- s dir_w), infinity when neither is in view. Neighbours within a pixel of the image's usable border
    // may count either way (the model clips the line, this test projects points).
    const double m = sensor.gates.margin_px;
    double nearest_inside = kInfinity;  // neighbours clearly in view
    double nearest_any = kInfinity;     // neighbours in view or on the border
    std::vector<double> distances;
    for (double sign : {-1.0, 1.0}) {
      const Vec3 q_w = f.node_w + sign * s * Vec3(f.dir_w.x(), f.dir_w.y(), 0.0);
      const Vec3 q_c = cam.C_cw.transpose() * (q_w - cam.p_w);
      if (q_c.z() <= 0.0) continue;
      const Vec2 px = project(sensor.camera, q_c);
      const double d = (px - f.o).norm();
      distances.push_back(d);
      if (inside_image(sensor.camera, px, m + 1.0)) nearest_inside = std::min(nearest_inside, d);
      if (inside_image(sensor.camera, px, m - 1.0)) nearest_any = std::min(nearest_any, d);
    }
    EXPECT_EQ(c.node_spacing_px, f.node_spacing_px);
    if (std::isfinite(f.node_spacing_px)) {
      ++with_neighbour;
      bool one_of_them = false;
      for (double d : distances) one_of_them |= std::abs(f.node_spacing_px - d) < 1e-6 * d;
      EXPECT_TRUE(one_of_them) << i << ": " << f.node_spacing_px;
      EXPECT_LE(f.node_spacing_px, nearest_inside * (1 + 1e-9)) << i;
      EXPECT_GE(f.node_spacing_px, nearest_any * (1 - 1e-9)) << i;
    } else {
      EXPECT_TRUE(std::isinf(nearest_inside)) << i << ": a neighbour is in view " << nearest_inside << " px away";
    }
  }
  EXPECT_GT(checked, 150);
  EXPECT_GT(with_neighbour, 100);
  // A segment list has one node per segment: nothing along the line can pass for it.
  FloorPattern pieces;
  ASSERT_TRUE(FloorPattern::make_segments({-0.5, 0.3, 1.0, 0.3}, pieces).is_ok());
  const ForwardModel segments(sensor, pieces);
  FrameFeatures f;
  ASSERT_EQ(segments.render(camera_pose_from_body(sensor, Mat3::Identity(), Vec3(0, 0, 2)), nullptr, f), FrameReason::kOk);
  EXPECT_TRUE(std::isinf(f.node_spacing_px));
  EXPECT_TRUE(std::isinf(f.track_candidate().node_spacing_px));
}

}  // namespace
}  // namespace slvnav::cross_light
