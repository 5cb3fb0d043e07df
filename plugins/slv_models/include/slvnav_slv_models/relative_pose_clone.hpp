// slvnav slv_models: the relative SLV motion with stochastic cloning (math.md §5.4 a), with the frame noise handled
// so that consecutive measurements are uncorrelated.
//
// Who calls what: the engine calls linearize() with an SlvMeasurement and the nominal state at its time, the
// filter updates (and clones [phi, dP] when asked), then the engine calls on_corrected() with the corrected state,
// which the model keeps for the pair's first frame.
//
// Frames are used in disjoint pairs (a, b) of consecutive solver frames of one segment and node, so each frame's
// pixel noise enters at most the two updates of its own pair (the MA(1) correlation of chained relative
// measurements, math.md §2.9, never arises):
//  * frame a (no pair open): 3 absolute rows, world frame, with clone_after_update:
//      tilt: (C_bw_pred g_b)_xy, g_b = C_cb Z_o the measured floor normal (down) in body ~ (-phi_y, phi_x);
//      height: p_pred_z - h_SLV ~ dP_z.
//  * frame b (has_relative, t_prev = a, same SegmentId): 6 rows against the clone of a:
//      z_r = 1/2 Log(R^SLV (R^INS)^T), R^INS = C_bw(b)^T C_bw(a)       ~ 1/2 C_wb(b) (phi_b - phi_a)   [body b]
//      z_t = [C_wb(a) (p(b) - p(a)) - d_b]_xy                          ~ [C_wb(a)(dP_b - dP_a) + C_wb(a)[dp x] phi_a]_xy
//      z_h = p_z(b) - h_SLV(b)                                          ~ dP_b,z (the absolute CO, math.md §5.4)
//    (dp = p(b) - p(a), estimates). The noise of a enters both updates; with `decorrelate` the pair rows are
//    replaced by z - G z_a, G = Cov(w_b, w_a) R_a^-1 (z_a = frame a's rows re-evaluated at a's corrected state,
//    a measurement of the clone), which is uncorrelated with frame a's update: H_clone -= G H_a, R -= G Cov^T.
// R: first-order pixel noise through the solver (pixel_noise.hpp), conditioned by condition_covariance (correlation
// eigenvalues floored at r_floor, then the diagonal times 1 + r_inflation; math.md §10.9).
#pragma once

#include <slvnav_slv_models/pixel_noise.hpp>

#include <slvnav_cross_light/sensor.hpp>

#include <slvnav/plugin.hpp>

namespace slvnav::slv_models {

inline constexpr PortDecl kRelativePoseCloneInputs[] = {{"slv", SampleKind::kSlv}};

inline constexpr ParamSpec kRelativePoseCloneOwnParams[] = {
    {"pixel_noise", ParamType::kReal, "px", "0.5", 0, kNoMax, 0, nullptr,
     "half-width a of the uniform pixel noise the R is derived from (variance a^2/3 per coordinate)"},
    {"r_inflation", ParamType::kReal, "", "0", 0, 100, 0, nullptr,
     "R_ii *= 1 + r_inflation after the r_floor conditioning (math.md 10.9)"},
    {"r_floor", ParamType::kReal, "", "0.03", 0, 1, 0, nullptr,
     "eigenvalue floor of the first-order R's correlation matrix (applied before r_inflation; 0: none)"},
    {"decorrelate", ParamType::kBool, "", "true", 0, 0, 0, nullptr,
     "remove from the pair rows the part of frame a's noise already used in frame a's update"},
};
inline constexpr auto kRelativePoseCloneParams =
    cross_light::concat_params(cross_light::kSensorParams, kRelativePoseCloneOwnParams);

using Vec6 = Eigen::Matrix<double, 6, 1>;

class RelativePoseCloneModel final : public MeasurementModel {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  /// Always forms a measurement for a solved frame (3 absolute rows + clone, or the 6 pair rows); false only with
  /// "wrong_sample" or "noise_model_failed".
  bool linearize(const Sample& sample, const NavState& predicted, Linearization& out, const char** reason) override;
  void on_corrected(const Sample& sample, const NavState& corrected, const UpdateResult& result) override;
  void stop() override;

  /// Frame a's absolute rows (tilt E, tilt N, height) for a segment pose and a state.
  Vec3 absolute_rows(const Mat3& R_oc, double height, const NavState& x) const;
  /// The pair rows for the poses of a and b, a's (corrected) state and b's predicted state.
  Vec6 pair_rows(const cross_light::SegmentPose& pose_a, const cross_light::SegmentPose& pose_b,
                 const NavState& x_a, const NavState& x_b) const;
  /// True when the last linearize() formed the pair rows (used the clone).
  bool last_was_pair() const { return last_kind_ == Kind::kPair; }

 private:
  enum class Kind { kNone, kAnchor, kPair };
  struct Anchor {
    bool valid = false;
    Timestamp t = 0;
    SegmentId segment;
    cross_light::SegmentPose pose;
    FramePixels pixels;
    NavState corrected;
  };

  cross_light::SensorConfig sensor_;
  PixelNoise noise_;
  double r_inflation_ = 0.0;
  double r_floor_ = 0.03;
  bool decorrelate_ = true;
  Anchor anchor_;
  Anchor pending_;
  Kind last_kind_ = Kind::kNone;
  std::int64_t pairs_ = 0, anchors_ = 0;
  Reporter* reporter_ = nullptr;
};

}  // namespace slvnav::slv_models
