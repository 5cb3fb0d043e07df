// Image-continuity tracking of the floor segment and node; see feature_track.hpp.
#include <slvnav_slv_geometry/feature_track.hpp>

#include <algorithm>
#include <cmath>

namespace slvnav::cross_light {

TrackGates track_gates_from_params(const Params& params) {
  TrackGates out;
  out.max_px = params.real("track_max");
  out.max_angle = params.real("track_max_angle");
  out.max_missed = static_cast<int>(params.integer("track_max_missed"));
  return out;
}

bool FeatureTracker::continues(const TrackCandidate& c) const {
  if (!active_) return false;
  const Vec2 d = c.line_dir.normalized();
  if (!(std::abs(d.dot(dir_)) > std::cos(gates_.max_angle))) return false;
  const double gate = std::min(gates_.max_px, 0.4 * c.node_spacing_px);
  const Vec2 r = node_ - c.line_point;
  const double off_line = std::abs(d.x() * r.y() - d.y() * r.x());
  return (c.node - node_).norm() < gate && off_line < gate;
}

TrackId FeatureTracker::accept(const TrackCandidate& c) {
  if (!continues(c)) {
    ++tracks_started_;
    // Ids cycle through 1 .. 2^32-1: 0 stays "no track", and two live tracks never share an id.
    id_ = static_cast<TrackId>((tracks_started_ - 1) % 0xffffffffLL) + 1u;
  }
  active_ = true;
  missed_ = 0;
  dir_ = c.line_dir.normalized();
  node_ = c.node;
  return id_;
}

void FeatureTracker::miss() {
  if (active_ && ++missed_ > gates_.max_missed) active_ = false;
}

}  // namespace slvnav::cross_light
