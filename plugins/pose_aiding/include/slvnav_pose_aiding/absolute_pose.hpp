// slvnav pose_aiding: `absolute_pose`, a measurement model that fuses an absolute pose fix (motion capture, or any
// source of the body's attitude and position in the world frame) into the 18-state error-state filter.
//
// Who calls what: the engine calls configure() once, then for every aiding epoch linearize() with a PoseSample of
// the aiding channel and the nominal state propagated exactly to the epoch (the sample's time minus the aiding
// entry's latency_s), hands the Linearization to the method's filter, and calls on_corrected() (nothing to do here:
// the model keeps no state between epochs).
//
// Measurement (frames and the error state as in slvnav/nav_state.hpp: world ENU, phi a world-frame angle with
// C_bw_est = Exp(phi) C_bw_true, dP = p_est - p_true). Rows, predicted minus measured:
//   attitude (rad, world axes):  z_att = Log(C_bw_pred C_bw_meas^T)
//   position (m, world axes):    z_pos = p_pred - p_meas
// With C_bw_meas = Exp(n) C_bw_true (the convention of pose_degrader's noise) z_att = Log(Exp(phi) Exp(-n)), so
//   H_att = d z_att / d phi = J_l^-1(z_att)  at kAtt  (the inverse left Jacobian of SO(3), identity plus
//                                                      O(|z_att|): 1 + 1e-6 off identity at 0.1 deg)
//   H_pos = I                                 at kPos
// and nothing else: the fix says nothing directly about velocity or biases (the filter's correlations do).
// R = diag(attitude_sigma^2 [rad^2], position_sigma^2 [m^2]), world axes, from the configured sigmas: give the
// sigmas of the source's real noise (for pose_degrader, the same values as its attitude_noise_deg and
// position_noise_mm; share them with a YAML anchor).
// The pose is that of the body origin: a fix of another point of the vehicle needs a lever arm this model does not
// apply (mocap_csv puts the body origin at the tracked sensor's origin).
#pragma once

#include <slvnav/plugin.hpp>

namespace slvnav::pose_aiding {

inline constexpr PortDecl kAbsolutePoseInputs[] = {{"pose", SampleKind::kPose}};

inline constexpr const char* kRowsChoices = "pose|attitude|position";  ///< words of `rows`
inline constexpr ParamSpec kAbsolutePoseParams[] = {
    {"attitude_sigma", ParamType::kRealVector, "deg", nullptr, 0, 180, 3, nullptr,
     "1-sigma of the fix's attitude error about world E, N, U (rotation vector): R's attitude block"},
    {"position_sigma", ParamType::kRealVector, "mm", nullptr, 0, 1e9, 3, nullptr,
     "1-sigma of the fix's position error along world E, N, U: R's position block"},
    {"rows", ParamType::kChoice, "", "pose", 0, 0, 0, kRowsChoices,
     "which rows to fuse: pose = attitude (3) then position (3); attitude or position alone (3)"},
};

/// SO(3) inverse left Jacobian: Log(Exp(d) Exp(theta)) = theta + J_l^-1(theta) d + O(|d|^2), for |theta| <= pi.
Mat3 so3_left_jacobian_inverse(const Vec3& theta);

class AbsolutePoseModel final : public MeasurementModel {
 public:
  /// Rejects a zero sigma on a fused row (R must be positive definite), naming the key.
  Status configure(const Params& params) override;
  /// Always forms the measurement from a PoseSample (3 or 6 rows, see above); kWrongSample for any other sample.
  /// Gating is the filter's (its gate_probability).
  Outcome linearize(const Sample& sample, const NavState& predicted, Linearization& out) override;

 private:
  Vec3 attitude_sigma_ = Vec3::Zero();  ///< rad
  Vec3 position_sigma_ = Vec3::Zero();  ///< m
  bool use_attitude_ = true;
  bool use_position_ = true;
};

}  // namespace slvnav::pose_aiding
