// Absolute localisation on the known floor pattern, with its data association; see floor_pattern_pose.hpp.
#include <slvnav_slv_models/floor_pattern_pose.hpp>

#include <slvnav/chi_square.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdio>
#include <limits>

namespace slvnav::slv_models {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Hypotheses farther than this many prior sigmas from the INS contribute nothing a double can hold.
constexpr double kPriorSigmas = 6.0;
// A prior wider than this many cells per side is not resolvable by the grid at any ratio we would accept.
constexpr int kMaxCellsPerSide = 40;
// The INS heading is used for the node's ray unless the frame's SLV heading differs from it by more than this
// (an initial heading error): then the expansion point takes the SLV heading (see form_rows()).
constexpr double kRelinearizeHeading = 5.0 * kDegToRad;

/// C_ow of a segment frame whose X_o runs along the floor direction (dx, dy): Z_o = -z_w (down, docs/math.md §0),
/// Y_o = Z_o x X_o = (dy, -dx, 0). For a line along +E this is diag(1, -1, -1) (docs/math.md §2.1).
Mat3 segment_to_world(double dx, double dy) {
  Mat3 C;
  C << dx, dy, 0.0, dy, -dx, 0.0, 0.0, 0.0, -1.0;
  return C;
}

const char* loss_name(FloorPatternPoseModel::LossCause c) {
  switch (c) {
    case FloorPatternPoseModel::LossCause::kGateRun: return "gate_run";
    case FloorPatternPoseModel::LossCause::kInnovationWindow: return "innovation_window";
    case FloorPatternPoseModel::LossCause::kPriorUncertain: return "prior_uncertain";
    case FloorPatternPoseModel::LossCause::kNone: break;
  }
  return "none";
}

/// Sum over the hypotheses of exp(l - l_best), less the best's own 1: how much of the posterior the others hold
/// relative to the best.
struct LikelihoodSum {
  double best = -kInf;
  double sum = 0.0;  ///< sum of exp(l - best) over all hypotheses seen so far
  void add(double l) {
    if (l > best) {
      sum = sum * std::exp(best - l) + 1.0;
      best = l;
    } else {
      sum += std::exp(l - best);
    }
  }
  double others() const { return sum - 1.0; }
};

}  // namespace

Status FloorPatternPoseModel::configure(const Params& params) {
  const cross_light::SensorSettings settings = cross_light::sensor_settings_from_params(params);
  if (Status st = cross_light::build_sensor(settings, sensor_); !st) return st;
  if (Status st = cross_light::floor_pattern_from_params(params, pattern_); !st) return st;
  pixels_.configure(sensor_, params.real("pixel_noise"));
  if (Status st = relative_.configure(params); !st) return st;
  commit_ratio_ = params.real("commit_ratio");
  acquire_frames_ = static_cast<int>(params.integer("acquire_frames"));
  acquire_window_ = from_seconds(params.real("acquire_window"));
  gate_probability_ = params.real("association_gate_probability");
  loss_gate_run_ = static_cast<int>(params.integer("loss_gate_run"));
  loss_window_ = static_cast<int>(params.integer("loss_window"));
  loss_window_probability_ = params.real("loss_window_probability");
  gate_threshold_8_ = chi_square_quantile(kFramePixels, gate_probability_);
  window_threshold_ = chi_square_quantile(kFramePixels * loss_window_, loss_window_probability_);
  return Status::ok();
}

Status FloorPatternPoseModel::start(const RunContext& context) {
  reporter_ = context.reporter;
  relative_context_ = context;
  relative_context_.reporter = nullptr;
  if (Status st = relative_.start(relative_context_); !st) return st;
  last_relative_ = false;
  relative_chain_ = false;
  have_prior_ = false;
  P_.setZero();
  state_ = State::kAcquiring;
  window_.clear();
  nis_window_.clear();
  gate_run_ = 0;
  corrections_.setZero();
  last_formed_ = false;
  acquiring_since_ = 0;
  acquiring_warned_ = false;
  started_ = false;
  counters_ = Counters{};
  return Status::ok();
}

void FloorPatternPoseModel::prior_covariance(const ErrorMatrix& P) {
  P_ = P;
  have_prior_ = P.allFinite();
}

const char* FloorPatternPoseModel::state_label() const {
  switch (state_) {
    case State::kAcquiring: return "acquiring";
    case State::kTracking: return "tracking";
    case State::kLost: return "lost";
  }
  return "";
}

bool FloorPatternPoseModel::node_on_floor(const NavState& x, double dpsi, const Vec2& node_px, Vec2& out) const {
  const Mat3 C_cw = rot_z(dpsi) * x.C_bw * sensor_.C_cb;
  const Vec3 p_cam = x.p_w + x.C_bw * sensor_.lever_arm_b;
  Vec3 X_w;
  if (!cross_light::pixel_floor_point(sensor_.camera, C_cw, p_cam, node_px, X_w)) return false;
  out = X_w.head<2>();
  return out.allFinite();
}

void FloorPatternPoseModel::node_covariance(const NavState& x, double dpsi, const Vec2& node_px,
                                            Eigen::Matrix2d& cov_pixels, Eigen::Matrix2d& cov_ins) const {
  // Central differences: the node's place is a smooth function of its pixel and of the INS attitude and height.
  constexpr double kPx = 0.5, kAngle = 1e-4, kHeight = 1e-3;
  Eigen::Matrix2d J_px;
  for (int i = 0; i < 2; ++i) {
    Vec2 a, b;
    Vec2 d = Vec2::Zero();
    d(i) = kPx;
    if (!node_on_floor(x, dpsi, node_px + d, a) || !node_on_floor(x, dpsi, node_px - d, b)) {
      cov_pixels = Eigen::Matrix2d::Identity() * kInf;
      cov_ins.setZero();
      return;
    }
    J_px.col(i) = (a - b) / (2.0 * kPx);
  }
  cov_pixels = pixels_.pixel_variance() * J_px * J_px.transpose();
  cov_ins.setZero();
  if (!have_prior_) return;
  Eigen::Matrix<double, 2, 4> J;
  for (int i = 0; i < 4; ++i) {
    NavState plus = x, minus = x;
    const double h = i < 3 ? kAngle : kHeight;
    if (i < 3) {
      Vec3 phi = Vec3::Zero();
      phi(i) = h;
      plus.C_bw = so3_exp(phi) * x.C_bw;
      minus.C_bw = so3_exp(-phi) * x.C_bw;
    } else {
      plus.p_w.z() += h;
      minus.p_w.z() -= h;
    }
    Vec2 a, b;
    if (!node_on_floor(plus, dpsi, node_px, a) || !node_on_floor(minus, dpsi, node_px, b)) return;
    J.col(i) = (a - b) / (2.0 * h);
  }
  Eigen::Matrix4d P4;
  const int idx[4] = {err::kAtt, err::kAtt + 1, err::kAtt + 2, err::kPos + 2};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) P4(r, c) = P_(idx[r], idx[c]);
  if (dpsi != 0.0) {
    // The ray was cast with the frame's SLV heading, not the INS heading: its heading sigma is the SLV's.
    const double s = slv_heading_sigma(x.p_w.z());
    P4.row(2).setZero();
    P4.col(2).setZero();
    P4(2, 2) = s * s;
  }
  cov_ins = J * P4 * J.transpose();
}

double FloorPatternPoseModel::slv_heading_sigma(double height) const {
  // docs/math.md §2.9: the largest-triangle frame's heading sigma is ~0.13 deg per metre of height at +-0.5 px; taken
  // with margin, and in proportion to the pixel noise (a = sqrt(3 variance)).
  const double a = std::sqrt(3.0 * pixels_.pixel_variance());
  return (0.5 + 0.2 * std::max(height, 0.0)) * std::max(1.0, a / 0.5) * kDegToRad;
}

double FloorPatternPoseModel::slv_heading_offset(const Mat3& R_oc, const Mat3& C_ow, const NavState& predicted) const {
  const Mat3 C_bw_slv = C_ow * R_oc.transpose() * sensor_.C_bc;
  return wrap_pi(euler_from_dcm(C_bw_slv).z() - euler_from_dcm(predicted.C_bw).z());
}

FloorLine FloorPatternPoseModel::line_of(const Association& a) {
  // X_o in the world is column 0 of C_ow; the node is on the floor.
  return FloorLine{a.node_w.head<2>(), std::atan2(a.C_ow(1, 0), a.C_ow(0, 0))};
}

bool FloorPatternPoseModel::choose_direction(const SlvMeasurement& m, const NavState& predicted, double var,
                                             Mat3& C_ow, double& heading_offset) {
  // The grid's four directions (X_o sign and the 90 deg symmetry): scored by the frame's SLV heading against the
  // INS heading; `var` (the prior's heading variance plus the frame's, slv_heading_sigma) decides whether a second
  // direction cannot be excluded.
  static const double kDirs[4][2] = {{1.0, 0.0}, {0.0, 1.0}, {-1.0, 0.0}, {0.0, -1.0}};
  LikelihoodSum sum;
  for (const auto& d : kDirs) {
    const Mat3 C = segment_to_world(d[0], d[1]);
    const double off = slv_heading_offset(m.R_oc, C, predicted);
    const double l = -0.5 * off * off / var;
    if (l > sum.best) {
      C_ow = C;
      heading_offset = off;
    }
    sum.add(l);
  }
  return sum.others() * commit_ratio_ <= 1.0;
}

FloorPatternPoseModel::Hypotheses FloorPatternPoseModel::grid_hypotheses(const Eigen::Vector2d& e_mod,
                                                                         const Eigen::Matrix2d& cov) const {
  Hypotheses h;
  h.e = e_mod;
  if (!have_prior_) {  // the prior taken as exact: the nearest cell
    h.decided = true;
    return h;
  }
  const double s = pattern_.spacing;
  const Eigen::Matrix2d total = P_.block<2, 2>(err::kPos, err::kPos) + cov;
  const Eigen::LDLT<Eigen::Matrix2d> ldlt(total);
  const double sigma_max = std::sqrt(std::max(total.diagonal().maxCoeff(), 0.0));
  if (ldlt.info() != Eigen::Success || !std::isfinite(sigma_max) || !(total.determinant() > 0.0)) {
    h.others = kInf;
    return h;
  }
  const double cells = std::ceil(kPriorSigmas * sigma_max / s) + 1.0;  // compared as a double: no overflowing cast
  if (!(cells <= kMaxCellsPerSide)) {
    h.others = kInf;
    return h;
  }
  const int K = static_cast<int>(cells);
  LikelihoodSum sum;
  for (int i = -K; i <= K; ++i) {
    for (int j = -K; j <= K; ++j) {
      const Eigen::Vector2d e = e_mod - s * Eigen::Vector2d(i, j);
      const double l = -0.5 * e.dot(ldlt.solve(e));
      if (l > sum.best) h.e = e;
      sum.add(l);
    }
  }
  h.others = sum.others();
  h.decided = h.others * commit_ratio_ <= 1.0;
  return h;
}

FloorPatternPoseModel::Hypotheses FloorPatternPoseModel::segment_hypotheses(
    const Vec2& node_pred, const Eigen::Matrix2d& cov, const SlvMeasurement& m, const NavState& predicted,
    double heading_var, Association& best) const {
  // Every segment with either sign: its node against the node the frame shows (prior + frame covariance) and its
  // direction's SLV heading against the INS heading.
  Hypotheses h;
  const Eigen::Matrix2d total = (have_prior_ ? Eigen::Matrix2d(P_.block<2, 2>(err::kPos, err::kPos)) : Eigen::Matrix2d::Zero()) +
                                cov + 1e-12 * Eigen::Matrix2d::Identity();
  const Eigen::LDLT<Eigen::Matrix2d> ldlt(total);
  LikelihoodSum sum;
  for (std::size_t k = 0; k < pattern_.segments.size(); ++k) {
    const cross_light::FloorSegment& seg = pattern_.segments[k];
    for (int sign : {1, -1}) {
      const Mat3 C_ow = segment_to_world(sign * seg.dir.x(), sign * seg.dir.y());
      const double off = slv_heading_offset(m.R_oc, C_ow, predicted);
      const Eigen::Vector2d d = node_pred - seg.origin;
      const double l = -0.5 * d.dot(ldlt.solve(d)) - 0.5 * off * off / heading_var;
      if (l > sum.best) {
        best.C_ow = C_ow;
        best.node_w = Vec3(seg.origin.x(), seg.origin.y(), 0.0);
        h.best = static_cast<int>(2 * k + (sign < 0 ? 1 : 0));
      }
      sum.add(l);
    }
  }
  h.others = sum.others();
  h.decided = h.best >= 0 && h.others * commit_ratio_ <= 1.0;
  return h;
}

bool FloorPatternPoseModel::window_mean(const WindowFrame& f, const Eigen::Matrix2d& cov_ins, Eigen::Vector2d& mean,
                                        Eigen::Matrix2d& cov) {
  // Frames agree on the INS horizontal error modulo the cell: each frame's wrapped node offset, moved by the
  // horizontal corrections the filter made since, unwrapped against the newest frame. The INS drifts between
  // frames by its velocity error: the prior's velocity sigma times the age enters each frame's covariance.
  const double s = pattern_.spacing;
  while (!window_.empty() && (f.t - window_.front().t > acquire_window_ || window_.size() >= 64)) window_.pop_front();
  window_.push_back(f);
  const Eigen::Matrix2d P_vel = have_prior_ ? Eigen::Matrix2d(P_.block<2, 2>(err::kVel, err::kVel)) : Eigen::Matrix2d::Zero();
  auto unwrapped = [&](const WindowFrame& g) {
    Eigen::Vector2d x = g.offset + (corrections_ - g.corrections);
    const Eigen::Vector2d ref = f.offset;
    for (int i = 0; i < 2; ++i) x(i) += s * std::round((ref(i) - x(i)) / s);
    return x;
  };
  auto weight = [&](const WindowFrame& g) {
    const double age = to_seconds(f.t - g.t);
    return Eigen::Matrix2d((g.cov_pixels + cov_ins + age * age * P_vel).inverse());
  };
  Eigen::Matrix2d info = Eigen::Matrix2d::Zero(), info_pixels = Eigen::Matrix2d::Zero();
  Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
  for (const WindowFrame& g : window_) {
    const Eigen::Matrix2d W = weight(g);
    info += W;
    info_pixels += g.cov_pixels.inverse();
    weighted += W * unwrapped(g);
  }
  mean = info.inverse() * weighted;
  double chi2 = 0.0;
  for (const WindowFrame& g : window_) {
    const Eigen::Vector2d r = unwrapped(g) - mean;
    chi2 += r.dot(weight(g) * r);
  }
  const int n = static_cast<int>(window_.size());
  if (n > 1 && chi2 > chi_square_quantile(2 * (n - 1), 0.999)) {
    // The frames disagree (an outlier, or a direction flip): start the window again from this frame.
    ++counters_.inconsistent_windows;
    window_.clear();
    window_.push_back(f);
    mean = f.offset;
    cov = f.cov_pixels + cov_ins;
    return false;
  }
  // The INS attitude and height errors are common to the frames: averaging does not reduce their part.
  cov = info_pixels.inverse() + cov_ins;
  for (int i = 0; i < 2; ++i) mean(i) -= s * std::round(mean(i) / s);
  return n >= acquire_frames_;
}

void FloorPatternPoseModel::commit() {
  state_ = State::kTracking;
  ++counters_.commits;
  window_.clear();
  nis_window_.clear();
  gate_run_ = 0;
}

void FloorPatternPoseModel::declare_lost(LossCause cause, Timestamp t, const std::string& detail) {
  state_ = State::kLost;
  relative_.start(relative_context_);
  relative_chain_ = false;
  ++counters_.lost[static_cast<int>(cause)];
  window_.clear();
  nis_window_.clear();
  gate_run_ = 0;
  if (reporter_ != nullptr) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "floor association lost at t = %.2f s (%s): ", to_seconds(t), loss_name(cause));
    reporter_->warn(buf + detail + "; re-acquiring");
  }
}

bool FloorPatternPoseModel::misfit(Timestamp t, const char* what, Outcome* reason) {
  ++counters_.misfits;
  if (++gate_run_ >= loss_gate_run_) {
    char buf[192];
    std::snprintf(buf, sizeof buf,
                  "%d frames in a row failed the association gate or were ambiguous (last: %s): a wrong cell, or the "
                  "INS drifted past a cell boundary", gate_run_, what);
    declare_lost(LossCause::kGateRun, t, buf);
    *reason = Outcome::kAssociationLost;
  } else {
    *reason = Outcome::kAssociationMisfit;
  }
  return false;
}

double FloorPatternPoseModel::association_cost(const SlvMeasurement& m, const NavState& predicted,
                                               const Association& a, const Linearization& lin) const {
  // The NIS z^T S^-1 z (S = H P H^T + R over [phi, dP]) is the least cost min_d |z - H d|^2_R + |d|^2_P of the
  // linear model. Over a large prior error the pixels are not linear (a few decimetres at 2 m leave ~10 px of
  // second-order residual against 0.29 px of noise), so when the NIS fails the gate the cost is minimised
  // properly before the frame is judged: Gauss-Newton on J(d) = |h(x0 - d) - observed|^2_R + |d|^2_P (the
  // iterated EKF's cost), from the expansion point the rows used. For a linear model it is the NIS.
  const int idx[6] = {err::kAtt, err::kAtt + 1, err::kAtt + 2, err::kPos, err::kPos + 1, err::kPos + 2};
  Eigen::Matrix<double, 6, 6> P6;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) P6(r, c) = P_(idx[r], idx[c]);
  const double var = pixels_.pixel_variance();
  using Mat8 = Eigen::Matrix<double, kFramePixels, kFramePixels>;
  using H8 = Eigen::Matrix<double, kFramePixels, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  auto nis = [&](const H8& H, const FrameVector& z, Vec6* d) {
    const Mat8 S = H * P6 * H.transpose() + var * Mat8::Identity();
    const Eigen::LDLT<Mat8> ldlt(S);
    if (ldlt.info() != Eigen::Success) return kInf;
    const FrameVector w = ldlt.solve(z);
    if (d != nullptr) *d = P6 * H.transpose() * w;
    return z.dot(w);
  };
  H8 H;
  for (int r = 0; r < kFramePixels; ++r)
    for (int c = 0; c < 6; ++c) H(r, c) = lin.H(r, idx[c]);
  const double linear = nis(H, lin.z.head<kFramePixels>(), nullptr);
  if (linear <= gate_threshold_8_) return linear;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> prior(P6);
  if (prior.info() != Eigen::Success) return linear;
  const FloorLine line = line_of(a);
  const FrameVector observed = PixelMeasurement::observed(m.observation);
  auto state_at = [&](const Vec6& d) {
    NavState x = predicted;
    x.C_bw = so3_exp(-Vec3(d.head<3>())) * predicted.C_bw;
    x.p_w = predicted.p_w - d.tail<3>();
    return x;
  };
  Vec6 d = Vec6::Zero();
  d(2) = -relinearize_heading_;  // the rows' expansion point (0 unless the INS heading is far off)
  double cost = linear;
  for (int iteration = 0; iteration < 6; ++iteration) {
    const NavState x = state_at(d);
    FrameVector px;
    if (!pixels_.predict(x, line, px) || !pixels_.jacobian_state(x, line, H)) return cost;
    const FrameVector r = px - observed;
    cost = std::min(cost, r.squaredNorm() / var + d.dot(prior.solve(d)));
    Vec6 next;
    if (!std::isfinite(nis(H, r + H * d, &next))) return cost;
    const bool converged = (next - d).norm() < 1e-9;
    d = next;
    if (converged) break;
  }
  FrameVector px;
  if (pixels_.predict(state_at(d), line, px)) {
    cost = std::min(cost, (px - observed).squaredNorm() / var + d.dot(prior.solve(d)));
  }
  return cost;
}

bool FloorPatternPoseModel::form_rows(const SlvMeasurement& m, const NavState& predicted, const Association& a,
                                      double heading_offset, bool horizontal_held, Linearization& out,
                                      Outcome* reason) const {
  const FloorLine line = line_of(a);
  // The pixels are linearised at the prediction, unless the INS heading is far off (an initial heading error):
  // at 20 deg a pixel moves half as far as H predicts, and at 1 deg the second-order part is already ~1 sigma.
  // `heading_offset` is then the frame's SLV heading minus the INS heading (linearize() passes it only beyond
  // kRelinearizeHeading and five of the frame's heading sigmas, else 0), and the expansion point takes it:
  // z = h(x_lin) - observed + H(x_lin) (x_pred - x_lin), the same first-order innovation about a point nearer
  // the truth.
  NavState x_lin = predicted;
  const bool relinearize = heading_offset != 0.0;  // the caller passes 0 unless the INS heading is far off
  if (relinearize) x_lin.C_bw = rot_z(heading_offset) * predicted.C_bw;
  FrameVector predicted_px;
  Eigen::Matrix<double, kFramePixels, 6> H;
  if (!pixels_.predict(x_lin, line, predicted_px) || !pixels_.jacobian_state(x_lin, line, H)) {
    *reason = Outcome::kPredictionFailed;
    return false;
  }
  FrameVector z = predicted_px - PixelMeasurement::observed(m.observation);
  if (relinearize) z += H.leftCols<3>() * so3_log(predicted.C_bw * x_lin.C_bw.transpose());
  out = Linearization{};
  out.row_units = kPixelRowUnits;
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
  return true;
}

void FloorPatternPoseModel::begin_acquiring_if_lost(Timestamp t) {
  if (started_ && state_ != State::kLost) return;
  state_ = State::kAcquiring;
  window_.clear();
  acquiring_since_ = t;
  acquiring_warned_ = false;
  started_ = true;
}

bool FloorPatternPoseModel::pattern_heading(const SlvMeasurement& m, const NavState& predicted, double heading_var,
                                            Association& a, double& heading_offset) {
  if (pattern_.kind == cross_light::FloorPattern::Kind::kGrid) {
    return choose_direction(m, predicted, heading_var, a.C_ow, heading_offset);
  }
  // The heading offset of the nearest-heading segment direction decides where the node ray is cast from.
  double best = kInf;
  for (const cross_light::FloorSegment& seg : pattern_.segments) {
    for (int sign : {1, -1}) {
      const double off = slv_heading_offset(m.R_oc, segment_to_world(sign * seg.dir.x(), sign * seg.dir.y()), predicted);
      if (std::abs(off) < best) {
        best = std::abs(off);
        heading_offset = off;
      }
    }
  }
  return true;
}

bool FloorPatternPoseModel::predict_node(const NavState& predicted, double dpsi, const Vec2& node_px,
                                         NodePrediction& node) const {
  if (!node_on_floor(predicted, dpsi, node_px, node.floor)) return false;
  node_covariance(predicted, dpsi, node_px, node.cov_pixels, node.cov_ins);
  return node.cov_pixels.allFinite();
}

bool FloorPatternPoseModel::associate_grid(const SlvMeasurement& m, const NodePrediction& node, Association& a,
                                           bool& held, Outcome* reason) {
  const double s = pattern_.spacing;
  const Eigen::Vector2d offset = node.floor - s * (node.floor / s).array().round().matrix();
  Hypotheses h;
  if (state_ == State::kTracking) {
    // Two questions: does the prior alone still single out the cell the INS is in (else the association is
    // lost: after an outage, say), and does this frame single out one (else it is skipped as ambiguous, a
    // frame that does not fit the committed cell, and counts towards the gate run)?
    if (!grid_hypotheses(Eigen::Vector2d::Zero(), Eigen::Matrix2d::Zero()).decided) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "the INS horizontal sigma (%.3f m) no longer singles out one cell of the %.3g m grid",
                    std::sqrt(std::max(P_(err::kPos, err::kPos), P_(err::kPos + 1, err::kPos + 1))), s);
      declare_lost(LossCause::kPriorUncertain, m.t, buf);
      *reason = Outcome::kAssociationLost;
      return false;
    }
    h = grid_hypotheses(offset, node.cov_pixels + node.cov_ins);
    if (!h.decided) return misfit(m.t, "ambiguous frame", reason);
    held = false;
  } else {
    WindowFrame f;
    f.t = m.t;
    f.offset = offset;
    f.cov_pixels = node.cov_pixels;
    f.corrections = corrections_;
    Eigen::Vector2d mean;
    Eigen::Matrix2d cov;
    const bool enough = window_mean(f, node.cov_ins, mean, cov);
    h = grid_hypotheses(mean, cov);
    if (enough && h.decided) {
      commit();
      held = false;
    }
  }
  // This frame's node: where the node the INS sees lies once the (hypothesised) INS error is taken off.
  const Eigen::Vector2d node_w = s * ((node.floor - h.e) / s).array().round().matrix();
  a.node_w = Vec3(node_w.x(), node_w.y(), 0.0);
  return true;
}

bool FloorPatternPoseModel::associate_segments(const SlvMeasurement& m, const NavState& predicted, double heading_var,
                                               const NodePrediction& node, Association& a, bool& held,
                                               Outcome* reason) {
  const Hypotheses h = segment_hypotheses(node.floor, node.cov_pixels + node.cov_ins, m, predicted, heading_var, a);
  if (h.best < 0) {
    *reason = Outcome::kNoAssociation;
    return false;
  }
  if (state_ == State::kTracking) {
    if (!h.decided) return misfit(m.t, "ambiguous frame", reason);
    held = false;
  } else {
    // A window of consecutive decided frames (each segment is unique: no modulo to average).
    if (!h.decided) window_.clear();
    else window_.push_back(WindowFrame{m.t, Eigen::Vector2d::Zero(), Eigen::Matrix2d::Identity(), corrections_});
    if (static_cast<int>(window_.size()) >= acquire_frames_) {
      commit();
      held = false;
    }
  }
  return true;
}

bool FloorPatternPoseModel::linearize_relative(const Sample& sample, Timestamp t, const NavState& predicted,
                                               const Association& a, Linearization& out, Outcome* reason) {
  // Acquiring: the rows that do not depend on the cell. Pairs of frames of one track against the clone of the
  // first (relative_pose_clone) also observe the motion, which keeps the horizontal prior from growing while
  // the cell is open; the epoch is counted as acquiring whatever relative_ forms.
  ++counters_.acquiring;
  ++counters_.relative;
  warn_if_acquiring_long(t);
  last_relative_ = true;
  relative_chain_ = true;
  // The grid's direction is decided even while the cell is not: the pairs then keep the absolute heading.
  relative_.set_known_direction(pattern_.kind == cross_light::FloorPattern::Kind::kGrid, line_of(a).psi);
  *reason = relative_.linearize(sample, predicted, out);
  return *reason == Outcome::kOk;
}

bool FloorPatternPoseModel::check_tracking_frame(const SlvMeasurement& m, const NavState& predicted,
                                                 const Association& a, Linearization& out, Outcome* reason) {
  if (!have_prior_) return true;
  // The association's own validation: the 8 rows' innovation against the prior, before the filter sees them.
  const double nis = association_cost(m, predicted, a, out);
  if (!(nis <= gate_threshold_8_)) {
    ++counters_.gated;
    out = Linearization{};
    char buf[64];
    std::snprintf(buf, sizeof buf, "NIS %.3g on 8 rows", nis);
    return misfit(m.t, buf, reason);
  }
  gate_run_ = 0;
  nis_window_.push_back(nis);
  if (static_cast<int>(nis_window_.size()) > loss_window_) nis_window_.pop_front();
  if (static_cast<int>(nis_window_.size()) < loss_window_) return true;
  double sum = 0.0;
  for (double v : nis_window_) sum += v;
  if (!(sum > window_threshold_)) return true;
  char buf[160];
  std::snprintf(buf, sizeof buf, "the last %d frames' NIS sum %.4g exceeds its chi-square bound %.4g", loss_window_,
                sum, window_threshold_);
  declare_lost(LossCause::kInnovationWindow, m.t, buf);
  *reason = Outcome::kAssociationLost;
  out = Linearization{};
  return false;
}

Outcome FloorPatternPoseModel::linearize(const Sample& sample, const NavState& predicted, Linearization& out) {
  Outcome why = Outcome::kOk;
  return form(sample, predicted, out, &why) ? Outcome::kOk : why;
}

bool FloorPatternPoseModel::form(const Sample& sample, const NavState& predicted, Linearization& out,
                                 Outcome* reason) {
  last_formed_ = false;
  last_relative_ = false;
  last_predicted_p_ = predicted.p_w;
  const SlvMeasurement* m = std::get_if<SlvMeasurement>(&sample);
  if (m == nullptr) {
    *reason = Outcome::kWrongSample;
    return false;
  }
  if (!m->has_observation) {
    *reason = Outcome::kNoPixels;
    return false;
  }
  begin_acquiring_if_lost(m->t);
  const double slv_sigma = slv_heading_sigma(predicted.p_w.z());
  const double heading_var =
      slv_sigma * slv_sigma + (have_prior_ ? std::max(P_(err::kAtt + 2, err::kAtt + 2), 0.0) : 0.0);
  Association a;
  double heading_offset = 0.0;
  if (!pattern_heading(*m, predicted, heading_var, a, heading_offset)) {
    ++counters_.direction_ambiguous;
    *reason = Outcome::kDirectionAmbiguous;
    return false;
  }
  // The frame's SLV heading becomes the expansion point only when it differs from the INS heading by more than
  // kRelinearizeHeading and by more than five of its own sigmas (a noisy high frame must not turn a good INS).
  const bool heading_far_off = std::abs(heading_offset) > std::max(kRelinearizeHeading, 5.0 * slv_sigma);
  relinearize_heading_ = heading_far_off ? heading_offset : 0.0;
  NodePrediction node;
  if (!predict_node(predicted, relinearize_heading_, m->observation.origin_px, node)) {
    *reason = Outcome::kPredictionFailed;
    return false;
  }
  bool held = true;
  const bool associated = pattern_.kind == cross_light::FloorPattern::Kind::kGrid
                              ? associate_grid(*m, node, a, held, reason)
                              : associate_segments(*m, predicted, heading_var, node, a, held, reason);
  if (!associated) return false;
  last_association_ = a;
  if (held && relinearize_heading_ == 0.0) return linearize_relative(sample, m->t, predicted, a, out, reason);
  if (held) {  // the INS heading is far off: this frame's own rows about its SLV heading
    ++counters_.acquiring;
    warn_if_acquiring_long(m->t);
  }
  if (relative_chain_) {
    // The relative chain ends with the commit (or a frame of the model's own); a later frame starts a new one.
    relative_.start(relative_context_);
    relative_chain_ = false;
  }
  if (!form_rows(*m, predicted, a, relinearize_heading_, held, out, reason)) return false;
  if (state_ == State::kTracking) {
    if (!check_tracking_frame(*m, predicted, a, out, reason)) return false;
    ++counters_.tracking;
  }
  last_formed_ = true;
  *reason = Outcome::kOk;
  return true;
}

void FloorPatternPoseModel::warn_if_acquiring_long(Timestamp t) {
  if (acquiring_warned_ || t - acquiring_since_ <= 10 * kNanosPerSecond || reporter_ == nullptr) return;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "no floor cell acquired for 10 s since t = %.2f s: the INS horizontal sigma (%.3f m) does not single "
                "out one cell of the pattern; only cell-independent rows (tilt, height, relative motion) are used",
                to_seconds(acquiring_since_),
                have_prior_ ? std::sqrt(std::max(P_(err::kPos, err::kPos), P_(err::kPos + 1, err::kPos + 1))) : 0.0);
  reporter_->warn(buf);
  acquiring_warned_ = true;
}

void FloorPatternPoseModel::on_corrected(const Sample& sample, const NavState& corrected,
                                         const UpdateResult& result) {
  if (last_relative_) relative_.on_corrected(sample, corrected, result);
  corrections_ += (corrected.p_w - last_predicted_p_).head<2>();
  last_predicted_p_ = corrected.p_w;
  if (!last_formed_) return;
  if (!result.accepted && result.outcome == Outcome::kGate) ++counters_.filter_gated;
  last_formed_ = false;
}

void FloorPatternPoseModel::stop() {
  if (reporter_ == nullptr) return;
  reporter_->count("association_frames_acquiring", counters_.acquiring);
  reporter_->count("association_frames_tracking", counters_.tracking);
  reporter_->count("association_commits", counters_.commits);
  for (LossCause c : {LossCause::kGateRun, LossCause::kInnovationWindow, LossCause::kPriorUncertain}) {
    reporter_->count(std::string("association_lost_") + loss_name(c), counters_.lost[static_cast<int>(c)]);
  }
  reporter_->count("association_gated", counters_.gated);
  reporter_->count("association_misfits", counters_.misfits);
  reporter_->count("association_filter_gated", counters_.filter_gated);
  reporter_->count("association_direction_ambiguous", counters_.direction_ambiguous);
  reporter_->count("association_windows_restarted", counters_.inconsistent_windows);
  reporter_->count("association_frames_relative", counters_.relative);
}

}  // namespace slvnav::slv_models
