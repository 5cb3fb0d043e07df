#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/evaluation.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdio>

namespace slvnav::engine {

namespace {

double nees(const Vec3& e, const Mat3& P) {
  Eigen::LLT<Mat3> llt(P);
  if (llt.info() != Eigen::Success) return -1.0;
  return e.dot(llt.solve(e));
}

}  // namespace

std::vector<PosePair> associate(const std::vector<TrajectoryPoint>& estimates, const Stream& reference,
                                std::size_t& unpaired, std::vector<std::size_t>* index) {
  std::vector<PosePair> pairs;
  pairs.reserve(estimates.size());
  unpaired = 0;
  for (std::size_t k = 0; k < estimates.size(); ++k) {
    const TrajectoryPoint& tp = estimates[k];
    PoseSample ref;
    if (!interpolate_pose(reference.samples, tp.t, ref)) {
      ++unpaired;
      continue;
    }
    pairs.push_back({tp.t, tp.C_bw, tp.p_w, ref.C_bw, ref.p_w});
    if (index != nullptr) index->push_back(k);
  }
  return pairs;
}

Evaluation evaluate(const MethodResult& result, const Stream& reference, const TrajectoryMetricsOptions* metrics) {
  Evaluation ev;
  double sum_att = 0.0, sum_pos = 0.0;
  std::size_t n_att = 0, n_pos = 0;
  std::vector<std::size_t> index;
  const std::vector<PosePair> pairs = associate(result.trajectory, reference, ev.unscored, &index);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PosePair& pair = pairs[k];
    const TrajectoryPoint& tp = result.trajectory[index[k]];
    ErrorSample es;
    es.t = tp.t;
    const Vec3 est = euler_from_dcm(tp.C_bw), tru = euler_from_dcm(pair.C_ref);
    for (int i = 0; i < 3; ++i) es.e[static_cast<std::size_t>(i)] = wrap_pi(est[i] - tru[i]) * kRadToDeg;
    const Vec3 dp = tp.p_w - pair.p_ref;
    for (int i = 0; i < 3; ++i) es.e[static_cast<std::size_t>(3 + i)] = dp[i];
    if (tp.has_covariance) {
      const Vec3 phi = so3_log(tp.C_bw * pair.C_ref.transpose());  // C_est = Exp(phi) C_true
      es.nees_att = nees(phi, tp.P_att);
      es.nees_pos = nees(dp, tp.P_pos);
      if (es.nees_att >= 0) {
        sum_att += es.nees_att;
        ++n_att;
      }
      if (es.nees_pos >= 0) {
        sum_pos += es.nees_pos;
        ++n_pos;
      }
    }
    ev.series.push_back(es);
  }
  if (metrics != nullptr) ev.trajectory = trajectory_metrics(pairs, *metrics);
  const double n = static_cast<double>(ev.series.size());
  for (int k = 0; k < kNumErrorChannels; ++k) {
    ChannelStats& s = ev.stats[static_cast<std::size_t>(k)];
    double sum = 0.0, sum2 = 0.0, mx = 0.0;
    for (const auto& es : ev.series) {
      const double v = es.e[static_cast<std::size_t>(k)];
      sum += v;
      sum2 += v * v;
      mx = std::max(mx, std::abs(v));
    }
    if (n > 0) {
      s.mean = sum / n;
      s.rmse = std::sqrt(sum2 / n);
      s.max_abs = mx;
    }
  }
  if (n_att > 0) ev.mean_nees_att = sum_att / static_cast<double>(n_att);
  if (n_pos > 0) ev.mean_nees_pos = sum_pos / static_cast<double>(n_pos);
  return ev;
}

void check_reference_coverage(const MethodResult& result, const Evaluation& evaluation, double min_share) {
  const std::size_t total = result.trajectory.size();
  if (total == 0) return;
  const std::size_t scored = evaluation.series.size();
  const double share = static_cast<double>(scored) / static_cast<double>(total);
  if (share >= min_share) return;
  char text[160];
  std::snprintf(text, sizeof text, "%.1f %% (%zu of %zu estimates; %zu outside the reference's span)", 100.0 * share,
                scored, total, evaluation.unscored);
  char limit[32];
  std::snprintf(limit, sizeof limit, "%.3g", min_share);
  throw RuntimeError("method '" + result.name + "': the reference covers only " + text +
                     ", below limits.min_reference_coverage = " + limit +
                     ": its errors would describe a sliver of the run; give a reference over the whole run (or "
                     "lower the limit)");
}

}  // namespace slvnav::engine
