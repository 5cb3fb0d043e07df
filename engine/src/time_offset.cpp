#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/time_offset.hpp>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

namespace slvnav::engine {

namespace {

constexpr std::size_t kMinIntervals = 20;   // below this neither the fit nor the variance means anything
constexpr double kImuGapFactor = 2.5;       // an IMU step above this many median steps is a gap
constexpr double kDropoutFactor = 1.5;      // a pose interval above this times its nominal length is a dropout
constexpr double kOutlierFactor = 5.0;      // residual norms beyond this many times the median are glitches
constexpr double kGoldenTolerance_s = 1e-7;  // far below any offset that matters (0.1 us)

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// The gyro as a continuous signal: linear between samples, with its exact running integral (quadratic between
/// samples), so that a window's mean rate is a smooth function of the window's shift.
class GyroSignal {
 public:
  GyroSignal(const std::vector<ImuSample>& imu, Timestamp t_ref) {
    t_.reserve(imu.size());
    w_.reserve(imu.size());
    G_.reserve(imu.size());
    for (const ImuSample& s : imu) {
      t_.push_back(to_seconds(s.t - t_ref));
      w_.push_back(s.gyro);
    }
    G_.push_back(Vec3::Zero());
    for (std::size_t i = 1; i < t_.size(); ++i)
      G_.push_back(G_[i - 1] + 0.5 * (w_[i - 1] + w_[i]) * (t_[i] - t_[i - 1]));  // exact for a linear rate
    mean_step_ = t_.size() > 1 ? (t_.back() - t_.front()) / static_cast<double>(t_.size() - 1) : 1.0;
  }
  double begin() const { return t_.front(); }
  double end() const { return t_.back(); }
  const std::vector<double>& times() const { return t_; }

  /// Integral of the gyro from the first sample to t (rad), and the rate at t (rad/s); t inside [begin, end].
  void at(double t, Vec3& integral, Vec3& rate) const {
    // The sample before t: guessed from the mean step (an IMU is nearly uniform), then walked to; this is the
    // estimator's inner loop, and a binary search over the whole log costs most of its time.
    const std::size_t last = t_.size() - 2;
    const double guess = std::floor((t - t_.front()) / mean_step_);
    std::size_t i = guess <= 0.0 ? 0 : std::min(static_cast<std::size_t>(guess), last);
    while (i > 0 && t_[i] > t) --i;
    while (i < last && t_[i + 1] <= t) ++i;
    const double h = t_[i + 1] - t_[i];
    const double s = t - t_[i];
    const Vec3 slope = (w_[i + 1] - w_[i]) / h;
    rate = w_[i] + slope * s;
    integral = G_[i] + w_[i] * s + 0.5 * slope * s * s;
  }

 private:
  std::vector<double> t_;
  std::vector<Vec3> w_;
  std::vector<Vec3> G_;
  double mean_step_ = 1.0;
};

struct Interval {
  double ta = 0.0, tb = 0.0;  ///< pose times, s after the reference time
  Vec3 w_pose = Vec3::Zero();  ///< mean body rate from the attitudes, rad/s
};

/// The fit at one d: R, c, the cost and (on request) the residuals and their derivatives.
struct Fit {
  double cost = 0.0;
  Mat3 R = Mat3::Identity();
  Vec3 c = Vec3::Zero();
};

class Problem {
 public:
  Problem(const GyroSignal& gyro, std::vector<Interval> intervals, bool fit_rotation)
      : gyro_(gyro), iv_(std::move(intervals)), fit_rotation_(fit_rotation) {}

  std::size_t size() const { return iv_.size(); }
  const std::vector<Interval>& intervals() const { return iv_; }

  /// Mean gyro rate over interval j shifted by d, and its derivative with respect to d.
  void gyro_window(std::size_t j, double d, Vec3& g, Vec3* dg) const {
    const Interval& v = iv_[j];
    Vec3 Ga, Gb, wa, wb;
    gyro_.at(v.ta - d, Ga, wa);
    gyro_.at(v.tb - d, Gb, wb);
    const double len = v.tb - v.ta;
    g = (Gb - Ga) / len;
    if (dg != nullptr) *dg = -(wb - wa) / len;
  }

  Fit fit(double d) const {
    const std::size_t n = iv_.size();
    Vec3 mean_g = Vec3::Zero(), mean_p = Vec3::Zero();
    scratch_.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      gyro_window(j, d, scratch_[j], nullptr);
      mean_g += scratch_[j];
      mean_p += iv_[j].w_pose;
    }
    mean_g /= static_cast<double>(n);
    mean_p /= static_cast<double>(n);
    Mat3 M = Mat3::Zero();  // sum of b a^T, a = g - mean_g (gyro), b = w_p - mean_p (pose)
    double A = 0.0, B = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3 a = scratch_[j] - mean_g;
      const Vec3 b = iv_[j].w_pose - mean_p;
      M += b * a.transpose();
      A += a.squaredNorm();
      B += b.squaredNorm();
    }
    Fit f;
    if (fit_rotation_) {
      // Kabsch: the rotation R maximising sum b . R a, with det +1.
      const Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Mat3 D = Mat3::Identity();
      D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
      f.R = svd.matrixU() * D * svd.matrixV().transpose();
    }
    f.cost = std::max(0.0, A + B - 2.0 * (f.R * M.transpose()).trace());
    f.c = mean_p - f.R * mean_g;
    return f;
  }

  double cost(double d) const { return fit(d).cost; }

  /// Residuals r_j = w_p - R g - c at d, and their derivatives u_j = dr_j/dd centred (c absorbs the mean).
  void residuals(double d, const Fit& f, std::vector<Vec3>& r, std::vector<Vec3>& u) const {
    const std::size_t n = iv_.size();
    r.resize(n);
    u.resize(n);
    Vec3 mean_u = Vec3::Zero();
    for (std::size_t j = 0; j < n; ++j) {
      Vec3 g, dg;
      gyro_window(j, d, g, &dg);
      r[j] = iv_[j].w_pose - f.R * g - f.c;
      u[j] = -(f.R * dg);
      mean_u += u[j];
    }
    mean_u /= static_cast<double>(n);
    for (Vec3& x : u) x -= mean_u;
  }

  /// Keeps the intervals whose keep[j] is true.
  Problem subset(const std::vector<bool>& keep) const {
    std::vector<Interval> kept;
    for (std::size_t j = 0; j < iv_.size(); ++j)
      if (keep[j]) kept.push_back(iv_[j]);
    return Problem(gyro_, std::move(kept), fit_rotation_);
  }

 private:
  const GyroSignal& gyro_;
  std::vector<Interval> iv_;
  bool fit_rotation_;
  mutable std::vector<Vec3> scratch_;
};

/// Grid search then golden section; returns d_hat and whether it lies at the range's edge.
double minimise(const Problem& p, double range, double step, bool& at_edge,
                std::vector<std::pair<double, double>>* curve) {
  const int half = static_cast<int>(std::ceil(range / step));
  std::vector<double> J(static_cast<std::size_t>(2 * half + 1));
  int best = 0;
  for (int k = -half; k <= half; ++k) {
    const double d = std::clamp(k * step, -range, range);
    J[static_cast<std::size_t>(k + half)] = p.cost(d);
    if (J[static_cast<std::size_t>(k + half)] < J[static_cast<std::size_t>(best)]) best = k + half;
  }
  at_edge = best == 0 || best == 2 * half;
  double lo = std::clamp((best - half - 1) * step, -range, range);
  double hi = std::clamp((best - half + 1) * step, -range, range);
  // Golden section on [lo, hi]: J is smooth there (C1: the gyro's integral is C1 in the shift).
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = p.cost(x1), f2 = p.cost(x2);
  while (hi - lo > kGoldenTolerance_s) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1;
      x1 = hi - g * (hi - lo);
      f1 = p.cost(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2;
      x2 = lo + g * (hi - lo);
      f2 = p.cost(x2);
    }
  }
  const double d_hat = 0.5 * (lo + hi);
  if (curve != nullptr) {
    const double J_hat = std::max(p.cost(d_hat), std::numeric_limits<double>::min());
    curve->clear();
    for (int k = -half; k <= half; ++k)
      curve->emplace_back(std::clamp(k * step, -range, range), J[static_cast<std::size_t>(k + half)] / J_hat);
  }
  return d_hat;
}

/// The whole estimate on one set of intervals: search, outlier rejection, search again, sandwich variance.
TimeOffsetEstimate estimate(const Problem& all, const TimeOffsetOptions& o, double step,
                            std::vector<std::pair<double, double>>* curve) {
  TimeOffsetEstimate e;
  bool edge = false;
  double d = minimise(all, o.range_s, step, edge, curve);
  std::vector<Vec3> r, u;
  Fit f = all.fit(d);
  all.residuals(d, f, r, u);
  // Glitches: a residual norm above five times the median norm (for Gaussian residuals the median norm is 1.54
  // sigma per axis, so this is about 7.7 sigma: a chi-square of 59 on 3 dof, never reached by noise).
  std::vector<double> norms(r.size());
  for (std::size_t j = 0; j < r.size(); ++j) norms[j] = r[j].norm();
  const double threshold = kOutlierFactor * median(norms);
  std::vector<bool> keep(r.size(), true);
  std::size_t dropped = 0;
  for (std::size_t j = 0; j < r.size(); ++j)
    if (norms[j] > threshold) keep[j] = false, ++dropped;
  const Problem p = dropped > 0 ? all.subset(keep) : all;
  if (p.size() < kMinIntervals)
    throw RuntimeError("time offset: only " + std::to_string(p.size()) + " intervals are left after dropping " +
                       std::to_string(dropped) + " outliers (at least " + std::to_string(kMinIntervals) +
                       " are needed)");
  if (dropped > 0) d = minimise(p, o.range_s, step, edge, curve);
  f = p.fit(d);
  p.residuals(d, f, r, u);

  const std::size_t n = p.size();
  double H = 0.0, rss = 0.0;
  std::vector<double> s(n);
  for (std::size_t j = 0; j < n; ++j) {
    H += u[j].squaredNorm();
    rss += r[j].squaredNorm();
    s[j] = r[j].dot(u[j]);
  }
  if (!(H > 0.0))
    throw RuntimeError("time offset: the gyro's rate does not change over the data (no angular acceleration), so "
                       "no shift of the IMU changes the fit: the offset cannot be observed");
  // Newey-West with Bartlett weights; bandwidth from Andrews' (1991) AR(1) plug-in rule.
  auto autocov = [&](std::size_t lag) {
    double acc = 0.0;
    for (std::size_t j = lag; j < n; ++j) acc += s[j] * s[j - lag];
    return acc;
  };
  const double g0 = autocov(0);
  const double rho = g0 > 0.0 ? std::clamp(autocov(1) / g0, -0.97, 0.97) : 0.0;
  const double alpha = 4.0 * rho * rho / ((1.0 - rho) * (1.0 - rho) * (1.0 + rho) * (1.0 + rho));
  const int L = static_cast<int>(std::min<double>(std::floor(1.1447 * std::cbrt(alpha * static_cast<double>(n))),
                                                  static_cast<double>(n / 4)));
  double S = g0;
  for (int l = 1; l <= L; ++l)
    S += 2.0 * (1.0 - static_cast<double>(l) / (L + 1.0)) * autocov(static_cast<std::size_t>(l));
  S = std::max(S, 0.0);
  const std::size_t dof = 3 * n > 7 ? 3 * n - 7 : 1;  // d, R (3) and c (3) fitted

  Vec3 mean_p = Vec3::Zero();
  for (const Interval& v : p.intervals()) mean_p += v.w_pose;
  mean_p /= static_cast<double>(n);
  double signal = 0.0;
  for (const Interval& v : p.intervals()) signal += (v.w_pose - mean_p).squaredNorm();

  e.offset_s = d;
  e.sigma_s = std::sqrt(S) / H;
  e.sigma_white_s = std::sqrt(rss / static_cast<double>(dof) / H);
  e.bandwidth = L;
  e.intervals = n;
  e.outliers = dropped;
  e.t_begin_s = p.intervals().front().ta;
  e.t_end_s = p.intervals().back().tb;
  e.residual_rms_rad_s = std::sqrt(rss / static_cast<double>(3 * n));
  e.signal_rms_rad_s = std::sqrt(signal / static_cast<double>(3 * n));
  e.rotation_deg = so3_log(f.R).norm() * kRadToDeg;
  e.gyro_bias_rad_s = -(f.R.transpose() * f.c);
  e.at_edge = edge;
  return e;
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", s);
  return buf;
}

}  // namespace

TimeOffsetResult estimate_time_offset(const std::vector<PoseSample>& poses, const std::vector<ImuSample>& imu,
                                      const TimeOffsetOptions& o, const std::string& pose_name,
                                      const std::string& imu_name) {
  if (!(o.range_s > 0.0) || !(o.interval_s > 0.0))
    throw RuntimeError("time offset: the search range and the interval must be positive");
  if (poses.size() < 2 || imu.size() < 2)
    throw RuntimeError("time offset: '" + (poses.size() < 2 ? pose_name : imu_name) + "' has " +
                       std::to_string(std::min(poses.size(), imu.size())) + " sample(s); at least 2 are needed");
  TimeOffsetResult result;
  const Timestamp t_ref = imu.front().t;
  const GyroSignal gyro(imu, t_ref);

  std::vector<double> imu_steps, pose_steps;
  for (std::size_t i = 1; i < imu.size(); ++i) imu_steps.push_back(to_seconds(imu[i].t - imu[i - 1].t));
  for (std::size_t i = 1; i < poses.size(); ++i) pose_steps.push_back(to_seconds(poses[i].t - poses[i - 1].t));
  result.imu_step_s = median(imu_steps);
  result.pose_step_s = median(pose_steps);
  const int m = std::max(1, static_cast<int>(std::lround(o.interval_s / result.pose_step_s)));
  result.interval_s = m * result.pose_step_s;

  // IMU gaps, as [start, end] in seconds: windows covering one are excluded.
  std::vector<std::pair<double, double>> gaps;
  const std::vector<double>& ti = gyro.times();
  for (std::size_t i = 1; i < ti.size(); ++i)
    if (ti[i] - ti[i - 1] > kImuGapFactor * result.imu_step_s) gaps.emplace_back(ti[i - 1], ti[i]);

  std::vector<Interval> intervals;
  std::size_t in_gap = 0, dropouts = 0;
  for (std::size_t a = 0; a + static_cast<std::size_t>(m) < poses.size(); a += static_cast<std::size_t>(m)) {
    const std::size_t b = a + static_cast<std::size_t>(m);
    Interval v;
    v.ta = to_seconds(poses[a].t - t_ref);
    v.tb = to_seconds(poses[b].t - t_ref);
    // Every shift in the range must keep the window inside the IMU's span: the same intervals for every d.
    if (v.ta - o.range_s < gyro.begin() || v.tb + o.range_s > gyro.end()) continue;
    if (v.tb - v.ta > kDropoutFactor * result.interval_s) {
      ++dropouts;
      continue;
    }
    const bool covers_gap = std::any_of(gaps.begin(), gaps.end(), [&](const auto& g) {
      return g.second > v.ta - o.range_s && g.first < v.tb + o.range_s;
    });
    if (covers_gap) {
      ++in_gap;
      continue;
    }
    v.w_pose = so3_log(poses[a].C_bw.transpose() * poses[b].C_bw) / (v.tb - v.ta);
    intervals.push_back(v);
  }
  if (intervals.size() < kMinIntervals) {
    const double p0 = to_seconds(poses.front().t - t_ref), p1 = to_seconds(poses.back().t - t_ref);
    throw RuntimeError("time offset: only " + std::to_string(intervals.size()) + " pose intervals of '" + pose_name +
                       "' (span [" + seconds_text(p0) + ", " + seconds_text(p1) + "] s after the first IMU sample) lie " +
                       "inside '" + imu_name + "' (span [0, " + seconds_text(gyro.end()) + "] s) for every shift in +-" +
                       seconds_text(o.range_s) + " s" +
                       (in_gap + dropouts > 0 ? " (" + std::to_string(in_gap) + " near IMU gaps, " +
                                                    std::to_string(dropouts) + " pose dropouts)"
                                              : "") +
                       "; at least " + std::to_string(kMinIntervals) +
                       " are needed: do the two streams overlap in time and share one clock?");
  }
  const double step = 0.5 * result.imu_step_s;
  const Problem problem(gyro, std::move(intervals), o.fit_rotation);
  result.all = estimate(problem, o, step, &result.cost);

  if (o.segments > 1 && problem.size() >= static_cast<std::size_t>(o.segments) * kMinIntervals) {
    const std::size_t n = problem.size();
    double wsum = 0.0, wmean = 0.0;
    for (int k = 0; k < o.segments; ++k) {
      std::vector<bool> keep(n, false);
      const std::size_t j0 = n * static_cast<std::size_t>(k) / static_cast<std::size_t>(o.segments);
      const std::size_t j1 = n * static_cast<std::size_t>(k + 1) / static_cast<std::size_t>(o.segments);
      for (std::size_t j = j0; j < j1; ++j) keep[j] = true;
      try {
        result.segments.push_back(estimate(problem.subset(keep), o, step, nullptr));
      } catch (const RuntimeError&) {
        continue;  // a part without motion says nothing; the whole-data estimate stands
      }
      const TimeOffsetEstimate& s = result.segments.back();
      if (s.sigma_s > 0.0) {
        wsum += 1.0 / (s.sigma_s * s.sigma_s);
        wmean += s.offset_s / (s.sigma_s * s.sigma_s);
      }
    }
    if (wsum > 0.0) {
      wmean /= wsum;
      for (const TimeOffsetEstimate& s : result.segments)
        if (s.sigma_s > 0.0) result.segments_chi2 += std::pow((s.offset_s - wmean) / s.sigma_s, 2);
    }
  }
  return result;
}

ChannelRef find_channel(const RunPlan& plan, const std::string& name, SampleKind kind, const std::string& what) {
  std::vector<std::string> candidates;
  ChannelRef found;
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
    const ScenarioNode& node = plan.nodes[i];
    int of_kind = 0, last = -1;
    for (std::size_t p = 0; p < node.type->output_count(); ++p) {
      if (node.type->output(p).kind != kind) continue;
      ++of_kind;
      last = static_cast<int>(p);
      const std::string full = node.name + "." + node.type->output(p).name;
      candidates.push_back(full);
      if (full == name) found = ChannelRef{static_cast<int>(i), static_cast<int>(p)};
    }
    if (name == node.name && of_kind == 1) found = ChannelRef{static_cast<int>(i), last};
  }
  if (found.valid()) return found;
  Diagnostics d;
  std::string list;
  for (const std::string& c : candidates) list += (list.empty() ? "" : ", ") + c;
  d.error(Mark{std::make_shared<const std::string>(what), 0, 0},
          "no " + std::string(kind_name(kind)) + " channel '" + name + "' in the scenario of " + plan.file +
              " (" + std::string(kind_name(kind)) + " channels: " + (list.empty() ? "none" : list) + ")");
  throw ConfigError(std::move(d));
}

ChannelRef default_pose_channel(const RunPlan& plan) { return plan.reference; }

ChannelRef default_imu_channel(const RunPlan& plan) {
  ChannelRef only;
  int count = 0;
  for (std::size_t i = 0; i < plan.nodes.size(); ++i)
    for (std::size_t p = 0; p < plan.nodes[i].type->output_count(); ++p)
      if (plan.nodes[i].type->output(p).kind == SampleKind::kImu) {
        only = ChannelRef{static_cast<int>(i), static_cast<int>(p)};
        ++count;
      }
  if (count == 1) return only;
  for (const MethodSpec& m : plan.methods)
    if (m.kind == MethodSpec::Kind::kInertial && m.imu.valid()) return m.imu;
  return {};
}

std::string format_time_offset(const RunPlan& plan, const ChannelRef& pose, const ChannelRef& imu,
                               const TimeOffsetResult& r, const TimeOffsetOptions& o) {
  const TimeOffsetEstimate& e = r.all;
  const std::string pose_name = plan.channel_name(pose), imu_name = plan.channel_name(imu);
  const std::string pose_node = plan.nodes[static_cast<std::size_t>(pose.node)].name;
  // The node's own time_offset_s (mocap_csv) is already in the stream: the correction adds to it.
  double configured_offset = 0.0;
  bool has_offset_param = false;
  const auto& values = plan.nodes[static_cast<std::size_t>(pose.node)].params.values();
  if (auto it = values.find("time_offset"); it != values.end())
    if (const double* v = std::get_if<double>(&it->second)) configured_offset = *v, has_offset_param = true;
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "time offset of '%s' against '%s': %+.3f ms +- %.3f ms (1 sigma; 95 %%: [%+.3f, %+.3f] ms)\n",
                pose_name.c_str(), imu_name.c_str(), e.offset_s * 1e3, e.sigma_s * 1e3,
                (e.offset_s - 1.96 * e.sigma_s) * 1e3, (e.offset_s + 1.96 * e.sigma_s) * 1e3);
  out += buf;
  std::snprintf(buf, sizeof buf, "  a pose stamped t shows the attitude the IMU saw at t %s %.3f ms; ",
                e.offset_s >= 0 ? "-" : "+", std::abs(e.offset_s) * 1e3);
  out += buf;
  if (has_offset_param) {
    std::snprintf(buf, sizeof buf,
                  "to align the two, set time_offset_s of node '%s' to %.6f (it is %.6f now; it is added to the "
                  "file's timestamps)\n",
                  pose_node.c_str(), configured_offset - e.offset_s, configured_offset);
  } else {
    std::snprintf(buf, sizeof buf, "node '%s' has no time_offset_s: shift its source's clock by %.6f s to align the two\n",
                  pose_node.c_str(), -e.offset_s);
  }
  out += buf;
  std::snprintf(buf, sizeof buf,
                "  %zu intervals of %.0f ms (pose step %.2f ms, IMU step %.2f ms) over [%.1f, %.1f] s after the first IMU "
                "sample; searched +-%.0f ms; %zu outlier interval(s) dropped\n",
                e.intervals, r.interval_s * 1e3, r.pose_step_s * 1e3, r.imu_step_s * 1e3, e.t_begin_s, e.t_end_s,
                o.range_s * 1e3, e.outliers);
  out += buf;
  std::snprintf(buf, sizeof buf,
                "  fit: residual %.4f rad/s RMS per axis against a pose rate of %.4f rad/s RMS; sigma if the residuals "
                "were white %.3f ms (Newey-West bandwidth %d intervals)\n",
                e.residual_rms_rad_s, e.signal_rms_rad_s, e.sigma_white_s * 1e3, e.bandwidth);
  out += buf;
  std::snprintf(buf, sizeof buf, "  gyro bias (fitted, IMU body frame): (%.4f, %.4f, %.4f) rad/s; ", e.gyro_bias_rad_s.x(),
                e.gyro_bias_rad_s.y(), e.gyro_bias_rad_s.z());
  out += buf;
  if (o.fit_rotation) {
    std::snprintf(buf, sizeof buf, "the two body frames differ by %.2f deg%s\n", e.rotation_deg,
                  e.rotation_deg > 1.0 ? " (check sensor_to_body of both nodes)" : "");
  } else {
    std::snprintf(buf, sizeof buf, "body frames assumed equal\n");
  }
  out += buf;
  if (!r.segments.empty()) {
    out += "  by part:";
    for (const TimeOffsetEstimate& s : r.segments) {
      std::snprintf(buf, sizeof buf, " [%.0f-%.0f s] %+.3f +- %.3f ms;", s.t_begin_s, s.t_end_s, s.offset_s * 1e3,
                    s.sigma_s * 1e3);
      out += buf;
    }
    std::snprintf(buf, sizeof buf, " chi-square of their spread %.1f on %zu dof\n", r.segments_chi2, r.segments.size() - 1);
    out += buf;
  }
  if (e.at_edge)
    out += "  WARNING: the best fit lies at the edge of the search range: the offset may be larger; widen --range\n";
  if (e.sigma_s > 0.25 * o.range_s)
    out += "  WARNING: the motion constrains the offset poorly (sigma above a quarter of the range): use a part of "
           "the log with more rotation\n";
  return out;
}

}  // namespace slvnav::engine
