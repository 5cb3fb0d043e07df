// slvnav slv_models: the paper's relative-motion measurement model (eqs 31-41 with docs/math.md §5.1-5.3 errata).
//
// Who calls what: the engine calls linearize() with an SlvMeasurement and the nominal state propagated exactly to
// the measurement's time, hands the Linearization to the filter, feeds the correction back, then calls
// on_corrected() with the corrected state at the same epoch. The model remembers that corrected state (C_bw, p_w)
// as its epoch k-1.
//
// Measurement (6 channels, order rot x, rot y, rot z, trans x, trans y, trans z):
//   R^INS = C_bw_INS(k)^T C_bw(k-1)                 z_r = 1/2 Log(R^SLV (R^INS)^T)   [rad, half-angle, body k]
//   T^INS = C_wb(k-1) (p_INS(k) - p'(k-1))            z_t = T^INS - d_b                  [m, body k-1]
// with p'(k-1) = corrected p(k-1) whose vertical component is the SLV height at k-1 (height_prev, §5.3), and
//   H = [ 1/2 C_wb(k)  0  0        0 0 0 ]   (frame_fix = true, docs/math.md §5.2; false: 1/2 I as printed in eq 40)
//       [ 0            0  C_wb(k-1) 0 0 0 ]
// R = diag((1/2 rotation_sigma)^2 [rad^2], translation_sigma^2 [m^2]) (docs/math.md §5.2 scaling, §7).
//
// Caveat (docs/math.md §5.4): the relative data observe phi_k - phi_{k-1} and dP_k - dP_{k-1}; this model treats them as
// absolute (the paper's simplification) and is kept for reproducing the paper.
#pragma once

#include <slvnav/plugin.hpp>

namespace slvnav::slv_models {

inline constexpr PortDecl kRelativePosePaperInputs[] = {{"slv", SampleKind::kSlv}};

inline constexpr ParamSpec kRelativePosePaperParams[] = {
    {"rotation_sigma", ParamType::kRealVector, "deg", "[0.3, 1.5, 1.5]", 0.0, 180.0, 3, nullptr,
     "1-sigma of the relative rotation about body x, y, z (paper R: roll, pitch, head); halved for z_r",
     kMinExclusive},
    {"translation_sigma", ParamType::kRealVector, "mm", "[3, 3, 7]", 0.0, kNoMax, 3, nullptr,
     "1-sigma of the relative translation d_b along body(k-1) x, y, z (paper R: 3, 3, 7 mm)", kMinExclusive},
    {"frame_fix", ParamType::kBool, "", "true", 0, 0, 0, nullptr,
     "true: attitude block of H = 1/2 C_wb(k) (docs/math.md §5.2); false: the paper's 1/2 I as printed (wrong)"},
};

class RelativePosePaperModel final : public MeasurementModel {
 public:
  /// rotation_sigma (rad) and translation_sigma (m) must be > 0.
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  /// Returns kWrongSample, kNoRelative, kNoPreviousEpoch (no remembered epoch, or the solver's t_prev is not the
  /// epoch remembered) or kTrackChanged (t_prev matches but the image track differs) when it forms nothing. Then
  /// the predicted state is remembered as this epoch, so a model also works if the engine skips on_corrected()
  /// after a failed linearize(); on_corrected() overwrites it with the corrected state.
  Outcome linearize(const Sample& sample, const NavState& predicted, Linearization& out) override;
  void on_corrected(const Sample& sample, const NavState& corrected, const UpdateResult& result) override;

  /// Nominal R (6 x 6, SI, half-angle rotation entries).
  const Linearization::Matrix& nominal_R() const { return R_; }

 private:
  void remember(const SlvMeasurement& m, const NavState& x);

  Linearization::Matrix R_ = Linearization::Matrix::Zero();
  bool frame_fix_ = true;
  bool has_prev_ = false;
  Timestamp t_prev_ = 0;
  TrackId track_prev_ = 0;
  Mat3 C_bw_prev_ = Mat3::Identity();
  Vec3 p_w_prev_ = Vec3::Zero();
};

}  // namespace slvnav::slv_models
