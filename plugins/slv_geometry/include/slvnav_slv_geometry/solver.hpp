// The cross-light solver (paper eqs 1-19 with the errata of docs/math.md §2): pixels of one frame -> pose of the camera
// in the segment frame (R_O^C, T_O^C, CO), body height, and the relative motion since the previous valid frame of
// the same segment and node, in the body frame (§2.7-2.8).
//
// Called by the cross_light_solver node once per observation; also by tests and benchmarks directly. Fixed-size
// Eigen only, no allocation. Inputs in pixels, outputs in metres and camera / body axes.
#pragma once

#include <slvnav_slv_geometry/sensor.hpp>

namespace slvnav::cross_light {

/// The absolute part of one frame.
struct SegmentPose {
  Vec3 P0_c = Vec3::Zero(), P1_c = Vec3::Zero(), P2_c = Vec3::Zero();  ///< back-projected laser points (eqs 2-4, §1)
  Mat3 R_oc = Mat3::Identity();  ///< R_O^C = [X_o Y_o Z_o] in camera axes (§2.3 direct construction)
  Vec3 T_oc = Vec3::Zero();      ///< T_O^C, the node O_o in camera coordinates (eq 17)
  double CO = 0.0;               ///< camera height above the floor (eq 14)
  double lambda = 0.0;           ///< eq 16
  double height = 0.0;           ///< body height above the floor, h_b = CO + Z_o . (C_bc l^b) (§2.8)
};

/// Why a frame is dropped by the solver (counted by the node under solve_reason_name()).
enum class SolveReason : int {
  kOk = 0,
  kNonFinite,       ///< a pixel is NaN or infinite
  kOutsideImage,    ///< §2.6: a feature is within gate_margin of the image border or outside
  kSmallBaseline,   ///< §2.6: |p1 - p2| < gate_min_b
  kSmallHeight,     ///< §2.6: p0 closer than gate_min_h to the segment line
  kLineAngle,       ///< §2.6: segment too close to parallel to a laser line in the image
  kBackProjection,  ///< a ray (nearly) parallel to its light plane, to the laser axis or to the floor
  kTilt,            ///< §2.6: Z_o . z_c <= cos(gate_max_tilt)
  kCount
};
const char* solve_reason_name(SolveReason r);

/// Eqs 2-4: the point of pixel p on light plane `plane`; false if |n . r| is too small (no finite point).
bool back_project(const SensorConfig& sensor, const LightPlane& plane, const Vec2& p, Vec3& P);

/// §1: the point on the laser axis closest to the ray of pixel p0; false if the ray is parallel to the axis.
bool back_project_axis(const SensorConfig& sensor, const Vec2& p0, Vec3& P);

/// Eqs 1-17 for one observation. `x_sign` fixes X_o (§2.5 rule 1): +1 keeps X_o from P2 to P1, -1 reverses it
/// (so that X_o follows the segment's positive pattern direction); 0 keeps P2 -> P1. Applies the §2.6 gates.
SolveReason solve_frame(const SensorConfig& sensor, const Vec2& p0, const Vec2& p1, const Vec2& p2,
                        const Vec2& node, int x_sign, SegmentPose& out);

/// Eq 18, corrected eq 19 and §2.8: motion from frame k-1 to frame k of the same segment frame.
struct RelativeMotion {
  Mat3 R_rel_c = Mat3::Identity();  ///< R^c_{k,k-1} = R_{O,k}^C (R_{O,k-1}^C)^T = C_{c(k-1) -> c(k)}
  Vec3 d_c = Vec3::Zero();          ///< camera displacement in c(k-1): T_{k-1} - R^T T_k
  Mat3 R_rel_b = Mat3::Identity();  ///< C_cb R^c C_bc = C_wb(k) C_bw(k-1)
  Vec3 d_b = Vec3::Zero();          ///< body displacement in b(k-1): C_cb d^c - (R^b^T - I) l^b
};
RelativeMotion relative_motion(const SensorConfig& sensor, const SegmentPose& prev, const SegmentPose& cur);

/// The per-stream state of the solver node: the previous valid frame, to form relative motion with (§2.5 rule 2).
class CrossLightSolver {
 public:
  explicit CrossLightSolver(const SensorConfig& sensor) : sensor_(sensor) {}

  /// Solves one observation. On kOk fills `out` (absolute part always; has_relative when the previous valid
  /// frame had the same non-zero track) and makes this frame the new k-1. A dropped frame leaves the state alone.
  /// X_o is chosen to agree with the previous frame's X_o in camera axes (a camera knows no pattern direction).
  SolveReason process(const CrossLightObservation& obs, SlvMeasurement& out);

  /// Relative motion only when the previous valid frame is at most `gap` ns older (0 = no limit).
  void set_max_gap(Timestamp gap) { max_gap_ = gap; }
  void reset() { has_prev_ = false; }
  const SensorConfig& sensor() const { return sensor_; }

 private:
  SensorConfig sensor_;
  Timestamp max_gap_ = 0;
  bool has_prev_ = false;
  TrackId prev_track_ = 0;
  Timestamp prev_t_ = 0;
  SegmentPose prev_;
};

}  // namespace slvnav::cross_light
