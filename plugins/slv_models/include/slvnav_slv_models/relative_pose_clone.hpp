// slvnav slv_models: the relative SLV measurement with stochastic cloning (docs/math.md §5.4 a), in pixel space, with
// each frame's noise in exactly one update so that successive updates are uncorrelated.
//
// Who calls what: the engine calls linearize() with an SlvMeasurement (which carries the pixels it was solved
// from) and the nominal state at its time, the filter updates (and clones [phi, dP] when asked), then the engine
// calls on_corrected() with the corrected state, which the model keeps as the state of the cloned epoch.
//
// The model knows the floor is the plane z_w = 0 but not where the segment lies on it. Frames are used in disjoint
// pairs (a, b) of consecutive frames of one segment and node:
//  * frame a (no pair open): no rows; the filter clones [phi, dP] (dim 0 with clone_after_update).
//  * frame b (has_relative, t_prev = a, same track): 13 rows against the clone of a. The 16 pixels of both
//    frames are predicted (pixel_measurement.hpp) from a's state (the clone), b's predicted state and the common
//    floor line l = (node x, node y, direction), estimated from a's pixels and state; z16 = predicted - observed,
//    z16 ~ [H_a dx_a; H_b dx_b] + [J_a; J_b] dl + noise. The rows z = N^T z16, N the orthonormal left null space
//    of [J_a; J_b] (16 x 3), do not depend on the line to first order (the null-space projection of the
//    multi-state constraint Kalman filter, Mourikis and Roumeliotis, ICRA 2007), and R = sigma^2 I_13 exactly.
//    They observe both frames' tilt and height against the floor, and the yaw and horizontal motion from a to b.
//  * a frame that does not pair with the open frame a (another segment or node, a gap): a's 8 pixels with its own
//    line projected out (5 rows, H on the clone only: a's tilt and height), and the frame opens the next pair
//    (re-clone after the update).
// Correlation: relative measurements chained frame to frame share a frame's noise (the MA(1) correlation of
// docs/math.md §2.9); disjoint pairs never do, so the filter's assumption of white measurement noise holds as it is.
#pragma once

#include <slvnav_slv_models/pixel_measurement.hpp>

#include <slvnav_slv_geometry/sensor.hpp>

#include <slvnav/plugin.hpp>

namespace slvnav::slv_models {

inline constexpr PortDecl kRelativePoseCloneInputs[] = {{"slv", SampleKind::kSlv}};

inline constexpr ParamSpec kRelativePoseCloneOwnParams[] = {
    {"pixel_noise", ParamType::kReal, "px", "0.5", 0.0, 1e6, 0, nullptr,
     "half-width a of the uniform pixel noise: R = (a^2/3) I on the pixel rows", kMinExclusive},
};
inline constexpr auto kRelativePoseCloneParams =
    cross_light::concat_params(cross_light::kSensorParams, kRelativePoseCloneOwnParams);

inline constexpr int kPairRows = 2 * kFramePixels - kLineDim;  ///< 13
inline constexpr int kSingleRows = kFramePixels - kLineDim;    ///< 5

class RelativePoseCloneModel final : public MeasurementModel {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  /// Forms a clone request (dim 0), the 13 pair rows or the 5 rows of an unpaired frame; else kWrongSample,
  /// kNoPixels (the measurement does not carry its observation) or kPredictionFailed (the line cannot be located
  /// from frame a's pixels, or a frame's features cannot be predicted from its state).
  Outcome linearize(const Sample& sample, const NavState& predicted, Linearization& out) override;
  void on_corrected(const Sample& sample, const NavState& corrected, const UpdateResult& result) override;
  void stop() override;

  /// floor_pattern_pose, while it acquires: the floor line the next frame shows has this direction psi (rad; the
  /// grid's, decided), only its node is unknown. Pairs opened by that frame then project out the node alone (14
  /// rows, 6 for an unpaired frame) and keep the absolute heading and tilt. known = false: the line is unknown.
  void set_known_direction(bool known, double psi);

  /// What the last linearize() formed.
  enum class Kind { kNone, kCloneOnly, kPair, kSingle };
  Kind last_kind() const { return last_kind_; }

 private:
  struct Anchor {
    bool valid = false;
    Timestamp t = 0;
    TrackId track = 0;
    bool known_direction = false;  ///< set_known_direction() at this frame
    double psi = 0.0;
    FrameVector pixels = FrameVector::Zero();
    NavState state;  ///< the corrected state of the cloned epoch
  };
  /// The rows of the open frame a alone (kSingleRows), H on the clone; false if a's features cannot be predicted.
  bool single_rows(Linearization& out) const;
  /// The floor line of the pair opened by `a`: from a's pixels and state, with the known direction if any.
  bool line_of(const Anchor& a, FloorLine& line) const;

  cross_light::SensorConfig sensor_;
  PixelMeasurement pixels_;
  Anchor anchor_;
  Anchor pending_;
  bool known_direction_ = false;
  double known_psi_ = 0.0;
  Kind last_kind_ = Kind::kNone;
  std::int64_t pairs_ = 0, clone_only_ = 0, single_ = 0;
  Reporter* reporter_ = nullptr;
};

}  // namespace slvnav::slv_models
