// Forward model of the cross-light sensor over a floor pattern (docs/math.md §2.5-2.6, §3).
#include <slvnav_slv_geometry/forward_model.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace slvnav::cross_light {

namespace {

// Floor points farther than this from the cross centre are never used: it bounds the grid enumeration when the
// horizon is in view (possible only for wide lenses at large tilt). At 200 m the §2.6 gates fail anyway.
constexpr double kMaxRange = 200.0;  // m
constexpr double kMinDepth = 1e-6;   // m, points closer to the camera plane are "behind"
constexpr double kInf = std::numeric_limits<double>::infinity();

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

Vec3 floor_point(const Vec2& xy) { return {xy.x(), xy.y(), 0.0}; }

}  // namespace

const char* frame_reason_name(FrameReason r) {
  switch (r) {
    case FrameReason::kOk: return "frames_emitted";
    case FrameReason::kCameraNotDown: return "frames_camera_not_down";
    case FrameReason::kCrossNotVisible: return "frames_cross_not_visible";
    case FrameReason::kNoSegment: return "frames_no_segment";
    case FrameReason::kDegenerate: return "frames_degenerate";
    case FrameReason::kCount: break;
  }
  return "frames_unknown";
}

CameraPose camera_pose_from_body(const SensorConfig& sensor, const Mat3& C_bw, const Vec3& p_w) {
  CameraPose pose;
  pose.C_cw = C_bw * sensor.C_cb;
  pose.p_w = p_w + C_bw * sensor.lever_arm_b;
  return pose;
}

FloorPattern FloorPattern::grid(double spacing) {
  FloorPattern p;
  p.kind = Kind::kGrid;
  p.spacing = spacing;
  return p;
}

Status FloorPattern::make_segments(const std::vector<double>& xyxy, FloorPattern& out) {
  if (xyxy.empty()) return Status::error("segments_m: the floor pattern is empty");
  if (xyxy.size() % 4 != 0) {
    return Status::error("segments_m: needs groups of 4 numbers [x1, y1, x2, y2], got " +
                         std::to_string(xyxy.size()) + " numbers");
  }
  out.kind = Kind::kSegments;
  out.segments.clear();
  for (std::size_t k = 0; k < xyxy.size(); k += 4) {
    const Vec2 a(xyxy[k], xyxy[k + 1]), b(xyxy[k + 2], xyxy[k + 3]);
    const double len = (b - a).norm();
    if (!std::isfinite(len) || len <= 1e-9) {
      return Status::error("segments_m: segment " + std::to_string(k / 4) + " has zero length or is not finite");
    }
    out.segments.push_back(FloorSegment{a, (b - a) / len, 0.0, len});
  }
  return Status::ok();
}

Status floor_pattern_from_params(const Params& params, FloorPattern& out) {
  if (params.choice<int>("pattern") == choice_index(kPatternChoices, "segments")) return FloorPattern::make_segments(params.reals("segments"), out);
  out = FloorPattern::grid(params.real("grid_spacing"));
  return Status::ok();
}

struct ForwardModel::Cross {
  Vec3 P0_w;
  Vec2 e[2];          // floor directions of the s1 and s2 laser lines
  double lo[2], hi[2];  // visible (lit, in front, in image) parameter range along e[i] from P0
};

ForwardModel::ForwardModel(const SensorConfig& sensor, FloorPattern pattern)
    : sensor_(sensor), pattern_(std::move(pattern)) {}

bool ForwardModel::cross_on_floor(const CameraPose& pose, Cross& cross) const {
  const Vec3 a_w = pose.C_cw * sensor_.axis_c;
  const Vec3 L_w = pose.p_w + pose.C_cw * sensor_.exit_c;
  if (!floor_point(L_w, a_w, cross.P0_w)) return false;  // the laser axis must go down to the floor
  cross.P0_w.z() = 0.0;
  for (int i = 0; i < 2; ++i) {
    const Vec3 n_w = pose.C_cw * sensor_.plane[i].n;
    const Vec2 e(n_w.y(), -n_w.x());  // n_w x z_w: the plane's trace on the floor
    const double len = e.norm();
    if (len < 1e-12) return false;  // light plane parallel to the floor
    cross.e[i] = e / len;
  }
  return true;
}

bool ForwardModel::visible_interval(const CameraPose& pose, const Vec2& origin, const Vec2& dir, bool lit_only,
                                    double& lo, double& hi) const {
  // Camera coordinates of origin + t dir are A + t B; every visibility condition is linear in t once multiplied
  // by the (positive) depth, so the visible part of a floor line is one interval.
  const Mat3 C_wc = pose.C_cw.transpose();
  const Vec3 A = C_wc * (floor_point(origin) - pose.p_w);
  const Vec3 B = C_wc * Vec3(dir.x(), dir.y(), 0.0);
  const CameraIntrinsics& k = sensor_.camera;
  const double m = sensor_.gates.margin_px;
  lo = -kMaxRange;
  hi = kMaxRange;
  clip_interval(A.z() - kMinDepth, B.z(), lo, hi);
  clip_interval(k.fx * A.x() + (k.u0 - m) * A.z(), k.fx * B.x() + (k.u0 - m) * B.z(), lo, hi);
  clip_interval((k.width - 1 - m - k.u0) * A.z() - k.fx * A.x(), (k.width - 1 - m - k.u0) * B.z() - k.fx * B.x(), lo, hi);
  clip_interval(k.fy * A.y() + (k.v0 - m) * A.z(), k.fy * B.y() + (k.v0 - m) * B.z(), lo, hi);
  clip_interval((k.height - 1 - m - k.v0) * A.z() - k.fy * A.y(), (k.height - 1 - m - k.v0) * B.z() - k.fy * B.y(), lo,
       hi);
  if (lit_only) {  // only the half of each light plane in front of the exit point is lit
    clip_interval((A - sensor_.exit_c).dot(sensor_.axis_c), B.dot(sensor_.axis_c), lo, hi);
  }
  return lo <= hi;
}

bool ForwardModel::fill_features(const CameraPose& pose, const Cross& cross, const FloorSegment& line, double t1,
                                 double t2, const Vec3& node_w, FrameFeatures& out) const {
  const Mat3 C_wc = pose.C_cw.transpose();
  const Vec3 P1_w = cross.P0_w + t1 * Vec3(cross.e[0].x(), cross.e[0].y(), 0.0);
  const Vec3 P2_w = cross.P0_w + t2 * Vec3(cross.e[1].x(), cross.e[1].y(), 0.0);
  out.P0_c = C_wc * (cross.P0_w - pose.p_w);
  out.P1_c = C_wc * (P1_w - pose.p_w);
  out.P2_c = C_wc * (P2_w - pose.p_w);
  out.O_c = C_wc * (node_w - pose.p_w);
  if (out.P0_c.z() < kMinDepth || out.P1_c.z() < kMinDepth || out.P2_c.z() < kMinDepth || out.O_c.z() < kMinDepth) {
    return false;
  }
  const CameraIntrinsics& k = sensor_.camera;
  out.p0 = project(k, out.P0_c);
  out.p1 = project(k, out.P1_c);
  out.p2 = project(k, out.P2_c);
  out.o = project(k, out.O_c);
  out.node_w = node_w;
  out.dir_w = line.dir;
  const Vec2 p12 = (P1_w - P2_w).head<2>();
  out.b_m = p12.norm();
  out.h_m = std::abs(cross2(line.dir, cross.P0_w.head<2>() - P1_w.head<2>()));
  out.x_sign = p12.dot(line.dir) >= 0.0 ? 1 : -1;
  return true;
}

bool ForwardModel::features_on_line(const CameraPose& pose, const FloorSegment& line, const Vec3& node_w,
                                    FrameFeatures& out) const {
  Cross cross;
  if (!cross_on_floor(pose, cross)) return false;
  double t[2];
  for (int i = 0; i < 2; ++i) {
    // P0 + t e_i = origin + s dir
    const double det = cross2(line.dir, cross.e[i]);
    if (std::abs(det) < 1e-12) return false;
    const Vec2 r = line.origin - cross.P0_w.head<2>();
    t[i] = cross2(line.dir, r) / det;
  }
  return fill_features(pose, cross, line, t[0], t[1], node_w, out);
}

bool ForwardModel::visible_point(const CameraPose& pose, const Vec3& X_w, double cos_max_incidence, Vec2& px) const {
  const Vec3 ray_w = X_w - pose.p_w;
  const Vec3 X_c = pose.C_cw.transpose() * ray_w;
  if (X_c.z() < kMinDepth || -ray_w.z() < cos_max_incidence * ray_w.norm()) return false;
  px = project(sensor_.camera, X_c);
  return inside_image(sensor_.camera, px, sensor_.gates.margin_px);
}

bool ForwardModel::floor_features(const CameraPose& pose, double max_incidence, double node_clearance,
                                  FloorFeatures& out) const {
  out.has_centre = false;
  out.nodes_px.clear();
  out.crossings.clear();
  if (pattern_.kind != FloorPattern::Kind::kGrid) return false;
  if (!(pose.p_w.z() > 0.0) || !(-pose.C_cw(2, 2) > std::cos(sensor_.gates.max_tilt))) return false;
  const double s = pattern_.spacing;
  const double c_inc = std::cos(max_incidence);
  // Floor points beyond this horizontal distance from the camera are past the incidence limit.
  const double reach = std::min(kMaxRange, pose.p_w.z() * std::tan(max_incidence));
  const auto index_range = [&](double centre, std::int64_t& first, std::int64_t& last) {
    first = static_cast<std::int64_t>(std::ceil((centre - reach) / s));
    last = static_cast<std::int64_t>(std::floor((centre + reach) / s));
  };
  std::int64_t i0, i1, j0, j1;
  index_range(pose.p_w.x(), i0, i1);
  index_range(pose.p_w.y(), j0, j1);
  Vec2 px;
  for (std::int64_t i = i0; i <= i1; ++i) {
    double lo, hi;  // the visible part of the line x_w = i s, parametrised by y_w
    if (!visible_interval(pose, Vec2(i * s, 0.0), Vec2::UnitY(), false, lo, hi)) continue;
    for (std::int64_t j = std::max(j0, static_cast<std::int64_t>(std::ceil(lo / s)));
         j <= std::min(j1, static_cast<std::int64_t>(std::floor(hi / s))); ++j) {
      if (visible_point(pose, floor_point(Vec2(i * s, j * s)), c_inc, px)) out.nodes_px.push_back(px);
    }
  }
  Cross cross;
  if (!cross_on_floor(pose, cross)) return true;
  if (visible_point(pose, cross.P0_w, c_inc, px)) {
    out.has_centre = true;
    out.centre_px = px;
  }
  for (int laser = 0; laser < 2; ++laser) {
    double lo, hi;
    if (!visible_interval(pose, cross.P0_w.head<2>(), cross.e[laser], true, lo, hi)) continue;
    const Vec2 e = cross.e[laser];
    const Vec2 P0 = cross.P0_w.head<2>();
    for (int axis = 0; axis < 2; ++axis) {  // lines x_w = k s (axis 0), y_w = k s (axis 1)
      if (std::abs(e[axis]) < 1e-9) continue;
      // P0 + t e crosses coordinate `axis` = k s at t = (k s - P0[axis]) / e[axis], for t in [lo, hi].
      const double a = (P0[axis] + lo * e[axis]) / s, b = (P0[axis] + hi * e[axis]) / s;
      for (std::int64_t k = static_cast<std::int64_t>(std::ceil(std::min(a, b)));
           k <= static_cast<std::int64_t>(std::floor(std::max(a, b))); ++k) {
        const double t = (k * s - P0[axis]) / e[axis];
        const Vec2 q = P0 + t * e;
        const double other = q[1 - axis];
        if (std::abs(other - s * std::round(other / s)) < node_clearance) continue;
        if (visible_point(pose, floor_point(q), c_inc, px)) out.crossings.push_back({px, laser});
      }
    }
  }
  return true;
}

TrackCandidate FrameFeatures::track_candidate() const {
  TrackCandidate c;
  c.line_point = p1;  // p1 and p2 both lie on the segment's image line
  c.line_dir = (p1 - p2).norm() > 0.0 ? Vec2((p1 - p2).normalized()) : Vec2::UnitX();
  c.node = o;
  c.node_spacing_px = node_spacing_px;
  return c;
}

/// render()'s selection among candidate segments: the best so far, and whether any candidate had its node in view.
struct ForwardModel::Selection {
  Selection(const CameraPose& p, const Cross& c, const FeatureTracker* t, FrameFeatures& o)
      : pose(p), cross(c), track(t), out(o) {}
  const CameraPose& pose;
  const Cross& cross;
  const FeatureTracker* track;  ///< nullptr without keep_segment (or an inactive track)
  FrameFeatures& out;
  bool any_candidate = false;
  bool have_best = false;
  double best_score = -1.0;
  FrameFeatures cand;  // work space
};

bool ForwardModel::consider(Selection& sel, const FloorSegment& line, double t1, double t2, const Vec3& node_w,
                            const SegmentId& id, double node_spacing_px) const {
  FrameFeatures& cand = sel.cand;
  if (!fill_features(sel.pose, sel.cross, line, t1, t2, node_w, cand)) return false;
  if (!inside_image(sensor_.camera, cand.o, sensor_.gates.margin_px)) return false;  // node not in view
  sel.any_candidate = true;
  if (check_image_gates(sensor_, cand.p0, cand.p1, cand.p2, cand.o) != ImageGate::kOk) return false;
  cand.segment = id;
  cand.node_spacing_px = node_spacing_px;
  const bool preferred = sel.track != nullptr && sel.track->continues(cand.track_candidate());
  const double score = std::min(cand.b_m, 2.0 * cand.h_m);  // §2.6: the triangle size
  if (preferred || score > sel.best_score) {
    sel.best_score = score;
    sel.out = cand;
    sel.have_best = true;
  }
  return preferred;
}

/// One grid line (coordinate `fixed` = c, running along axis `along`) and its in-view nodes [first, last].
struct ForwardModel::GridLine {
  int fixed, along;
  double c, spacing;
  std::int64_t first, last;
  Vec3 node_point(std::int64_t node) const {
    Vec3 w = Vec3::Zero();
    w(fixed) = c;
    w(along) = static_cast<double>(node) * spacing;
    return w;
  }
};

bool ForwardModel::node_pixel(const CameraPose& pose, const GridLine& g, std::int64_t node, Vec2& px) const {
  const Vec3 q = pose.C_cw.transpose() * (g.node_point(node) - pose.p_w);
  if (q.z() < kMinDepth) return false;
  px = project(sensor_.camera, q);
  return true;
}

std::int64_t ForwardModel::grid_node(const Selection& sel, const GridLine& g) const {
  const double s = g.spacing;
  std::int64_t node = std::llround(sel.cross.P0_w(g.along) / s);  // nearest to the foot of P0
  node = std::min(std::max(node, g.first), g.last);
  if (sel.track == nullptr) return node;
  // keep_segment: on this line, the in-view node nearest the tracked node pixel (the detector's rule). The pixel's
  // ray cut with the floor gives the candidate; its neighbours are compared in pixels, since the projection can
  // make another node the nearer one in the image.
  Vec3 tracked_w;
  if (!pixel_floor_point(sensor_.camera, sel.pose.C_cw, sel.pose.p_w, sel.track->node(), tracked_w)) return node;
  const std::int64_t k0 = std::min(
      std::max(static_cast<std::int64_t>(std::llround(std::clamp(tracked_w(g.along) / s, -1e12, 1e12))), g.first),
      g.last);
  double best_px = kInf;
  for (std::int64_t k = std::max(k0 - 1, g.first); k <= std::min(k0 + 1, g.last); ++k) {
    Vec2 px;
    if (node_pixel(sel.pose, g, k, px) && (px - sel.track->node()).norm() < best_px) {
      best_px = (px - sel.track->node()).norm();
      node = k;
    }
  }
  return node;
}

double ForwardModel::neighbour_spacing_px(const CameraPose& pose, const GridLine& g, std::int64_t node) const {
  // What keeps a neighbour from passing as this node in the tracker: the image distance to the next in-view node
  // along the line (infinity when it is the only one).
  double spacing_px = kInf;
  Vec2 px_node;
  if (!node_pixel(pose, g, node, px_node)) return spacing_px;
  for (std::int64_t k : {node - 1, node + 1}) {
    Vec2 px;
    if (k >= g.first && k <= g.last && node_pixel(pose, g, k, px)) spacing_px = std::min(spacing_px, (px - px_node).norm());
  }
  return spacing_px;
}

bool ForwardModel::grid_candidates(Selection& sel) const {
  const Cross& cross = sel.cross;
  const double s = pattern_.spacing;
  for (int family = 0; family < 2; ++family) {
    // family 0: lines x = i s (coordinate axis 0 fixed, running along +y); family 1: lines y = j s.
    const int fixed = family == 0 ? 0 : 1;
    const int along = 1 - fixed;
    double c_lo = -kInf, c_hi = kInf;
    bool crossable = true;
    for (int i = 0; i < 2; ++i) {
      const double ef = cross.e[i](fixed);
      if (std::abs(ef) < 1e-12) {
        crossable = false;  // this laser line is parallel to the family
        break;
      }
      const double a = cross.P0_w(fixed) + cross.lo[i] * ef, b = cross.P0_w(fixed) + cross.hi[i] * ef;
      c_lo = std::max(c_lo, std::min(a, b));
      c_hi = std::min(c_hi, std::max(a, b));
    }
    if (!crossable || !(c_lo <= c_hi) || std::abs(c_lo) > 1e9 || std::abs(c_hi) > 1e9) continue;
    const auto first = static_cast<std::int64_t>(std::ceil(c_lo / s));
    const auto last = static_cast<std::int64_t>(std::floor(c_hi / s));
    for (std::int64_t line_index = first; line_index <= last; ++line_index) {
      const double c = static_cast<double>(line_index) * s;
      FloorSegment line;
      line.origin = Vec2::Zero();
      line.origin(fixed) = c;
      line.dir = Vec2::Zero();
      line.dir(along) = 1.0;
      line.s_min = -kInf;
      line.s_max = kInf;
      double n_lo, n_hi;
      if (!visible_interval(sel.pose, line.origin, line.dir, false, n_lo, n_hi)) continue;
      const GridLine g{fixed, along, c, s, static_cast<std::int64_t>(std::ceil(n_lo / s)),
                       static_cast<std::int64_t>(std::floor(n_hi / s))};
      if (g.first > g.last) continue;  // no node in view
      const std::int64_t node = grid_node(sel, g);
      SegmentId id;
      id.family = family;
      id.line = static_cast<std::int32_t>(line_index);
      id.node = static_cast<std::int32_t>(node);
      // Per laser line: t = (c - P0[fixed]) / e[fixed].
      const double t1 = (c - cross.P0_w(fixed)) / cross.e[0](fixed);
      const double t2 = (c - cross.P0_w(fixed)) / cross.e[1](fixed);
      if (consider(sel, line, t1, t2, g.node_point(node), id, neighbour_spacing_px(sel.pose, g, node))) return true;
    }
  }
  return false;
}

bool ForwardModel::segment_candidates(Selection& sel) const {
  const Cross& cross = sel.cross;
  for (std::size_t k = 0; k < pattern_.segments.size(); ++k) {
    const FloorSegment& seg = pattern_.segments[k];
    double t[2];
    bool hit = true;
    for (int i = 0; i < 2 && hit; ++i) {
      const double det = cross2(seg.dir, cross.e[i]);
      if (std::abs(det) < 1e-12) {
        hit = false;  // laser line parallel to the segment: no intersection
        break;
      }
      const Vec2 r = seg.origin - cross.P0_w.head<2>();
      t[i] = cross2(seg.dir, r) / det;
      const double s_on_seg = cross2(cross.e[i], r) / det;
      hit = t[i] >= cross.lo[i] && t[i] <= cross.hi[i] && s_on_seg >= seg.s_min && s_on_seg <= seg.s_max;
    }
    if (!hit) continue;
    SegmentId id;
    id.family = kFamilySegments;
    id.line = static_cast<std::int32_t>(k);
    id.node = 0;
    if (consider(sel, seg, t[0], t[1], floor_point(seg.origin), id, kInf)) return true;
  }
  return false;
}

FrameReason ForwardModel::render(const CameraPose& pose, const FeatureTracker* track, FrameFeatures& out) const {
  if (track != nullptr && !track->active()) track = nullptr;
  if (!(pose.p_w.z() > 0.0) || !(-pose.C_cw(2, 2) > std::cos(sensor_.gates.max_tilt))) {
    return FrameReason::kCameraNotDown;
  }
  Cross cross;
  if (!cross_on_floor(pose, cross)) return FrameReason::kCrossNotVisible;
  const Vec3 P0_c = pose.C_cw.transpose() * (cross.P0_w - pose.p_w);
  if (P0_c.z() < kMinDepth || !inside_image(sensor_.camera, project(sensor_.camera, P0_c), sensor_.gates.margin_px)) {
    return FrameReason::kCrossNotVisible;
  }
  for (int i = 0; i < 2; ++i) {
    if (!visible_interval(pose, cross.P0_w.head<2>(), cross.e[i], true, cross.lo[i], cross.hi[i])) {
      return FrameReason::kCrossNotVisible;
    }
  }
  Selection sel(pose, cross, track, out);
  const bool preferred = pattern_.kind == FloorPattern::Kind::kGrid ? grid_candidates(sel) : segment_candidates(sel);
  if (preferred || sel.have_best) return FrameReason::kOk;
  return sel.any_candidate ? FrameReason::kDegenerate : FrameReason::kNoSegment;
}

}  // namespace slvnav::cross_light
