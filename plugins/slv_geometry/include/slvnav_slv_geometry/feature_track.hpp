// Frame-to-frame identity of the floor segment and node from image continuity alone (docs/math.md §2.5 rule 2, §11).
//
// One tracker serves both paths, so that they pair frames alike: cross_light_simulator (over the forward model's
// candidates) and cross_light_detector (over the lines it finds in an image). Each frame, the source asks
// continues() of its candidates (to prefer the tracked segment when keep_segment is set, and to know whether its
// choice is the tracked one), then reports its choice with accept() or a frame without features with miss().
// Everything is in pixels: the tracker knows nothing of the floor pattern, the pose or the truth.
#pragma once

#include <slvnav/params.hpp>
#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>

#include <cstdint>
#include <limits>

namespace slvnav::cross_light {

/// The image gates of one track.
struct TrackGates {
  double max_px = 40.0;                ///< largest image motion of the node between two frames of one track
  double max_angle = 10.0 * kDegToRad; ///< largest change of the segment's image direction, rad
  int max_missed = 2;                  ///< frames in a row without features before the track ends
};

/// The gates' parameters, shared by every source that tracks (cross_light_simulator, cross_light_detector).
inline constexpr ParamSpec kTrackParams[] = {
    {"track_max", ParamType::kReal, "px", "40", 0, kNoMax, 0, nullptr,
     "largest node motion between frames that keeps the track (also < 0.4 x the node spacing in the image)",
     kMinExclusive},
    {"track_max_angle", ParamType::kReal, "deg", "10", 0, 90, 0, nullptr,
     "largest change of the segment's image direction that keeps the track"},
    {"track_max_missed", ParamType::kInt, "", "2", 0, 1000, 0, nullptr,
     "frames in a row without features after which the track ends"},
};
/// The gates kTrackParams describe.
TrackGates track_gates_from_params(const Params& params);

/// One candidate of a frame in image terms: a point on the segment's image line, the line's direction (either
/// sign), the node pixel, and the smallest image distance between two nodes along the line (infinity when one
/// node is in view): a neighbouring node must not pass for the tracked one.
struct TrackCandidate {
  Vec2 line_point = Vec2::Zero();
  Vec2 line_dir = Vec2::UnitX();
  Vec2 node = Vec2::Zero();
  double node_spacing_px = std::numeric_limits<double>::infinity();
};

class FeatureTracker {
 public:
  explicit FeatureTracker(const TrackGates& gates = TrackGates{}) : gates_(gates) {}

  /// Forgets the track (the next accepted frame starts a new one); keeps the count of tracks started.
  void reset() { active_ = false; missed_ = 0; }
  /// Whether `c` shows the tracked segment and node: its direction within max_angle of the track's, and the
  /// tracked node within min(max_px, 0.4 x node spacing) of both its node and its line (a parallel neighbour
  /// is a grid spacing away, and so is the next node along the line).
  bool continues(const TrackCandidate& c) const;
  /// The frame's chosen features: they continue the track when continues(c), else start a new track. Returns
  /// the frame's TrackId (never 0).
  TrackId accept(const TrackCandidate& c);
  /// A frame without features: after max_missed of them in a row the track ends.
  void miss();

  bool active() const { return active_; }
  /// The node pixel of the last accepted frame (valid while active()).
  const Vec2& node() const { return node_; }
  /// The segment's image direction in the last accepted frame (unit, either sign).
  const Vec2& dir() const { return dir_; }
  std::int64_t tracks_started() const { return tracks_started_; }
  const TrackGates& gates() const { return gates_; }

 private:
  TrackGates gates_;
  bool active_ = false;
  int missed_ = 0;
  Vec2 dir_ = Vec2::UnitX();
  Vec2 node_ = Vec2::Zero();
  TrackId id_ = 0;
  std::int64_t tracks_started_ = 0;
};

}  // namespace slvnav::cross_light
