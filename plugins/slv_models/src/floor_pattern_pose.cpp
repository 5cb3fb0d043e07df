// Absolute localisation on the known floor pattern; see floor_pattern_pose.hpp.
#include <slvnav_slv_models/floor_pattern_pose.hpp>

#include <cmath>
#include <limits>

namespace slvnav::slv_models {
namespace {

/// C_ow of a segment frame whose X_o runs along the floor direction (dx, dy): Z_o = -z_w (down, math.md §0),
/// Y_o = Z_o x X_o = (dy, -dx, 0). For a line along +E this is diag(1, -1, -1) (math.md §2.1).
Mat3 segment_to_world(double dx, double dy) {
  Mat3 C;
  C << dx, dy, 0.0, dy, -dx, 0.0, 0.0, 0.0, -1.0;
  return C;
}

double angle_between(const Mat3& A, const Mat3& B) { return so3_log(A * B.transpose()).norm(); }

}  // namespace

Status FloorPatternPoseModel::configure(const Params& params) {
  cross_light::SensorSettings settings;
  if (Status st = cross_light::sensor_settings_from_params(params, settings); !st) return st;
  if (Status st = cross_light::build_sensor(settings, sensor_); !st) return st;
  if (params.text("pattern") == "segments") {
    if (Status st = cross_light::FloorPattern::make_segments(params.reals("segments"), pattern_); !st) return st;
  } else {
    const double s = params.real("grid_spacing");
    if (!(s > 0.0) || !std::isfinite(s)) return Status::error("grid_spacing_m: must be > 0");
    pattern_ = cross_light::FloorPattern::grid(s);
  }
  if (Status st = noise_.configure(sensor_, params.real("pixel_noise")); !st) return st;
  if (!(params.real("pixel_noise") > 0.0)) {
    return Status::error("pixel_noise_px: must be > 0 (R is derived from it and must be positive definite)");
  }
  r_inflation_ = params.real("r_inflation");
  r_floor_ = params.real("r_floor");
  use_family_ = params.boolean("use_family");
  trust_id_ = params.boolean("trust_id");
  hold_ = params.boolean("association_hold");
  return Status::ok();
}

Status FloorPatternPoseModel::start(const RunContext& context) {
  reporter_ = context.reporter;
  counters_ = Counters{};
  hold_state_ = Hold{};
  return Status::ok();
}

bool FloorPatternPoseModel::association_of_id(const SegmentId& id, Association& out) const {
  if (!id.valid()) return false;
  if (pattern_.kind == cross_light::FloorPattern::Kind::kGrid) {
    const double s = pattern_.spacing;
    if (id.family == cross_light::kFamilyGridX) {  // line x_w = line*s, direction +y_w, node y_w = node*s
      out.C_ow = segment_to_world(0.0, 1.0);
      out.node_w = Vec3(id.line * s, id.node * s, 0.0);
      return true;
    }
    if (id.family == cross_light::kFamilyGridY) {  // line y_w = line*s, direction +x_w, node x_w = node*s
      out.C_ow = segment_to_world(1.0, 0.0);
      out.node_w = Vec3(id.node * s, id.line * s, 0.0);
      return true;
    }
    return false;
  }
  if (id.family != cross_light::kFamilySegments || id.line < 0 ||
      static_cast<std::size_t>(id.line) >= pattern_.segments.size()) {
    return false;
  }
  const cross_light::FloorSegment& seg = pattern_.segments[static_cast<std::size_t>(id.line)];
  out.C_ow = segment_to_world(seg.dir.x(), seg.dir.y());
  out.node_w = Vec3(seg.origin.x(), seg.origin.y(), 0.0);
  return true;
}

bool FloorPatternPoseModel::associate(const SlvMeasurement& m, const NavState& predicted, Association& out) const {
  if (trust_id_) return association_of_id(m.segment, out);
  const Mat3 C_cw_pred = predicted.C_bw * sensor_.C_cb;
  const Vec3 p_cam_pred = predicted.p_w + predicted.C_bw * sensor_.lever_arm_b;
  if (pattern_.kind == cross_light::FloorPattern::Kind::kGrid) {
    // The grid is invariant under 90 deg turns and one-cell shifts: pick the direction nearest the INS attitude,
    // then the node nearest the INS-predicted node position.
    static const double kDirs[4][2] = {{1.0, 0.0}, {0.0, 1.0}, {-1.0, 0.0}, {0.0, -1.0}};
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 4; ++i) {
      const bool along_y = kDirs[i][0] == 0.0;
      if (use_family_ && m.segment.valid()) {
        if (m.segment.family == cross_light::kFamilyGridX && !along_y) continue;
        if (m.segment.family == cross_light::kFamilyGridY && along_y) continue;
      }
      const Mat3 C_ow = segment_to_world(kDirs[i][0], kDirs[i][1]);
      const double a = angle_between(C_ow * m.R_oc.transpose(), C_cw_pred);
      if (a < best) {
        best = a;
        out.C_ow = C_ow;
      }
    }
    // The node through the INS tilt and the SLV heading: at 10 m the SLV tilt error (5-10 deg, math.md §2.9) times
    // the range moves the node by a cell, while its heading error is ~1 deg; the INS tilt is good to a fraction of
    // a degree, but its heading may be off by much more (an initial heading error).
    const Vec3 node_pred = predicted_node(m.R_oc, m.T_oc, out.C_ow, predicted);
    const double s = pattern_.spacing;
    out.node_w = Vec3(s * std::round(node_pred.x() / s), s * std::round(node_pred.y() / s), 0.0);
    return true;
  }
  // Segments: every segment, either sign; score = position distance^2 + (1 m/rad x angle)^2.
  double best = std::numeric_limits<double>::infinity();
  for (const cross_light::FloorSegment& seg : pattern_.segments) {
    for (double sign : {1.0, -1.0}) {
      const Mat3 C_ow = segment_to_world(sign * seg.dir.x(), sign * seg.dir.y());
      const Mat3 C_cw = C_ow * m.R_oc.transpose();
      const Vec3 node_w(seg.origin.x(), seg.origin.y(), 0.0);
      const Vec3 p_cam = node_w - C_cw_pred * m.T_oc;
      const double a = angle_between(C_cw, C_cw_pred);
      const double score = (p_cam - p_cam_pred).squaredNorm() + a * a;
      if (score < best) {
        best = score;
        out.C_ow = C_ow;
        out.node_w = node_w;
      }
    }
  }
  return std::isfinite(best);
}

Vec3 FloorPatternPoseModel::predicted_node(const Mat3& R_oc, const Vec3& T_oc, const Mat3& C_ow,
                                           const NavState& predicted) const {
  const Mat3 C_cw_pred = predicted.C_bw * sensor_.C_cb;
  const Vec3 p_cam_pred = predicted.p_w + predicted.C_bw * sensor_.lever_arm_b;
  const Mat3 C_bw_slv = C_ow * R_oc.transpose() * sensor_.C_bc;
  const double dyaw = wrap_pi(euler_from_dcm(C_bw_slv).z() - euler_from_dcm(predicted.C_bw).z());
  return p_cam_pred + rot_z(dyaw) * C_cw_pred * T_oc;
}

Eigen::Matrix<double, 6, 1> FloorPatternPoseModel::residual(const Mat3& R_oc, const Vec3& T_oc, const Association& a,
                                                            const NavState& predicted) const {
  // math.md §2.1: C_cw = C_ow R_O^C^T; §2.8 extrinsics: C_bw = C_cw C_bc, body = camera centre - C_bw l^b.
  const Mat3 C_cw = a.C_ow * R_oc.transpose();
  const Mat3 C_bw_meas = C_cw * sensor_.C_bc;
  const Vec3 p_meas = a.node_w - C_cw * T_oc - C_bw_meas * sensor_.lever_arm_b;
  Eigen::Matrix<double, 6, 1> z;
  // C_bw_pred = (I + [phi x]) C_bw (math.md §4), so Log(C_bw_pred C_bw_meas^T) ~ phi (world frame).
  z.head<3>() = so3_log(predicted.C_bw * C_bw_meas.transpose());
  z.tail<3>() = predicted.p_w - p_meas;
  return z;
}

bool FloorPatternPoseModel::linearize(const Sample& sample, const NavState& predicted, Linearization& out,
                                      const char** reason) {
  last_formed_ = false;
  last_differs_ = false;
  const SlvMeasurement* m = std::get_if<SlvMeasurement>(&sample);
  if (m == nullptr) {
    *reason = "wrong_sample";
    return false;
  }
  if (!m->segment.valid() && (trust_id_ || pattern_.kind == cross_light::FloorPattern::Kind::kSegments)) {
    *reason = "no_segment";
    return false;
  }
  Association a;
  if (!associate(*m, predicted, a)) {
    *reason = "no_association";
    return false;
  }
  FramePixels pixels;
  Eigen::Matrix<double, 6, kPixelDim> J;
  auto f = [&](const cross_light::SegmentPose& pose, Eigen::Matrix<double, 6, 1>& z) {
    z = residual(pose.R_oc, pose.T_oc, a, predicted);
    return true;
  };
  if (!noise_.pixels_of(m->R_oc, m->T_oc, pixels) || !noise_.jacobian<6>(pixels, f, J)) {
    *reason = "noise_model_failed";
    return false;
  }
  out = Linearization{};
  out.dim = 6;
  out.z.head<6>() = residual(m->R_oc, m->T_oc, a, predicted);
  Eigen::Matrix<double, 6, 6> R = noise_.pixel_variance() * J * J.transpose();
  condition_covariance<6>(R, r_inflation_, r_floor_);
  out.R = R;
  out.H.block<3, 3>(0, err::kAtt).setIdentity();
  out.H.block<3, 3>(3, err::kPos).setIdentity();
  if (hold_ && !trust_id_ && !hold_state_.committed && pattern_.kind == cross_light::FloorPattern::Kind::kGrid) {
    // Association hold: the node one frame predicts has a sigma of ~0.33 m at 10 m against the 0.5 m half cell,
    // so with an INS error of a few tenths of a metre nearest-node can take the neighbouring cell, which every
    // later frame confirms. The frames agree on the INS horizontal error e modulo the cell: average the wrapped
    // offsets of node_pred (= true node + e + frame noise) until that mean is known to kCommitSigma, taking the
    // representative nearest zero (|e| < half a cell, the INS prior). Meanwhile only attitude and height are fused;
    // at the commit the horizontal rows are the averaged e itself (z = p_pred - p_true), after which nearest-node
    // association runs with a small P.
    constexpr double kCommitSigma = 0.05;  // cells
    const double s = pattern_.spacing;
    Eigen::Matrix<double, 2, kPixelDim> J_node;
    auto node_of = [&](const cross_light::SegmentPose& pose, Eigen::Vector2d& n) {
      n = predicted_node(pose.R_oc, pose.T_oc, a.C_ow, predicted).head<2>() / s;
      return true;
    };
    if (!noise_.jacobian<2>(pixels, node_of, J_node)) {
      *reason = "noise_model_failed";
      return false;
    }
    const Eigen::Matrix2d cov_node = noise_.pixel_variance() * J_node * J_node.transpose();
    const Eigen::Vector2d node = predicted_node(m->R_oc, m->T_oc, a.C_ow, predicted).head<2>() / s;
    Hold& h = hold_state_;
    for (int i = 0; i < 2; ++i) {
      double w = node(i) - std::round(node(i));  // wrapped offset, cells
      if (h.info(i) > 0.0) w += std::round(h.weighted(i) / h.info(i) - w);  // unwrap against the running mean
      h.info(i) += 1.0 / cov_node(i, i);
      h.weighted(i) += w / cov_node(i, i);
    }
    const Eigen::Vector2d sigma_mean = h.info.cwiseSqrt().cwiseInverse();
    Linearization rows;
    rows.z = out.z;
    rows.R = out.R;
    rows.H = out.H;
    if (sigma_mean.maxCoeff() > kCommitSigma) {
      // Attitude and height only: rows (phi E, N, U, dP U).
      constexpr int kKeep[4] = {0, 1, 2, 5};
      out.dim = 4;
      for (int r = 0; r < 4; ++r) {
        out.z(r) = rows.z(kKeep[r]);
        out.H.row(r) = rows.H.row(kKeep[r]);
        for (int c = 0; c < 4; ++c) out.R(r, c) = rows.R(kKeep[r], kKeep[c]);
      }
      for (int r = 4; r < 6; ++r) {
        out.z(r) = 0.0;
        out.H.row(r).setZero();
        out.R.row(r).setZero();
        out.R.col(r).setZero();
      }
      ++counters_.held;
    } else {
      // Commit: horizontal rows replaced by the averaged error (frame's own horizontal noise dropped, it is in
      // the mean), R from the mean's information per axis.
      Eigen::Vector2d mean = h.weighted.cwiseQuotient(h.info);
      for (int i = 0; i < 2; ++i) mean(i) -= std::round(mean(i));
      out.z.segment<2>(3) = mean * s;
      out.R.block<2, 6>(3, 0).setZero();
      out.R.block<6, 2>(0, 3).setZero();
      out.R(3, 3) = std::pow(sigma_mean(0) * s, 2);
      out.R(4, 4) = std::pow(sigma_mean(1) * s, 2);
      h.committed = true;
    }
  }
  Association from_id;
  if (association_of_id(m->segment, from_id)) {
    last_differs_ = (from_id.node_w - a.node_w).norm() > 1e-6 || (from_id.C_ow - a.C_ow).norm() > 1e-6;
  }
  last_formed_ = true;
  *reason = "";
  return true;
}

void FloorPatternPoseModel::on_corrected(const Sample& sample, const NavState& corrected,
                                         const UpdateResult& result) {
  (void)sample;
  (void)corrected;
  if (!last_formed_) return;
  const bool gated = !result.accepted && result.reason != nullptr && std::string(result.reason) == "gate";
  counters_.gated += gated ? 1 : 0;
  if (last_differs_) {
    ++counters_.differs_from_id;
    counters_.differs_rejected += result.accepted ? 0 : 1;
    counters_.differs_accepted += result.accepted ? 1 : 0;
  }
  last_formed_ = false;
}

void FloorPatternPoseModel::stop() {
  if (reporter_ == nullptr) return;
  reporter_->count("association_gated", counters_.gated);
  reporter_->count("association_differs_from_id", counters_.differs_from_id);
  reporter_->count("association_differs_rejected", counters_.differs_rejected);
  reporter_->count("association_differs_accepted", counters_.differs_accepted);
  reporter_->count("association_frames_held", counters_.held);
}

}  // namespace slvnav::slv_models
