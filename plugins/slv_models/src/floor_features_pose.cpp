// floor_features_pose: every grid feature of a frame, associated from the INS prior, fitted in pixel space (see
// floor_features_pose.hpp).
#include <slvnav_slv_models/floor_features_pose.hpp>

#include <slvnav/chi_square.hpp>
#include <slvnav/nav_math.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdio>
#include <string>

namespace slvnav::slv_models {
namespace {

constexpr double kTwoPi = 2.0 * kPi;
constexpr double kSigmaRange = 5.0;  // hypotheses out to this many prior sigmas
constexpr int kFitIterations = 8;
// A prior wider than this many cells each way (5 sigma > 10 cells) cannot single one out by any commit ratio
// worth the name: its hypotheses are not listed.
constexpr int kMaxCellsPerAxis = 11;
const double kMinCrossingSine = std::sin(15.0 * kDegToRad);
constexpr double kFdStep = 1e-7;     // rad / m, forward differences

double wrap_to_cell(double v, double s) { return v - s * std::round(v / s); }

/// Per axis, the circular mean modulo s, in [-s/2, s/2), of the floor points' coordinates.
Vec2 circular_mean(const std::vector<FloorFeaturesPoseModel::FloorNode>& nodes, double s) {
  Vec2 c = Vec2::Zero(), si = Vec2::Zero();
  for (const auto& n : nodes) {
    for (int axis = 0; axis < 2; ++axis) {
      c[axis] += std::cos(kTwoPi * n.floor[axis] / s);
      si[axis] += std::sin(kTwoPi * n.floor[axis] / s);
    }
  }
  return Vec2(s * std::atan2(si.x(), c.x()) / kTwoPi, s * std::atan2(si.y(), c.y()) / kTwoPi);
}

std::string time_text(Timestamp t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.2f s", to_seconds(t));
  return buf;
}

}  // namespace

Status FloorFeaturesPoseModel::configure(const Params& params) {
  const cross_light::SensorSettings settings = cross_light::sensor_settings_from_params(params);
  if (Status st = cross_light::build_sensor(settings, sensor_); !st) return st;
  spacing_ = params.real("grid_spacing");
  const double a = params.real("pixel_noise");
  pixel_variance_ = a * a / 3.0;
  use_crossings_ = params.boolean("use_crossings");
  use_centre_ = params.boolean("use_centre");
  min_nodes_ = static_cast<int>(params.integer("min_nodes"));
  commit_ratio_ = params.real("commit_ratio");
  acquire_frames_ = static_cast<int>(params.integer("acquire_frames"));
  gate_probability_ = params.real("association_gate_probability");
  loss_gate_run_ = static_cast<int>(params.integer("loss_gate_run"));
  return Status::ok();
}

Status FloorFeaturesPoseModel::start(const RunContext& context) {
  reporter_ = context.reporter;
  have_prior_ = false;
  state_ = State::kAcquiring;
  agreeing_ = 0;
  misfit_run_ = 0;
  formed_ = false;
  counters_ = Counters{};
  flushed_ = false;
  return Status::ok();
}

void FloorFeaturesPoseModel::prior_covariance(const ErrorMatrix& P) {
  prior_ = P;
  have_prior_ = true;
}

bool FloorFeaturesPoseModel::predict(const Feature& f, const cross_light::CameraPose& cam, Vec2& px) const {
  Vec3 X_w = Vec3::Zero();
  switch (f.kind) {
    case Feature::Kind::kNode: X_w = Vec3(f.node.x(), f.node.y(), 0.0); break;
    case Feature::Kind::kCrossing: {
      // The light plane n_c . X_c + d = 0 in world: n_w . (X_w - p_c) + d = 0, with z_w = 0 and X_w[axis] = value.
      const Vec3 n_w = cam.C_cw * sensor_.plane[f.laser].n;
      const int other = 1 - f.axis;
      if (std::abs(n_w[other]) < 1e-12) return false;
      X_w[f.axis] = f.value;
      X_w[other] = cam.p_w[other] -
                   (n_w[f.axis] * (f.value - cam.p_w[f.axis]) - n_w.z() * cam.p_w.z() + sensor_.plane[f.laser].d) /
                       n_w[other];
      break;
    }
    case Feature::Kind::kCentre: {
      const Vec3 a_w = cam.C_cw * sensor_.axis_c;
      const Vec3 L_w = cam.p_w + cam.C_cw * sensor_.axis_point_c;
      if (!cross_light::floor_point(L_w, a_w, X_w)) return false;
      break;
    }
  }
  const Vec3 X_c = cam.C_cw.transpose() * (X_w - cam.p_w);
  if (!(X_c.z() > 1e-6)) return false;
  px = cross_light::project(sensor_.camera, X_c);
  return true;
}

bool FloorFeaturesPoseModel::fit_pose(const std::vector<Feature>& features, const NavState& x, Fit& fit) const {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  // The camera pose of the body pose x with the error-state increment d applied (C = Exp(phi) C_bw, p = p_w + dP).
  const auto camera_at = [&](const Vec6& d) {
    return cross_light::camera_pose_from_body(sensor_, so3_exp(d.head<3>()) * x.C_bw, x.p_w + d.tail<3>());
  };
  const int n = static_cast<int>(features.size());
  if (2 * n < 6) return false;
  std::vector<Vec2>& h0 = predicted_;
  std::vector<Eigen::Matrix<double, 2, 6>>& J = jacobians_;
  h0.resize(features.size());
  J.resize(features.size());
  Vec6 delta = Vec6::Zero();
  Mat6 Lambda;
  double chi2 = 0.0;
  for (int iter = 0; iter < kFitIterations; ++iter) {
    // One camera pose per evaluation point, every feature predicted from it; forward differences (the step's
    // truncation error, ~1e-7 relative, is far below what the covariance needs).
    const cross_light::CameraPose cam = camera_at(delta);
    for (int i = 0; i < n; ++i)
      if (!predict(features[static_cast<std::size_t>(i)], cam, h0[static_cast<std::size_t>(i)])) return false;
    for (int k = 0; k < 6; ++k) {
      Vec6 dp = delta;
      dp[k] += kFdStep;
      const cross_light::CameraPose cam_k = camera_at(dp);
      for (int i = 0; i < n; ++i) {
        Vec2 hk;
        if (!predict(features[static_cast<std::size_t>(i)], cam_k, hk)) return false;
        J[static_cast<std::size_t>(i)].col(k) = (hk - h0[static_cast<std::size_t>(i)]) / kFdStep;
      }
    }
    Lambda.setZero();
    Vec6 b = Vec6::Zero();
    chi2 = 0.0;
    for (int i = 0; i < n; ++i) {
      const auto& Ji = J[static_cast<std::size_t>(i)];
      const Vec2 r = features[static_cast<std::size_t>(i)].px - h0[static_cast<std::size_t>(i)];  // what delta must explain
      Lambda.noalias() += Ji.transpose() * Ji;
      b.noalias() += Ji.transpose() * r;
      chi2 += r.squaredNorm();
    }
    Lambda /= pixel_variance_;
    b /= pixel_variance_;
    chi2 /= pixel_variance_;
    const Eigen::LDLT<Mat6> ldlt(Lambda);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return false;
    const Vec6 step = ldlt.solve(b);
    if (!step.allFinite()) return false;
    delta += step;
    // Converged: the step is negligible, so chi2 (at the point before it) is the residual's.
    if (step.head<3>().norm() < 1e-9 && step.tail<3>().norm() < 1e-8) break;
    if (iter == kFitIterations - 1) return false;
  }
  const Mat6 cov = Lambda.inverse();
  if (!cov.allFinite()) return false;
  fit.delta = delta;
  fit.covariance = 0.5 * (cov + cov.transpose());
  fit.residual_chi2 = chi2;
  fit.residual_dof = 2 * n - 6;
  return true;
}

Outcome FloorFeaturesPoseModel::project_nodes(const FloorFeatures& ff, const cross_light::CameraPose& cam) {
  floor_nodes_.clear();
  for (const Vec2& px : ff.nodes_px) {
    Vec3 q;
    if (cross_light::pixel_floor_point(sensor_.camera, cam.C_cw, cam.p_w, px, q)) floor_nodes_.push_back({px, q.head<2>()});
  }
  if (static_cast<int>(floor_nodes_.size()) < min_nodes_) {
    ++counters_.too_few_nodes;
    return Outcome::kTooFewNodes;
  }
  const double sigma_psi = have_prior_ ? std::sqrt(std::max(prior_(err::kAtt + 2, err::kAtt + 2), 0.0)) : 0.0;
  double reach = 0.0;
  for (const FloorNode& n : floor_nodes_) reach = std::max(reach, (n.floor - cam.p_w.head<2>()).norm());
  if (3.0 * sigma_psi * reach > 0.25 * spacing_) {
    ++counters_.heading_uncertain;
    return Outcome::kHeadingUncertain;
  }
  return Outcome::kOk;
}

bool FloorFeaturesPoseModel::choose_cell(const cross_light::CameraPose& cam, Vec2& best_e) const {
  const double s = spacing_;
  const Vec2 m = circular_mean(floor_nodes_, s);
  // Hypotheses e = m + s (a, b), scored by the prior N(0, P_hh + Sigma_m). Sigma_m: the INS tilt and height
  // uncertainty moving every floor point together (height x tilt sigma, per axis) plus the pixel noise averaged.
  const Eigen::Matrix2d P_hh = have_prior_ ? Eigen::Matrix2d(prior_.block<2, 2>(err::kPos, err::kPos))
                                           : Eigen::Matrix2d::Zero();
  const double h = cam.p_w.z();
  const double tilt_var = have_prior_ ? std::max(prior_(err::kAtt, err::kAtt), prior_(err::kAtt + 1, err::kAtt + 1))
                                      : 0.0;
  const double pix_floor = h / sensor_.camera.fx;
  const double sigma_m2 =
      h * h * tilt_var + pix_floor * pix_floor * pixel_variance_ / static_cast<double>(floor_nodes_.size());
  const Eigen::Matrix2d S = P_hh + sigma_m2 * Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d S_inv = S.inverse();
  best_e = m;
  if (!have_prior_ || !S_inv.allFinite()) return true;  // no prior: the nearest cell
  const int ka = static_cast<int>(std::ceil(kSigmaRange * std::sqrt(S(0, 0)) / s)) + 1;
  const int kb = static_cast<int>(std::ceil(kSigmaRange * std::sqrt(S(1, 1)) / s)) + 1;
  // A prior spanning so many cells that none can win by commit_ratio: undecided, unlisted.
  if (ka > kMaxCellsPerAxis || kb > kMaxCellsPerAxis) return false;
  double best_w = -1.0, total_w = 0.0;
  for (int a = -ka; a <= ka; ++a) {
    for (int b = -kb; b <= kb; ++b) {
      const Vec2 e = m + s * Vec2(a, b);
      const double wgt = std::exp(-0.5 * e.dot(S_inv * e));
      total_w += wgt;
      if (wgt > best_w) {
        best_w = wgt;
        best_e = e;
      }
    }
  }
  return best_w > 0.0 && (total_w - best_w) * commit_ratio_ <= best_w;
}

void FloorFeaturesPoseModel::label_features(const FloorFeatures& ff, const cross_light::CameraPose& cam,
                                            const Vec2& e) {
  const double s = spacing_;
  features_.clear();
  for (const FloorNode& n : floor_nodes_) {
    Feature f;
    f.kind = Feature::Kind::kNode;
    f.px = n.px;
    f.node = s * ((n.floor - e) / s).array().round().matrix();
    features_.push_back(f);
  }
  fit_.nodes = static_cast<int>(features_.size());
  fit_.crossings = 0;
  fit_.centre = 0;
  if (use_crossings_) {
    for (const FloorFeatures::Crossing& c : ff.crossings) {
      // The crossing's floor point from its camera ray, as for the nodes: the laser plane's triangulation would be
      // off by Z^2 / (f b) per pixel along the laser line (0.3 m at 10 m), enough to pick the wrong grid line.
      Vec3 floor_point;
      if (!cross_light::pixel_floor_point(sensor_.camera, cam.C_cw, cam.p_w, c.px, floor_point)) continue;
      const Vec2 q = floor_point.head<2>() - e;
      const double dx = std::abs(wrap_to_cell(q.x(), s)), dy = std::abs(wrap_to_cell(q.y(), s));
      if (std::min(dx, dy) > 0.1 * s || std::max(dx, dy) < 0.25 * s) continue;  // on no line, or near a node
      const int axis = dx < dy ? 0 : 1;
      // A laser line nearly along its grid line meets it far off and ill-conditioned: keep crossings at >= 15 deg.
      // The laser's trace on the floor is n_w x z_w; the grid line x_w = const (axis 0) runs along y_w.
      const Vec3 n_w = cam.C_cw * sensor_.plane[c.laser].n;
      const Vec2 trace = Vec2(n_w.y(), -n_w.x()).normalized();
      if (!(std::abs(trace[axis]) > kMinCrossingSine)) continue;
      Feature f;
      f.kind = Feature::Kind::kCrossing;
      f.px = c.px;
      f.laser = c.laser;
      f.axis = axis;
      f.value = s * std::round(q[f.axis] / s);
      features_.push_back(f);
      ++fit_.crossings;
    }
  }
  if (use_centre_ && ff.has_centre) {
    Feature f;
    f.kind = Feature::Kind::kCentre;
    f.px = ff.centre_px;
    features_.push_back(f);
    fit_.centre = 1;
  }
}

Outcome FloorFeaturesPoseModel::associate(Timestamp t, bool decided, bool fits) {
  if (state_ == State::kTracking) {
    if (!decided) {
      declare_lost(t, "prior_uncertain");
      ++counters_.lost_prior;
      return Outcome::kAssociationLost;
    }
    if (!fits) {
      ++counters_.misfits;
      if (++misfit_run_ < loss_gate_run_) return Outcome::kAssociationMisfit;
      declare_lost(t, "gate_run");
      ++counters_.lost_gate_run;
      return Outcome::kAssociationLost;
    }
    return Outcome::kOk;
  }
  if (!fits) {
    agreeing_ = 0;
    ++counters_.misfits;
    return Outcome::kAssociationMisfit;
  }
  agreeing_ = decided ? agreeing_ + 1 : 0;
  if (agreeing_ >= acquire_frames_) {
    state_ = State::kTracking;
    misfit_run_ = 0;
    ++counters_.commits;
  } else if (!decided) {
    ++counters_.undecided;
  }
  return Outcome::kOk;
}

void FloorFeaturesPoseModel::write_rows(Linearization& out) const {
  // z = predicted - measured = -delta, H = I on the pose components, R = the fit's covariance. While acquiring
  // only attitude and height (the cell shift moves dP_E, dP_N alone).
  const bool full = state_ == State::kTracking;
  static constexpr int kFull[6] = {err::kAtt, err::kAtt + 1, err::kAtt + 2, err::kPos, err::kPos + 1, err::kPos + 2};
  static constexpr int kTiltHeight[4] = {0, 1, 2, 5};
  static constexpr const char* kFullUnits[6] = {"rad", "rad", "rad", "m", "m", "m"};
  static constexpr const char* kTiltHeightUnits[4] = {"rad", "rad", "rad", "m"};
  const int dim = full ? 6 : 4;
  out.dim = dim;
  out.row_units = full ? kFullUnits : kTiltHeightUnits;
  for (int r = 0; r < dim; ++r) {
    const int i = full ? r : kTiltHeight[r];
    out.z[r] = -fit_.delta[i];
    out.H(r, kFull[i]) = 1.0;
    for (int c = 0; c < dim; ++c) out.R(r, c) = fit_.covariance(i, full ? c : kTiltHeight[c]);
  }
}

Outcome FloorFeaturesPoseModel::linearize(const Sample& sample, const NavState& predicted, Linearization& out) {
  formed_ = false;
  const FloorFeatures* ff = std::get_if<FloorFeatures>(&sample);
  if (ff == nullptr) return Outcome::kWrongSample;
  if (state_ == State::kLost) state_ = State::kAcquiring;
  (state_ == State::kTracking ? counters_.tracking : counters_.acquiring)++;
  const cross_light::CameraPose cam = cross_light::camera_pose_from_body(sensor_, predicted.C_bw, predicted.p_w);

  // 1. The nodes on the floor as the INS sees them, and the cell offset they share.
  if (const Outcome o = project_nodes(*ff, cam); o != Outcome::kOk) return o;
  const bool decided = choose_cell(cam, fit_.offset);
  // 2. Labels: nodes by the grid node of n_k - e; crossings by the grid line through their floor point minus e.
  label_features(*ff, cam, fit_.offset);
  // 3. The frame's own pose fit, and the check of its labels.
  if (!fit_pose(features_, predicted, fit_)) {
    ++counters_.fit_failed;
    return Outcome::kFitFailed;
  }
  const bool fits = gate_probability_ >= 1.0 || fit_.residual_dof <= 0 ||
                    fit_.residual_chi2 <= chi_square_quantile(fit_.residual_dof, gate_probability_);
  if (const Outcome o = associate(ff->t, decided, fits); o != Outcome::kOk) return o;
  // 4. The rows.
  write_rows(out);
  counters_.nodes += fit_.nodes;
  counters_.crossings += fit_.crossings;
  counters_.centres += fit_.centre;
  formed_ = true;
  return Outcome::kOk;
}

void FloorFeaturesPoseModel::declare_lost(Timestamp t, const char* cause) {
  state_ = State::kLost;
  agreeing_ = 0;
  misfit_run_ = 0;
  if (reporter_ != nullptr) {
    reporter_->warn("floor grid association lost at t = " + time_text(t) + " (" + cause +
                    (std::string(cause) == "prior_uncertain"
                         ? "): the INS horizontal uncertainty no longer singles out one grid cell; re-acquiring"
                         : "): the frames' features stopped fitting one grid cell; re-acquiring"));
  }
}

void FloorFeaturesPoseModel::on_corrected(const Sample& sample, const NavState& corrected,
                                          const UpdateResult& result) {
  (void)sample;
  (void)corrected;
  if (!formed_) return;
  if (result.accepted) {
    if (state_ == State::kTracking) misfit_run_ = 0;
    return;
  }
  ++counters_.filter_gated;
  if (state_ == State::kTracking && ++misfit_run_ >= loss_gate_run_) {
    declare_lost(time_of(sample), "gate_run");
    ++counters_.lost_gate_run;
  }
}

const char* FloorFeaturesPoseModel::state_label() const {
  switch (state_) {
    case State::kAcquiring: return "acquiring";
    case State::kTracking: return "tracking";
    case State::kLost: return "lost";
  }
  return "";
}

void FloorFeaturesPoseModel::stop() {
  if (flushed_ || reporter_ == nullptr) return;
  flushed_ = true;
  const std::pair<const char*, std::int64_t> counts[] = {
      {"association_frames_acquiring", counters_.acquiring},
      {"association_frames_tracking", counters_.tracking},
      {"association_commits", counters_.commits},
      {"association_lost_prior_uncertain", counters_.lost_prior},
      {"association_lost_gate_run", counters_.lost_gate_run},
      {"association_misfits", counters_.misfits},
      {"association_filter_gated", counters_.filter_gated},
      {"association_undecided", counters_.undecided},
      {"frames_heading_uncertain", counters_.heading_uncertain},
      {"frames_too_few_nodes", counters_.too_few_nodes},
      {"frames_fit_failed", counters_.fit_failed},
      {"features_nodes", counters_.nodes},
      {"features_crossings", counters_.crossings},
      {"features_centres", counters_.centres},
  };
  for (const auto& [name, n] : counts) reporter_->count(name, n);
}

}  // namespace slvnav::slv_models
