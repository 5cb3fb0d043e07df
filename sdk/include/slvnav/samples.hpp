// slvnav SDK: the time-stamped values that flow on channels between plugins.
//
// Every payload carries its own timestamp `t` (int64 nanoseconds on the run's clock). Units are SI unless the
// member name says otherwise (`_px` for pixels). Frames follow nav_math.hpp: world ENU (w), body FLU (b),
// camera (c: x right, y down, z optical axis), segment frame (o: X along the segment, Z into the floor).
#pragma once

#include <slvnav/nav_math.hpp>

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace slvnav {

/// Time on the run's clock in nanoseconds. Plugins never use floating-point time as a key.
using Timestamp = std::int64_t;

inline constexpr Timestamp kNanosPerSecond = 1'000'000'000;
inline double to_seconds(Timestamp t) { return static_cast<double>(t) * 1e-9; }
inline Timestamp from_seconds(double s) { return static_cast<Timestamp>(std::llround(s * 1e9)); }
/// The longest time span a declared parameter may give (about 116 days), the upper bound of every time-like
/// ParamSpec (duration_s, windows, latencies, waypoint times): from_seconds() of it is 1e16 ns, so a file clock
/// (Unix time is 1.8e18 ns) plus a few such spans stays far below int64's 9.2e18.
inline constexpr double kMaxSeconds = 1.0e7;

/// One IMU reading at time t, already in the body frame: angular rate (rad/s) and specific force (m/s^2).
struct ImuSample {
  Timestamp t = 0;
  Vec3 gyro = Vec3::Zero();
  Vec3 accel = Vec3::Zero();
};

/// A body pose in the world frame: truth from a simulator or a motion-capture fix. Optional parts are flagged.
struct PoseSample {
  enum Flags : std::uint32_t {
    kHasVelocity = 1u << 0,  ///< v_w is valid
    kHasRates = 1u << 1,     ///< omega_b and f_b are valid (truth angular rate and specific force)
    kHasBias = 1u << 2,      ///< bias_gyro and bias_accel are valid (e.g. a batch-estimated ground truth)
  };
  Timestamp t = 0;
  Mat3 C_bw = Mat3::Identity();    ///< body -> world
  Vec3 p_w = Vec3::Zero();         ///< body origin in world, m
  Vec3 v_w = Vec3::Zero();         ///< body velocity in world, m/s
  Vec3 omega_b = Vec3::Zero();     ///< angular rate of b w.r.t. inertial space, in b, rad/s
  Vec3 f_b = Vec3::Zero();         ///< specific force in b, m/s^2
  Vec3 bias_gyro = Vec3::Zero();   ///< rad/s
  Vec3 bias_accel = Vec3::Zero();  ///< m/s^2
  std::uint32_t flags = 0;
  bool has(Flags f) const { return (flags & f) != 0; }
};

/// Frame-to-frame identity of what a structured-light frame used, from image continuity alone: frames with the
/// same non-zero track show the same floor segment and node (the tracker's image gates,
/// slvnav_slv_geometry/feature_track.hpp); 0 = no identity. Two frames form a relative-motion measurement only when
/// their tracks are equal (docs/math.md §2.5 rule 2). A track says nothing about where the segment lies on the floor.
using TrackId = std::uint32_t;

/// Image-plane features of one structured-light frame (docs/math.md §1-2): pixel coordinates of the laser-cross
/// centre p0, of the laser/segment intersections p1 (on light plane s1) and p2 (on light plane s2), and of the
/// segment origin O_o, with the frame's track. This is all a camera gives: no line index, node index, family or
/// X_o sign (docs/math.md §11); the solver keeps X_o continuous along a track, the models infer the rest.
struct CrossLightObservation {
  Timestamp t = 0;
  Vec2 p0_px = Vec2::Zero();
  Vec2 p1_px = Vec2::Zero();
  Vec2 p2_px = Vec2::Zero();
  Vec2 origin_px = Vec2::Zero();
  TrackId track = 0;
};

/// Identity of a floor-pattern element: for the grid, family 0 = line x_w = line*s (node y_w = node*s), family 1 =
/// line y_w = line*s (node x_w = node*s); the segment list is family 2 (line = list index, node 0).
struct SegmentId {
  std::int32_t family = -1;
  std::int32_t line = 0;
  std::int32_t node = 0;
  bool valid() const { return family >= 0; }
  friend bool operator==(const SegmentId& a, const SegmentId& b) {
    return a.family == b.family && a.line == b.line && a.node == b.node;
  }
  friend bool operator!=(const SegmentId& a, const SegmentId& b) { return !(a == b); }
};

/// EVALUATION ONLY: the truth of a simulated frame (which pattern element it shows, where, with which X_o sign),
/// published by a simulator on its own port so that diagnostics and tests can score an association. A real sensor
/// never knows it; the graph refuses to wire a channel of this kind into any node, model, filter or method
/// (evaluation_only()), so no estimate can rest on it.
struct FeatureTruth {
  Timestamp t = 0;               ///< the observation's timestamp
  SegmentId segment;             ///< the pattern element (family, line, node)
  std::int32_t x_sign = 0;       ///< +1 when P2 -> P1 runs along the element's positive pattern direction
  Vec2 node_w = Vec2::Zero();    ///< O_o on the floor (world x, y), m
  double direction = 0.0;        ///< the element's positive direction in the floor, atan2(dy, dx), rad
  TrackId track = 0;             ///< the track the observation was given
};

/// Every floor-pattern feature one structured-light frame shows, beyond the paper's one segment (ours, an extension of docs/math.md §5.4 b):
/// the image of each pattern node (line intersection) in view, each crossing of a laser line with a pattern line,
/// and the laser-cross centre. Like CrossLightObservation this is what a camera gives: pixels, and for a crossing
/// which of the two laser lines it lies on (the two lines are told apart in the image); no node index, no line
/// index, no family. Producers: cross_light_simulator (port `floor_features`); consumer: floor_features_pose.
struct FloorFeatures {
  struct Crossing {
    Vec2 px = Vec2::Zero();
    std::int32_t laser = 0;      ///< 0 = light plane s1, 1 = s2
  };
  Timestamp t = 0;
  bool has_centre = false;       ///< centre_px is valid (the laser axis meets the floor inside the image)
  Vec2 centre_px = Vec2::Zero();
  std::vector<Vec2> nodes_px;    ///< pattern nodes in view, in no particular order
  std::vector<Crossing> crossings;
};

/// The structured-light pose measurement of one frame (eqs 5-19 with the errata of docs/math.md §2), and, when the
/// previous valid frame has the same track (the same segment and node), the relative motion between the two frames.
struct SlvMeasurement {
  Timestamp t = 0;
  TrackId track = 0;             ///< the observation's track (0 = none)
  Mat3 R_oc = Mat3::Identity();  ///< R_O^C: segment frame -> camera
  Vec3 T_oc = Vec3::Zero();      ///< T_O^C: segment origin in camera coordinates, m
  double height = 0.0;           ///< body height above the floor (CO corrected for extrinsics), m
  bool has_relative = false;     ///< the fields below are valid
  Timestamp t_prev = 0;          ///< timestamp of the earlier frame k-1
  Mat3 R_rel_b = Mat3::Identity();  ///< R^b_{k,k-1} = C_wb(k) C_bw(k-1), docs/math.md §2.8
  Vec3 d_b = Vec3::Zero();          ///< body displacement from k-1 to k in b(k-1), m (corrected eq 19)
  double height_prev = 0.0;         ///< SLV height at k-1, m
  /// The features this frame was solved from (the solver copies its input): pixel-space measurement models
  /// (floor_pattern_pose, relative_pose_clone) use the pixels themselves, whose noise is known, rather than the
  /// pose, whose noise is a strongly nonlinear function of it at large heights (docs/math.md §10.9).
  bool has_observation = false;
  CrossLightObservation observation;
};

/// A generic vector measurement of up to 6 components with its noise covariance, for third-party sensors that
/// come with their own measurement model (e.g. a barometric height). Meaning of z is the model's business.
struct VectorMeasurement {
  static constexpr int kMaxDim = 6;
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDim, 1>;
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDim, kMaxDim>;
  Timestamp t = 0;
  Vector z;
  Matrix R;
};

/// An 8-bit grayscale image, row-major; `stride` bytes per row (>= width).
struct GrayImage {
  Timestamp t = 0;
  int width = 0;
  int height = 0;
  int stride = 0;
  std::vector<std::uint8_t> pixels;
};

/// Anything that travels on a channel. A channel carries one alternative only (its SampleKind).
using Sample = std::variant<ImuSample, PoseSample, CrossLightObservation, SlvMeasurement, VectorMeasurement, GrayImage,
                            FeatureTruth, FloorFeatures>;

/// The alternative index of Sample, used to type channels and ports.
enum class SampleKind : int { kImu = 0, kPose, kCrossLight, kSlv, kVector, kImage, kFeatureTruth, kFloorFeatures };

/// Kinds that only evaluation may read: the engine refuses every other consumer (see FeatureTruth).
inline bool evaluation_only(SampleKind k) { return k == SampleKind::kFeatureTruth; }

inline SampleKind kind_of(const Sample& s) { return static_cast<SampleKind>(s.index()); }
inline Timestamp time_of(const Sample& s) {
  return std::visit([](const auto& v) { return v.t; }, s);
}
inline const char* kind_name(SampleKind k) {
  switch (k) {
    case SampleKind::kImu: return "imu";
    case SampleKind::kPose: return "pose";
    case SampleKind::kCrossLight: return "cross_light";
    case SampleKind::kSlv: return "slv";
    case SampleKind::kVector: return "vector";
    case SampleKind::kImage: return "image";
    case SampleKind::kFeatureTruth: return "feature_truth";
    case SampleKind::kFloorFeatures: return "floor_features";
  }
  return "?";
}

}  // namespace slvnav
