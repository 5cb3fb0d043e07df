// Relative SLV motion with stochastic cloning; see relative_pose_clone.hpp.
#include <slvnav_slv_models/relative_pose_clone.hpp>

#include <Eigen/Cholesky>

#include <cmath>

namespace slvnav::slv_models {

Status RelativePoseCloneModel::configure(const Params& params) {
  cross_light::SensorSettings settings;
  if (Status st = cross_light::sensor_settings_from_params(params, settings); !st) return st;
  if (Status st = cross_light::build_sensor(settings, sensor_); !st) return st;
  if (!(params.real("pixel_noise") > 0.0)) {
    return Status::error("pixel_noise_px: must be > 0 (R is derived from it and must be positive definite)");
  }
  if (Status st = noise_.configure(sensor_, params.real("pixel_noise")); !st) return st;
  r_inflation_ = params.real("r_inflation");
  r_floor_ = params.real("r_floor");
  decorrelate_ = params.boolean("decorrelate");
  return Status::ok();
}

Status RelativePoseCloneModel::start(const RunContext& context) {
  reporter_ = context.reporter;
  anchor_ = Anchor{};
  pending_ = Anchor{};
  pairs_ = anchors_ = 0;
  return Status::ok();
}

Vec3 RelativePoseCloneModel::absolute_rows(const Mat3& R_oc, double height, const NavState& x) const {
  // Z_o (column 3 of R_O^C) is the floor normal pointing down (math.md §0), so in the world it must be -z_w; with
  // C_bw_est = (I + [phi x]) C_bw its horizontal part is (-phi_y, phi_x).
  const Vec3 down_w = x.C_bw * (sensor_.C_cb * R_oc.col(2));
  return {down_w.x(), down_w.y(), x.p_w.z() - height};
}

Vec6 RelativePoseCloneModel::pair_rows(const cross_light::SegmentPose& pose_a, const cross_light::SegmentPose& pose_b,
                                       const NavState& x_a, const NavState& x_b) const {
  // Eq 18, corrected eq 19 and §2.8 (the solver's own relative_motion, so R and z use one definition).
  const cross_light::RelativeMotion rel = cross_light::relative_motion(sensor_, pose_a, pose_b);
  const Mat3 R_ins = x_b.C_bw.transpose() * x_a.C_bw;
  Vec6 z;
  z.head<3>() = 0.5 * so3_log(rel.R_rel_b * R_ins.transpose());  // §5.2
  const Vec3 T_ins = x_a.C_bw.transpose() * (x_b.p_w - x_a.p_w);  // §5.3 without the CO substitution
  z.segment<2>(3) = (T_ins - rel.d_b).head<2>();
  z(5) = x_b.p_w.z() - pose_b.height;
  return z;
}

bool RelativePoseCloneModel::linearize(const Sample& sample, const NavState& predicted, Linearization& out,
                                       const char** reason) {
  last_kind_ = Kind::kNone;
  pending_ = Anchor{};
  const SlvMeasurement* m = std::get_if<SlvMeasurement>(&sample);
  if (m == nullptr) {
    *reason = "wrong_sample";
    return false;
  }
  FramePixels pixels_b;
  cross_light::SegmentPose pose_b;
  const Eigen::Matrix<double, kPixelDim, 1> zero = Eigen::Matrix<double, kPixelDim, 1>::Zero();
  if (!noise_.pixels_of(m->R_oc, m->T_oc, pixels_b) || !noise_.solve(pixels_b, zero, pose_b)) {
    anchor_.valid = false;
    *reason = "noise_model_failed";
    return false;
  }
  // The measured values themselves (not the re-rendered ones) enter z.
  pose_b.R_oc = m->R_oc;
  pose_b.T_oc = m->T_oc;
  pose_b.height = m->height;
  const double var_px = noise_.pixel_variance();
  out = Linearization{};

  const bool pair = anchor_.valid && m->has_relative && m->t_prev == anchor_.t && m->segment == anchor_.segment;
  if (pair) {
    const Anchor& a = anchor_;
    Eigen::Matrix<double, 6, kPixelDim> J_a, J_b;
    Eigen::Matrix<double, 3, kPixelDim> C_a;
    const bool ok =
        noise_.jacobian<6>(a.pixels,
                           [&](const cross_light::SegmentPose& p, Vec6& z) {
                             z = pair_rows(p, pose_b, a.corrected, predicted);
                             return true;
                           },
                           J_a) &&
        noise_.jacobian<6>(pixels_b,
                           [&](const cross_light::SegmentPose& p, Vec6& z) {
                             z = pair_rows(a.pose, p, a.corrected, predicted);
                             return true;
                           },
                           J_b) &&
        noise_.jacobian<3>(a.pixels,
                           [&](const cross_light::SegmentPose& p, Vec3& z) {
                             z = absolute_rows(p.R_oc, p.height, a.corrected);
                             return true;
                           },
                           C_a);
    if (!ok) {
      anchor_.valid = false;
      *reason = "noise_model_failed";
      return false;
    }
    Vec6 z = pair_rows(a.pose, pose_b, a.corrected, predicted);
    Eigen::Matrix<double, 6, 6> R = var_px * (J_a * J_a.transpose() + J_b * J_b.transpose());

    const Mat3 C_wb_b = predicted.C_bw.transpose();
    const Mat3 C_wb_a = a.corrected.C_bw.transpose();
    const Vec3 dp_w = predicted.p_w - a.corrected.p_w;
    out.H.block<3, 3>(0, err::kAtt) = 0.5 * C_wb_b;
    out.H.block<2, 3>(3, err::kPos) = C_wb_a.topRows<2>();
    out.H(5, err::kPos + 2) = 1.0;
    Eigen::Matrix<double, 6, kCloneDim> H_clone = Eigen::Matrix<double, 6, kCloneDim>::Zero();
    H_clone.block<3, 3>(0, 0) = -0.5 * C_wb_b;
    H_clone.block<2, 3>(3, 0) = (C_wb_a * skew(dp_w)).topRows<2>();  // attitude error at a tilts T^INS
    H_clone.block<2, 3>(3, 3) = -C_wb_a.topRows<2>();

    if (decorrelate_) {
      // Frame a's noise w_a = C_a n_a was used in a's update; remove its projection from the pair rows.
      const Eigen::Matrix<double, 6, 3> cov_ba = var_px * J_a * C_a.transpose();
      const Mat3 R_a = var_px * C_a * C_a.transpose();
      const Eigen::LDLT<Mat3> ldlt(R_a);
      const Eigen::Matrix<double, 6, 3> G = ldlt.solve(cov_ba.transpose()).transpose();
      Eigen::Matrix<double, 3, kCloneDim> H_a = Eigen::Matrix<double, 3, kCloneDim>::Zero();
      H_a(0, 1) = -1.0;
      H_a(1, 0) = 1.0;
      H_a(2, 5) = 1.0;
      z -= G * absolute_rows(a.pose.R_oc, a.pose.height, a.corrected);
      H_clone -= G * H_a;
      R -= G * cov_ba.transpose();
      R = 0.5 * (R + R.transpose());
    }
    condition_covariance<6>(R, r_inflation_, r_floor_);
    out.dim = 6;
    out.z.head<6>() = z;
    out.R = R;
    out.uses_clone = true;
    out.H_clone = H_clone;
    out.clone_after_update = false;  // disjoint pairs: b's noise must not enter another update
    anchor_.valid = false;
    last_kind_ = Kind::kPair;
    *reason = "";
    return true;
  }

  // First frame of a pair: absolute tilt and height, and clone [phi, dP] for the pair's second frame.
  Eigen::Matrix<double, 3, kPixelDim> C_b;
  if (!noise_.jacobian<3>(pixels_b,
                          [&](const cross_light::SegmentPose& p, Vec3& z) {
                            z = absolute_rows(p.R_oc, p.height, predicted);
                            return true;
                          },
                          C_b)) {
    anchor_.valid = false;
    *reason = "noise_model_failed";
    return false;
  }
  out.dim = 3;
  out.z.head<3>() = absolute_rows(m->R_oc, m->height, predicted);
  Mat3 R_abs = var_px * C_b * C_b.transpose();
  condition_covariance<3>(R_abs, r_inflation_, r_floor_);
  out.R.topLeftCorner<3, 3>() = R_abs;
  out.H(0, err::kAtt + 1) = -1.0;
  out.H(1, err::kAtt) = 1.0;
  out.H(2, err::kPos + 2) = 1.0;
  out.clone_after_update = true;
  anchor_.valid = false;
  pending_.valid = true;
  pending_.t = m->t;
  pending_.segment = m->segment;
  pending_.pose = pose_b;
  pending_.pixels = pixels_b;
  last_kind_ = Kind::kAnchor;
  *reason = "";
  return true;
}

void RelativePoseCloneModel::on_corrected(const Sample& sample, const NavState& corrected,
                                          const UpdateResult& result) {
  (void)sample;
  (void)result;  // accepted or gated, the filter cloned after the update: the clone is this corrected state
  if (last_kind_ == Kind::kAnchor && pending_.valid) {
    anchor_ = pending_;
    anchor_.corrected = corrected;
    ++anchors_;
  } else if (last_kind_ == Kind::kPair) {
    ++pairs_;
  }
  pending_ = Anchor{};
  last_kind_ = Kind::kNone;
}

void RelativePoseCloneModel::stop() {
  if (reporter_ == nullptr) return;
  reporter_->count("pair_first_frames", anchors_);
  reporter_->count("pair_updates", pairs_);
}

}  // namespace slvnav::slv_models
