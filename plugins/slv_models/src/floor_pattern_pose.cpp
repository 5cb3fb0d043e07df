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
  if (Status st = cross_light::floor_pattern_from_params(params, pattern_); !st) return st;
  if (Status st = pixels_.configure(sensor_, params.real("pixel_noise")); !st) return st;
  if (Status st = noise_.configure(sensor_, params.real("pixel_noise")); !st) return st;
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
  return p_cam_pred + rot_z(slv_heading_offset(R_oc, C_ow, predicted)) * C_cw_pred * T_oc;
}

double FloorPatternPoseModel::slv_heading_offset(const Mat3& R_oc, const Mat3& C_ow, const NavState& predicted) const {
  const Mat3 C_bw_slv = C_ow * R_oc.transpose() * sensor_.C_bc;
  return wrap_pi(euler_from_dcm(C_bw_slv).z() - euler_from_dcm(predicted.C_bw).z());
}

FloorLine FloorPatternPoseModel::line_of(const Association& a) {
  // X_o in the world is column 0 of C_ow; the node is on the floor.
  return FloorLine{a.node_w.head<2>(), std::atan2(a.C_ow(1, 0), a.C_ow(0, 0))};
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
  if (!m->has_observation) {
    *reason = "no_pixels";
    return false;
  }
  Association a;
  if (!associate(*m, predicted, a)) {
    *reason = "no_association";
    return false;
  }
  bool horizontal_held = false;
  if (hold_ && !trust_id_ && !hold_state_.committed && pattern_.kind == cross_light::FloorPattern::Kind::kGrid) {
    // Association hold: the node one frame predicts has a sigma of ~0.33 m at 10 m against the 0.5 m half cell,
    // so with an INS error of a few tenths of a metre nearest-node can take the neighbouring cell, which every
    // later frame confirms. The frames agree on the INS horizontal error e modulo the cell: average the wrapped
    // offsets of node_pred (= true node + e + frame noise) until that mean is known to kCommitSigma, taking the
    // representative nearest zero (|e| < half a cell, the INS prior). Meanwhile the horizontal position is
    // projected out of the rows; the committing frame takes the node the averaged e points to.
    constexpr double kCommitSigma = 0.05;  // cells
    const double s = pattern_.spacing;
    FramePixels solved;
    Eigen::Matrix<double, 2, kPixelDim> J_node;
    auto node_of = [&](const cross_light::SegmentPose& pose, Eigen::Vector2d& n) {
      n = predicted_node(pose.R_oc, pose.T_oc, a.C_ow, predicted).head<2>() / s;
      return true;
    };
    if (!noise_.pixels_of(m->R_oc, m->T_oc, solved) || !noise_.jacobian<2>(solved, node_of, J_node)) {
      *reason = "prediction_failed";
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
    if (h.info.cwiseSqrt().cwiseInverse().maxCoeff() > kCommitSigma) {
      horizontal_held = true;
      ++counters_.held;
    } else {
      Eigen::Vector2d mean = h.weighted.cwiseQuotient(h.info);
      for (int i = 0; i < 2; ++i) mean(i) -= std::round(mean(i));
      const Eigen::Vector2d cell = (node - mean).array().round();
      a.node_w = Vec3(cell.x() * s, cell.y() * s, 0.0);
      h.committed = true;
    }
  }
  const FloorLine line = line_of(a);
  // The pixels are linearised at the prediction, unless the INS heading is far off (an initial heading error):
  // at 20 deg a pixel moves half as far as H predicts, and at 1 deg the second-order part is already ~1 sigma.
  // When the frame's own SLV heading (good to ~0.75 deg at 10 m) differs from the INS by more than
  // kRelinearizeHeading (~7 sigma of it, so a good INS is never overruled by a noisy frame), the expansion point
  // takes it: z = h(x_lin) - observed + H(x_lin) (x_pred - x_lin), the same first-order innovation about a point
  // nearer the truth.
  constexpr double kRelinearizeHeading = 5.0 * kDegToRad;
  NavState x_lin = predicted;
  const double heading_offset = slv_heading_offset(m->R_oc, a.C_ow, predicted);
  const bool relinearize = std::abs(heading_offset) > kRelinearizeHeading;
  if (relinearize) x_lin.C_bw = rot_z(heading_offset) * predicted.C_bw;
  FrameVector predicted_px;
  Eigen::Matrix<double, kFramePixels, 6> H;
  if (!pixels_.predict(x_lin, line, predicted_px) || !pixels_.jacobian_state(x_lin, line, H)) {
    *reason = "prediction_failed";
    return false;
  }
  FrameVector z = predicted_px - PixelMeasurement::observed(m->observation);
  if (relinearize) z += H.leftCols<3>() * so3_log(predicted.C_bw * x_lin.C_bw.transpose());
  out = Linearization{};
  if (horizontal_held) {
    // Rows orthogonal to the columns of dP_E, dP_N: attitude and height only, to first order (R stays sigma^2 I).
    const Eigen::Matrix<double, kFramePixels, 2> H_horizontal = H.block<kFramePixels, 2>(0, 3);
    const Eigen::Matrix<double, kFramePixels, kFramePixels - 2> N = left_null_space<kFramePixels, 2>(H_horizontal);
    out.dim = kFramePixels - 2;
    out.z.head(out.dim) = N.transpose() * z;
    const Eigen::Matrix<double, kFramePixels - 2, 6> H_held = N.transpose() * H;
    out.H.block(0, err::kAtt, out.dim, 3) = H_held.leftCols<3>();
    out.H.block(0, err::kPos, out.dim, 3) = H_held.rightCols<3>();
  } else {
    out.dim = kFramePixels;
    out.z.head<kFramePixels>() = z;
    out.H.block<kFramePixels, 3>(0, err::kAtt) = H.leftCols<3>();
    out.H.block<kFramePixels, 3>(0, err::kPos) = H.rightCols<3>();
  }
  out.R.diagonal().head(out.dim).setConstant(pixels_.pixel_variance());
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
