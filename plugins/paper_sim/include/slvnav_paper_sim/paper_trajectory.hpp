// `paper_trajectory`: the truth trajectory of the paper's simulated flight (Section 4.1; shape per docs/math.md §3 and
// §10 item 3), as a MeasurementSource with no inputs and one output port "truth" (PoseSample with kHasVelocity and
// kHasRates).
//
// The engine calls configure() once, start() once, then generate() once, which emits every sample with
// t in [0, min(RunContext::t_end, last waypoint time)] at `rate_hz`. Tests may call FlightTruth::at() directly.
//
// Frames: world w = Earth-fixed local ENU whose origin is on the floor below the first waypoint (so p_w.z is the
// height above the floor); body b = FLU; C_bw = Rz(yaw) Ry(pitch) Rx(roll). Roll and pitch are those of a
// multirotor: the body z axis (thrust) is along a_w - g_w. Emitted per sample:
//   C_bw, p_w, v_w;
//   omega_b = omega_ib^b = omega_wb^b + C_wb omega_ie^w           (rad/s; omega_ie^w = 0 with earth_rate off)
//   f_b     = C_wb (dv_w/dt + 2 omega_ie^w x v_w - g_w(p_w.z))     (m/s^2)
// which is exactly the inverse of the Earth-fixed ENU mechanization of docs/math.md §4:
//   dC_bw/dt = C_bw [omega_b x] - [omega_ie^w x] C_bw,   dv_w/dt = C_bw f_b - 2 omega_ie^w x v_w + g_w,   dp_w/dt = v_w.
// All derivatives are analytic (the curve is polynomial; gravity's height gradient is exact for the linear
// free-air model of earth_model.hpp).
#pragma once

#include <slvnav/plugin.hpp>
#include <slvnav_paper_sim/waypoint_curve.hpp>

#include <utility>

namespace slvnav::paper_sim {

/// The default `waypoints` value: the paper's 300 s flight (README has it as a table). [t_s, east_m, north_m,
/// height_m, yaw_deg] groups: hover 10 s at 10 m, descend to 2 m by 50 s, hover to 60 s, three anticlockwise laps
/// of a 12 m x 6 m rectangle at 1 m/s between 2.0 and 3.8 m with 90 deg yaw turns on the spot at the corners
/// (yaw 0/90/180/270 along the legs), climb to 8 m by 280 s, hover to 300 s.
inline constexpr const char* kPaperFlightWaypoints =
    "[0, 0, 0, 10, 0, 10, 0, 0, 10, 0, 50, 0, 0, 2, 0, 60, 0, 0, 2, 0, "
    "62, 1, 0, 2.1, 0, 72, 11, 0, 3.1, 0, 74, 12, 0, 3.2, 0, 78, 12, 0, 3.2, 90, "
    "80, 12, 1, 3.3, 90, 84, 12, 5, 3.7, 90, 86, 12, 6, 3.8, 90, 90, 12, 6, 3.8, 180, "
    "92, 11, 6, 3.7, 180, 102, 1, 6, 2.7, 180, 104, 0, 6, 2.6, 180, 108, 0, 6, 2.6, 270, "
    "110, 0, 5, 2.5, 270, 114, 0, 1, 2.1, 270, 116, 0, 0, 2, 270, 120, 0, 0, 2, 360, "
    "122, 1, 0, 2.1, 360, 132, 11, 0, 3.1, 360, 134, 12, 0, 3.2, 360, 138, 12, 0, 3.2, 450, "
    "140, 12, 1, 3.3, 450, 144, 12, 5, 3.7, 450, 146, 12, 6, 3.8, 450, 150, 12, 6, 3.8, 540, "
    "152, 11, 6, 3.7, 540, 162, 1, 6, 2.7, 540, 164, 0, 6, 2.6, 540, 168, 0, 6, 2.6, 630, "
    "170, 0, 5, 2.5, 630, 174, 0, 1, 2.1, 630, 176, 0, 0, 2, 630, 180, 0, 0, 2, 720, "
    "182, 1, 0, 2.1, 720, 192, 11, 0, 3.1, 720, 194, 12, 0, 3.2, 720, 198, 12, 0, 3.2, 810, "
    "200, 12, 1, 3.3, 810, 204, 12, 5, 3.7, 810, 206, 12, 6, 3.8, 810, 210, 12, 6, 3.8, 900, "
    "212, 11, 6, 3.7, 900, 222, 1, 6, 2.7, 900, 224, 0, 6, 2.6, 900, 228, 0, 6, 2.6, 990, "
    "230, 0, 5, 2.5, 990, 234, 0, 1, 2.1, 990, 236, 0, 0, 2, 990, 240, 0, 0, 2, 1080, "
    "280, 0, 0, 8, 1080, 300, 0, 0, 8, 1080]";

/// Earth model settings shared with the INS (docs/math.md §4: simulator and mechanization must agree).
struct EarthSettings {
  double latitude = 20.0 * kDegToRad;  ///< rad
  double reference_height = 10.0;      ///< ellipsoid height of the world origin (the floor point), m
  bool earth_rate = true;              ///< include omega_ie
  bool constant_gravity = false;       ///< true: g_w = (0, 0, -gravity_constant) everywhere
  double gravity_constant = 9.80665;   ///< m/s^2

  Vec3 omega_ie_w() const;
  /// g_w at height `height` (m above the floor) and its derivative with respect to that height.
  Vec3 gravity_w(double height) const;
  Vec3 gravity_w_per_height() const;
};

/// The full truth at any instant: a WaypointCurve turned into a multirotor's pose, rates and specific force.
class FlightTruth {
 public:
  FlightTruth() = default;
  FlightTruth(WaypointCurve curve, EarthSettings earth) : curve_(std::move(curve)), earth_(earth) {}

  /// Truth at t (s). The returned sample has t = from_seconds(t) and flags kHasVelocity | kHasRates.
  PoseSample at(double t) const;
  /// Body rate w.r.t. the Earth-fixed world, in b (rad/s), at t: what the mechanization's attitude follows once
  /// earth rate is removed. Exposed for the tests.
  Vec3 omega_wb_b(double t) const;

  /// Checks that the thrust a_w - g_w points upward (z > 0) over the whole flight, sampling every segment;
  /// a path that needs more than free fall downward cannot be flown by a multirotor.
  Status check_flyable(const char* key) const;

  const WaypointCurve& curve() const { return curve_; }
  const EarthSettings& earth() const { return earth_; }

 private:
  struct Kinematics {
    FlightPoint fp;
    Mat3 C_bw;
    Vec3 omega_wb_b;
    Vec3 g_w;
  };
  Kinematics kinematics(double t) const;

  WaypointCurve curve_;
  EarthSettings earth_;
};

/// The `paper_trajectory` source. Parameters: kParams below (README lists them with their meaning).
class PaperTrajectory final : public MeasurementSource {
 public:
  static constexpr const char* kGravityChoices = "normal|constant";  ///< words of `gravity`
  static constexpr ParamSpec kParams[] = {
      {"rate", ParamType::kReal, "hz", "50", 1e-3, 1e4, 0, nullptr, "truth sample rate"},
      {"latitude", ParamType::kReal, "deg", "20", -89.0, 89.0, 0, nullptr,
       "geodetic latitude of the world origin (earth rate, normal gravity)"},
      {"longitude", ParamType::kReal, "deg", "110", -180.0, 360.0, 0, nullptr,
       "longitude of the world origin; informative only (an Earth-fixed ENU model does not depend on it)"},
      {"reference_height", ParamType::kReal, "m", "10", -1000.0, 10000.0, 0, nullptr,
       "ellipsoid height of the world origin on the floor; gravity is evaluated at reference_height + p_w.z"},
      {"earth_rate", ParamType::kBool, "", "true", 0, 0, 0, nullptr,
       "include Earth rotation in omega_b and the Coriolis term in f_b (the INS must match)"},
      {"gravity", ParamType::kChoice, "", "normal", 0, 0, 0, kGravityChoices,
       "normal: WGS-84 normal gravity with free-air correction; constant: gravity_constant"},
      {"gravity_constant", ParamType::kReal, "m_s2", "9.80665", 0.0, 100.0, 0, nullptr,
       "gravity magnitude used when gravity = constant", kMinExclusive},
      {"waypoints", ParamType::kRealVector, "", kPaperFlightWaypoints, kNoMin, kNoMax, 0, nullptr,
       "flat groups of 5 [t_s, east_m, north_m, height_m, yaw_deg]; first t = 0, t increasing, height > 0"},
  };
  static constexpr PortDecl kOutputs[] = {{"truth", SampleKind::kPose}};

  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  Status generate(Emitter& out) override;

  const FlightTruth& truth() const { return truth_; }

 private:
  FlightTruth truth_;
  double rate_hz_ = 50.0;
  Timestamp t_end_ = 0;
  Reporter* reporter_ = nullptr;
};

}  // namespace slvnav::paper_sim
