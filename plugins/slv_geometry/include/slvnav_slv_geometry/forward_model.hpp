// The cross-light forward model (docs/math.md §2.5-2.6, §3; paper Section 4.1 / Figure 4(b)): from a camera pose over
// the floor z_w = 0 and a floor pattern, where the laser cross lands, which segment and node the sensor uses, and
// the noise-free pixels of P0 (cross centre), P1 (on the s1 laser line), P2 (on the s2 laser line) and the node O_o.
//
// Called by the cross_light_simulator node once per frame (render()), and by tests (features_on_line() for a given
// segment). Works in world ENU metres and camera coordinates; allocates nothing per call.
#pragma once

#include <slvnav_slv_geometry/feature_track.hpp>
#include <slvnav_slv_geometry/sensor.hpp>

#include <slvnav/params.hpp>

#include <cstdint>
#include <vector>

namespace slvnav::cross_light {

/// Camera pose in the world: C_cw maps camera to world, p_w is the camera centre in world (m).
struct CameraPose {
  Mat3 C_cw = Mat3::Identity();
  Vec3 p_w = Vec3::Zero();
};

/// The camera pose of a body pose (docs/math.md §8, §2.8): C_cw = C_bw C_cb, p_cam = p_body + C_bw l^b.
CameraPose camera_pose_from_body(const SensorConfig& sensor, const Mat3& C_bw, const Vec3& p_w);

/// A straight piece of the floor pattern: points origin + s * dir (dir a unit vector in the floor, world x-y),
/// s in [s_min, s_max] (+-infinity for the infinite grid lines). `dir` is the pattern's positive direction: the
/// segment frame's X_o is aligned with it when x_sign is applied (docs/math.md §2.5 rule 1).
struct FloorSegment {
  Vec2 origin = Vec2::Zero();
  Vec2 dir = Vec2::UnitX();
  double s_min = 0.0;
  double s_max = 0.0;
};

/// The floor pattern: either the square grid (lines x_w = i*s are family 0 with positive direction +y_w and node
/// index j at y_w = j*s; lines y_w = j*s are family 1 with direction +x_w and node index i at x_w = i*s), or a list
/// of finite segments [x1, y1, x2, y2] (family 2, line = list index, node 0 = the first end point, direction from
/// the first end point to the second).
struct FloorPattern {
  enum class Kind { kGrid, kSegments };
  Kind kind = Kind::kGrid;
  double spacing = 1.0;                ///< grid spacing, m
  std::vector<FloorSegment> segments;  ///< kSegments only

  static FloorPattern grid(double spacing);
  /// From groups of four numbers [x1, y1, x2, y2] (m); empty or zero-length pieces are rejected by make_segments.
  static Status make_segments(const std::vector<double>& xyxy, FloorPattern& out);
};

/// The floor pattern's parameters, shared by every node that knows the floor (cross_light_simulator,
/// cross_light_renderer, floor_pattern_pose); floor_pattern_from_params() reads them.
inline constexpr const char* kPatternChoices = "grid|segments";  ///< words of `pattern`
inline constexpr ParamSpec kFloorPatternParams[] = {
    {"pattern", ParamType::kChoice, "", "grid", 0, 0, 0, kPatternChoices,
     "floor pattern: the square grid of grid_spacing, or the list segments_m"},
    {"grid_spacing", ParamType::kReal, "m", "1", 1e-3, kNoMax, 0, nullptr,
     "grid: lines x_w = i*s and y_w = j*s, nodes (i*s, j*s) are the segment origins"},
    {"segments", ParamType::kRealVector, "m", "[0, 0, 1, 0]", kNoMin, kNoMax, 0, nullptr,
     "pattern = segments: groups of 4 [x1, y1, x2, y2] in world ENU; (x1, y1) is the origin O_o, X_o runs to (x2, y2)"},
};
/// The pattern kFloorPatternParams describe; errors name the YAML key.
Status floor_pattern_from_params(const Params& params, FloorPattern& out);

inline constexpr std::int32_t kFamilyGridX = 0;     ///< grid lines x_w = const
inline constexpr std::int32_t kFamilyGridY = 1;     ///< grid lines y_w = const
inline constexpr std::int32_t kFamilySegments = 2;  ///< the segment list

/// What one frame of the forward model saw. Points in camera coordinates (m), pixels noise-free. `segment`,
/// `x_sign`, `node_w` and `dir_w` are the truth: the simulator publishes them only on its evaluation-only port.
struct FrameFeatures {
  Vec3 P0_c = Vec3::Zero(), P1_c = Vec3::Zero(), P2_c = Vec3::Zero(), O_c = Vec3::Zero();
  Vec2 p0 = Vec2::Zero(), p1 = Vec2::Zero(), p2 = Vec2::Zero(), o = Vec2::Zero();
  Vec3 node_w = Vec3::Zero();   ///< O_o in world
  Vec2 dir_w = Vec2::UnitX();   ///< the segment's positive pattern direction in the floor
  SegmentId segment;
  std::int32_t x_sign = 0;      ///< +1 when P2 -> P1 runs along dir_w
  double b_m = 0.0;             ///< |P1 - P2|, m
  double h_m = 0.0;             ///< distance of P0 from the segment line, m (unsigned)
  double node_spacing_px = std::numeric_limits<double>::infinity();  ///< image distance to the nearest in-view neighbour node on the line
  /// The frame in the tracker's image terms (feature_track.hpp), from these pixels.
  TrackCandidate track_candidate() const;
};

/// Why a frame produced no features (the simulator counts each under the name returned by frame_reason_name()).
enum class FrameReason : int {
  kOk = 0,
  kCameraNotDown,    ///< camera at or below the floor, or tilted more than gate_max_tilt from the floor normal
  kCrossNotVisible,  ///< the laser axis misses the floor in front of the projector, or P0 is outside the image
  kNoSegment,        ///< no segment crosses both visible laser lines with a node in the image
  kDegenerate,       ///< candidates exist but none passes the b / h / angle gates (e.g. segment through P0)
  kCount
};
const char* frame_reason_name(FrameReason r);

/// The frame generator of the simulator. Holds the sensor and the pattern; const after construction.
class ForwardModel {
 public:
  ForwardModel(const SensorConfig& sensor, FloorPattern pattern);

  /// Picks the segment of docs/math.md §2.5-2.6: among the pattern lines that cross both laser lines inside the image
  /// and have a node in the image, the one passing all §2.6 gates that maximises min(b, 2|h|) (metres). The node
  /// is the in-image node nearest to the foot of P0 on the line. With `track` (keep_segment), the candidate that continues the image track (feature_track.hpp) wins while it
  /// passes the gates, and on each line the node nearest the tracked node pixel is tried first: the preference is
  /// the detector's, made from pixels, never from the truth. Returns kOk and fills `out`, or the reason.
  FrameReason render(const CameraPose& pose, const FeatureTracker* track, FrameFeatures& out) const;

  /// Features of one given floor line and node, without selection or gates (test vectors of docs/math.md §8). Returns
  /// false when a laser line misses the segment line, a point is behind the camera, or P0 misses the floor.
  bool features_on_line(const CameraPose& pose, const FloorSegment& line, const Vec3& node_w, FrameFeatures& out) const;

  /// Every grid feature in view (ours, beyond the paper), noise-free: the nodes whose image lies at least
  /// gate_margin inside the image and whose ray meets the floor within `max_incidence` (rad) of the floor normal,
  /// the crossings of each lit laser line with the grid lines (same rules; points within `node_clearance` (m) of a
  /// node are left out: there the crossing's line is ambiguous), and the cross centre when it is in the image.
  /// Grid pattern only (returns false for `segments`, or when the camera is not above the floor looking down).
  bool floor_features(const CameraPose& pose, double max_incidence, double node_clearance, FloorFeatures& out) const;

  const SensorConfig& sensor() const { return sensor_; }
  const FloorPattern& pattern() const { return pattern_; }

 private:
  struct Cross;  // P0 and the two laser lines on the floor for one pose
  bool cross_on_floor(const CameraPose& pose, Cross& cross) const;
  bool visible_interval(const CameraPose& pose, const Vec2& origin, const Vec2& dir, bool lit_only, double& lo,
                        double& hi) const;
  bool visible_point(const CameraPose& pose, const Vec3& X_w, double cos_max_incidence, Vec2& px) const;
  bool fill_features(const CameraPose& pose, const Cross& cross, const FloorSegment& line, double t1, double t2,
                     const Vec3& node_w, FrameFeatures& out) const;

  // render()'s selection: every candidate goes through consider(); true ends the search (the tracked segment).
  struct Selection;
  struct GridLine;
  bool consider(Selection& sel, const FloorSegment& line, double t1, double t2, const Vec3& node_w,
                const SegmentId& id, double node_spacing_px) const;
  bool grid_candidates(Selection& sel) const;
  bool segment_candidates(Selection& sel) const;
  /// The node tried on a grid line: nearest the foot of P0, or with a track the in-view node nearest its pixel.
  std::int64_t grid_node(const Selection& sel, const GridLine& g) const;
  bool node_pixel(const CameraPose& pose, const GridLine& g, std::int64_t node, Vec2& px) const;
  double neighbour_spacing_px(const CameraPose& pose, const GridLine& g, std::int64_t node) const;

  SensorConfig sensor_;
  FloorPattern pattern_;
};

}  // namespace slvnav::cross_light
