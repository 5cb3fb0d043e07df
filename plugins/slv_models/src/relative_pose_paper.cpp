// The paper's relative-pose measurement model; see relative_pose_paper.hpp.
#include <slvnav_slv_models/relative_pose_paper.hpp>

#include <string>
#include <vector>

namespace slvnav::slv_models {

Status RelativePosePaperModel::configure(const Params& params) {
  const std::vector<double>& rot = params.reals("rotation_sigma");
  const std::vector<double>& trans = params.reals("translation_sigma");
  R_.setZero();
  for (int i = 0; i < 3; ++i) {
    // docs/math.md §5.2: z_r is half the rotation-vector error, so its variance is a quarter of the angle variance.
    const double half = 0.5 * rot[i];
    R_(i, i) = half * half;
    R_(3 + i, 3 + i) = trans[i] * trans[i];
  }
  frame_fix_ = params.boolean("frame_fix");
  has_prev_ = false;
  return Status::ok();
}

Status RelativePosePaperModel::start(const RunContext& context) {
  (void)context;
  has_prev_ = false;
  return Status::ok();
}

void RelativePosePaperModel::remember(const SlvMeasurement& m, const NavState& x) {
  has_prev_ = true;
  t_prev_ = m.t;
  track_prev_ = m.track;
  C_bw_prev_ = x.C_bw;
  p_w_prev_ = x.p_w;
}

Outcome RelativePosePaperModel::linearize(const Sample& sample, const NavState& predicted, Linearization& out) {
  const SlvMeasurement* m = std::get_if<SlvMeasurement>(&sample);
  if (m == nullptr) return Outcome::kWrongSample;
  Outcome why = Outcome::kOk;
  if (!m->has_relative) {
    why = Outcome::kNoRelative;
  } else if (!has_prev_ || m->t_prev != t_prev_) {
    // The solver pairs consecutive valid frames of one track; only when its k-1 is the epoch whose corrected
    // state we hold can eq 34/35 be formed.
    why = Outcome::kNoPreviousEpoch;
  } else if (m->track == 0 || m->track != track_prev_) {
    why = Outcome::kTrackChanged;
  }
  if (why != Outcome::kOk) {
    remember(*m, predicted);  // no update happens, so the predicted state is this epoch's corrected state
    return why;
  }

  const Mat3& C_bw_k = predicted.C_bw;
  const Mat3 C_wb_k = C_bw_k.transpose();
  const Mat3 C_wb_prev = C_bw_prev_.transpose();

  // §5.2 (eqs 34, 36, 37 with DCMs): R^INS = C_bw_INS(k)^T C_bw(k-1); z_r = 1/2 Log(R^SLV R^INS^T) ~ 1/2 C_wb(k) phi.
  const Mat3 R_ins = C_wb_k * C_bw_prev_;
  const Vec3 z_r = 0.5 * so3_log(m->R_rel_b * R_ins.transpose());

  // §5.3 (eq 35 with the CO substitution): the previous position takes the SLV height at k-1.
  Vec3 p_prev = p_w_prev_;
  p_prev.z() = m->height_prev;
  const Vec3 T_ins = C_wb_prev * (predicted.p_w - p_prev);
  const Vec3 z_t = T_ins - m->d_b;

  out = Linearization{};
  out.dim = 6;
  static constexpr const char* kUnits[6] = {"rad", "rad", "rad", "m", "m", "m"};  // z_r (eq 34), z_t (eq 35)
  out.row_units = kUnits;
  out.z.head<3>() = z_r;
  out.z.segment<3>(3) = z_t;
  out.R = R_;
  out.H.block<3, 3>(0, err::kAtt) = frame_fix_ ? Mat3(0.5 * C_wb_k) : Mat3(0.5 * Mat3::Identity());
  out.H.block<3, 3>(3, err::kPos) = C_wb_prev;
  return Outcome::kOk;
}

void RelativePosePaperModel::on_corrected(const Sample& sample, const NavState& corrected,
                                          const UpdateResult& result) {
  (void)result;  // rejected or not, the corrected state is this epoch's best estimate and the solver's next k-1
  const SlvMeasurement* m = std::get_if<SlvMeasurement>(&sample);
  if (m != nullptr) remember(*m, corrected);
}

}  // namespace slvnav::slv_models
