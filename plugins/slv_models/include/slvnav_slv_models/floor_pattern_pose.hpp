// slvnav slv_models: absolute localisation on the known floor pattern (math.md §5.4 b).
//
// Who calls what: the engine calls linearize() with an SlvMeasurement (the solver's segment-frame pose R_O^C,
// T_O^C of one frame) and the nominal state propagated to its time; the filter updates with the Linearization;
// the engine calls on_corrected() with the filter's result, which the model only counts.
//
// Association (the 90 deg and one-cell ambiguities, resolved by the INS prediction, not by the SegmentId):
//   the segment frame's world attitude C_ow is one of the pattern's line directions (grid: +-x_w, +-y_w; with
//   use_family only the two of the id's family; segments: each segment's direction, either sign). The candidate
//   whose camera attitude C_cw = C_ow R_O^C^T is nearest the predicted C_bw C_cb is taken; the node is the
//   pattern node nearest the predicted node position p_cam + Rz(dpsi) C_cw_pred T_O^C (the INS tilt with the SLV
//   heading: the SLV tilt error times the range would move it by a cell at 10 m, an INS heading error of 20 deg
//   too) (grid: rounded to the spacing; segments:
//   scored by position distance + 1 m/rad x angle). trust_id: the id's family/line/node and the solver's X_o sign.
// Measurement (8 pixel rows, z = predicted - measured): the frame's four feature pixels predicted from the INS
//   state and the associated floor line and node (pixel_measurement.hpp), minus the observed pixels;
//   H = d pixels / d [phi, dP] at the prediction, R = sigma_px^2 I_8 (sigma_px^2 = a^2/3). The pose the solver
//   made of the same pixels serves only the association: its noise is a strongly nonlinear function of the pixels
//   at 10 m (math.md §10.9), which no first-order R describes. association_hold (grid): from the start, the rows
//   with the horizontal position projected out to first order (6 rows: attitude and height) until the frames'
//   wrapped node offsets average to the INS error modulo the cell within 0.05 cell; the committing frame is
//   associated with the node that averaged error points to, and from then on nearest-node. A wrong association (a
//   one-cell jump) shows as an innovation of tens of pixels and is rejected by the filter's gate; on_corrected()
//   counts it.
#pragma once

#include <slvnav_slv_models/pixel_measurement.hpp>
#include <slvnav_slv_models/pixel_noise.hpp>

#include <slvnav_cross_light/sensor.hpp>

#include <slvnav/plugin.hpp>

namespace slvnav::slv_models {

inline constexpr PortDecl kFloorPatternPoseInputs[] = {{"slv", SampleKind::kSlv}};

inline constexpr ParamSpec kFloorPatternPoseOwnParams[] = {
    {"pixel_noise", ParamType::kReal, "px", "0.5", 0, kNoMax, 0, nullptr,
     "half-width a of the uniform pixel noise: R = (a^2/3) I on the 8 pixel rows"},
    {"association_hold", ParamType::kBool, "", "true", 0, 0, 0, nullptr,
     "grid: from the start, hold the horizontal rows until the cell offset is averaged over frames (see README)"},
    {"use_family", ParamType::kBool, "", "true", 0, 0, 0, nullptr,
     "grid: restrict the line direction to the SegmentId's family (the 180 deg sign still from the INS)"},
    {"trust_id", ParamType::kBool, "", "false", 0, 0, 0, nullptr,
     "take line, node and X_o sign from the SegmentId instead of the INS prediction"},
};
inline constexpr auto kFloorPatternPoseParams =
    cross_light::concat_params(cross_light::kSensorParams, cross_light::kFloorPatternParams, kFloorPatternPoseOwnParams);

/// The pattern element a frame was associated with.
struct Association {
  Mat3 C_ow = Mat3::Identity();  ///< segment frame -> world
  Vec3 node_w = Vec3::Zero();    ///< O_o in world, m
};

class FloorPatternPoseModel final : public MeasurementModel {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  /// False with reason "wrong_sample", "no_pixels" (the measurement does not carry its observation), "no_segment"
  /// (invalid id), "no_association" (segments: none, or trust_id with an id outside the pattern) or
  /// "prediction_failed" (the associated line cannot be seen from the predicted state, or the frame could not be
  /// re-solved for the hold's node offset).
  bool linearize(const Sample& sample, const NavState& predicted, Linearization& out, const char** reason) override;
  /// Counts association_gated (the filter's gate rejected the frame), association_differs_from_id (the chosen
  /// node/direction differs from the SegmentId, e.g. the simulator's truth) and its accepted/rejected split.
  void on_corrected(const Sample& sample, const NavState& corrected, const UpdateResult& result) override;
  void stop() override;

  /// The association of a frame against a predicted body state (public for tests).
  bool associate(const SlvMeasurement& m, const NavState& predicted, Association& out) const;
  /// The association the SegmentId names (grid / segment index, X_o = the pattern's positive direction).
  bool association_of_id(const SegmentId& id, Association& out) const;
  /// The floor line (through its node) of an association, as the pixel model takes it.
  static FloorLine line_of(const Association& a);

  /// The continuous node position a frame predicts from the INS tilt and the SLV heading (grid association).
  Vec3 predicted_node(const Mat3& R_oc, const Vec3& T_oc, const Mat3& C_ow, const NavState& predicted) const;
  /// The frame's SLV heading minus the predicted heading, rad in (-pi, pi].
  double slv_heading_offset(const Mat3& R_oc, const Mat3& C_ow, const NavState& predicted) const;

  struct Counters {
    std::int64_t gated = 0, differs_from_id = 0, differs_rejected = 0, differs_accepted = 0;
    std::int64_t held = 0;  ///< frames whose horizontal rows were held back (association_hold)
  };
  const Counters& counters() const { return counters_; }

 private:
  cross_light::SensorConfig sensor_;
  cross_light::FloorPattern pattern_;
  PixelMeasurement pixels_;
  PixelNoise noise_;  ///< the node offset's scatter for the association hold (through the solver)
  bool use_family_ = true;
  bool trust_id_ = false;
  bool hold_ = true;
  /// Sequential estimate of the INS horizontal error modulo the cell (association_hold): information-weighted
  /// sums of the frames' wrapped node offsets, in cells, per axis.
  struct Hold {
    bool committed = false;
    Eigen::Vector2d info = Eigen::Vector2d::Zero(), weighted = Eigen::Vector2d::Zero();
  } hold_state_;
  bool last_differs_ = false;
  bool last_formed_ = false;
  Counters counters_;
  Reporter* reporter_ = nullptr;
};

}  // namespace slvnav::slv_models
