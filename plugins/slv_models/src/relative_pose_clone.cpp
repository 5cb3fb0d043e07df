// Relative SLV measurement with stochastic cloning, in pixel space; see relative_pose_clone.hpp.
#include <slvnav_slv_models/relative_pose_clone.hpp>

namespace slvnav::slv_models {
namespace {

/// Rows N^T z of stacked pixel residuals z (M) ~ H_now dx + H_clone dx_clone + J_K dl + noise, N the orthonormal
/// left null space of the first K columns of J (the floor line's unknown parameters): R stays sigma^2 I.
template <int M, int K>
void project_rows(const Eigen::Matrix<double, M, kLineDim>& J, const Eigen::Matrix<double, M, 1>& z,
                  const Eigen::Matrix<double, M, 6>* H_now, const Eigen::Matrix<double, M, 6>& H_clone, double var,
                  Linearization& out) {
  constexpr int rows = M - K;
  const Eigen::Matrix<double, M, K> J_unknown = J.template leftCols<K>();
  const Eigen::Matrix<double, M, rows> N = left_null_space<M, K>(J_unknown);
  out.dim = rows;
  out.row_units = kPixelRowUnits;  // combinations of pixel rows (N is orthonormal): pixels still
  out.z.template head<rows>() = N.transpose() * z;
  if (H_now != nullptr) {
    const Eigen::Matrix<double, rows, 6> H = N.transpose() * *H_now;
    out.H.template block<rows, 3>(0, err::kAtt) = H.template leftCols<3>();
    out.H.template block<rows, 3>(0, err::kPos) = H.template rightCols<3>();
  }
  out.uses_clone = true;
  out.H_clone.template topRows<rows>() = N.transpose() * H_clone;
  out.R.diagonal().template head<rows>().setConstant(var);
}

}  // namespace

void RelativePoseCloneModel::set_known_direction(bool known, double psi) {
  known_direction_ = known;
  known_psi_ = psi;
}

bool RelativePoseCloneModel::line_of(const Anchor& a, FloorLine& line) const {
  if (!pixels_.line_from_pixels(a.state, a.pixels, line)) return false;
  if (a.known_direction) line.psi = a.psi;  // the pattern's direction: only the node stays unknown
  return true;
}

Status RelativePoseCloneModel::configure(const Params& params) {
  const cross_light::SensorSettings settings = cross_light::sensor_settings_from_params(params);
  if (Status st = cross_light::build_sensor(settings, sensor_); !st) return st;
  pixels_.configure(sensor_, params.real("pixel_noise"));
  return Status::ok();
}

Status RelativePoseCloneModel::start(const RunContext& context) {
  reporter_ = context.reporter;
  anchor_ = Anchor{};
  pending_ = Anchor{};
  last_kind_ = Kind::kNone;
  pairs_ = clone_only_ = single_ = 0;
  return Status::ok();
}

bool RelativePoseCloneModel::single_rows(Linearization& out) const {
  const Anchor& a = anchor_;
  FloorLine line;
  FrameVector predicted_px;
  Eigen::Matrix<double, kFramePixels, 6> H;
  Eigen::Matrix<double, kFramePixels, kLineDim> J;
  if (!line_of(a, line) || !pixels_.predict(a.state, line, predicted_px) || !pixels_.jacobian_state(a.state, line, H) ||
      !pixels_.jacobian_line(a.state, line, J)) {
    return false;
  }
  const FrameVector z = predicted_px - a.pixels;
  if (a.known_direction) project_rows<kFramePixels, 2>(J, z, nullptr, H, pixels_.pixel_variance(), out);
  else project_rows<kFramePixels, kLineDim>(J, z, nullptr, H, pixels_.pixel_variance(), out);
  return true;
}

Outcome RelativePoseCloneModel::linearize(const Sample& sample, const NavState& predicted, Linearization& out) {
  last_kind_ = Kind::kNone;
  pending_ = Anchor{};
  const SlvMeasurement* m = std::get_if<SlvMeasurement>(&sample);
  if (m == nullptr) return Outcome::kWrongSample;
  if (!m->has_observation) {
    anchor_.valid = false;
    return Outcome::kNoPixels;
  }
  const FrameVector px_b = PixelMeasurement::observed(m->observation);
  out = Linearization{};
  // Whatever this frame forms, unless it closes a pair it opens the next one.
  pending_.valid = true;
  pending_.t = m->t;
  pending_.track = m->track;
  pending_.known_direction = known_direction_;
  pending_.psi = known_psi_;
  pending_.pixels = px_b;

  const bool pair = anchor_.valid && m->has_relative && m->t_prev == anchor_.t && m->track != 0 &&
                    m->track == anchor_.track;
  if (pair) {
    const Anchor& a = anchor_;
    FloorLine line;
    FrameVector pred_a, pred_b;
    Eigen::Matrix<double, kFramePixels, 6> H_a, H_b;
    Eigen::Matrix<double, kFramePixels, kLineDim> J_a, J_b;
    if (!line_of(a, line) || !pixels_.predict(a.state, line, pred_a) || !pixels_.predict(predicted, line, pred_b) ||
        !pixels_.jacobian_state(a.state, line, H_a) || !pixels_.jacobian_state(predicted, line, H_b) ||
        !pixels_.jacobian_line(a.state, line, J_a) || !pixels_.jacobian_line(predicted, line, J_b)) {
      anchor_.valid = false;
      pending_ = Anchor{};
      return Outcome::kPredictionFailed;
    }
    Eigen::Matrix<double, 2 * kFramePixels, kLineDim> J;
    J << J_a, J_b;
    Eigen::Matrix<double, 2 * kFramePixels, 1> z16;
    z16 << pred_a - a.pixels, pred_b - px_b;
    Eigen::Matrix<double, 2 * kFramePixels, 6> H_now = Eigen::Matrix<double, 2 * kFramePixels, 6>::Zero();
    Eigen::Matrix<double, 2 * kFramePixels, 6> H_clone = Eigen::Matrix<double, 2 * kFramePixels, 6>::Zero();
    H_now.bottomRows<kFramePixels>() = H_b;
    H_clone.topRows<kFramePixels>() = H_a;
    if (a.known_direction) project_rows<2 * kFramePixels, 2>(J, z16, &H_now, H_clone, pixels_.pixel_variance(), out);
    else project_rows<2 * kFramePixels, kLineDim>(J, z16, &H_now, H_clone, pixels_.pixel_variance(), out);
    out.clone_after_update = false;  // disjoint pairs: b's noise must not enter another update
    anchor_.valid = false;
    pending_ = Anchor{};
    last_kind_ = Kind::kPair;
    return Outcome::kOk;
  }

  if (anchor_.valid) {
    // The open frame a did not pair: its own rows against the clone, then this frame opens the next pair.
    if (!single_rows(out)) {
      anchor_.valid = false;
      out = Linearization{};
      out.clone_after_update = true;
      last_kind_ = Kind::kCloneOnly;
      return Outcome::kOk;
    }
    out.clone_after_update = true;
    anchor_.valid = false;
    last_kind_ = Kind::kSingle;
    return Outcome::kOk;
  }
  out.dim = 0;  // a clone request only
  out.clone_after_update = true;
  last_kind_ = Kind::kCloneOnly;
  return Outcome::kOk;
}

void RelativePoseCloneModel::on_corrected(const Sample& sample, const NavState& corrected,
                                          const UpdateResult& result) {
  (void)sample;
  (void)result;  // accepted or gated, the filter cloned after the update: the clone is this corrected state
  switch (last_kind_) {
    case Kind::kCloneOnly: ++clone_only_; break;
    case Kind::kSingle: ++single_; break;
    case Kind::kPair: ++pairs_; break;
    case Kind::kNone: break;
  }
  if (pending_.valid) {
    anchor_ = pending_;
    anchor_.state = corrected;
  }
  pending_ = Anchor{};
  last_kind_ = Kind::kNone;
}

void RelativePoseCloneModel::stop() {
  if (reporter_ == nullptr) return;
  reporter_->count("pair_updates", pairs_);
  reporter_->count("pair_first_frames", clone_only_ + single_);
  reporter_->count("unpaired_frame_updates", single_);
}

}  // namespace slvnav::slv_models
