#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/evaluation.hpp>

#include <Eigen/Cholesky>

#include <algorithm>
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
  PoseInterpolator at(reference);
  for (std::size_t k = 0; k < estimates.size(); ++k) {
    const TrajectoryPoint& tp = estimates[k];
    PoseSample ref;
    if (!at.at(tp.t, ref)) {
      ++unpaired;
      continue;
    }
    pairs.push_back({tp.t, tp.C_bw, tp.p_w, ref.C_bw, ref.p_w});
    if (index != nullptr) index->push_back(k);
  }
  return pairs;
}

Evaluator::Evaluator(const Stream& reference, const TrajectoryMetricsOptions* metrics, bool keep_series,
                     bool spill_pairs)
    : reference_(reference), metrics_(metrics), keep_series_(keep_series) {
  if (metrics_ != nullptr && spill_pairs) spilled_ = std::make_unique<PairFile>();
}

const ErrorSample* Evaluator::add(const TrajectoryPoint& tp) {
  PoseSample ref;
  if (!reference_.at(tp.t, ref)) {
    ++ev_.unscored;
    return nullptr;
  }
  if (metrics_ != nullptr) {
    const PosePair pair{tp.t, tp.C_bw, tp.p_w, ref.C_bw, ref.p_w};
    if (spilled_) spilled_->push_back(pair);
    else pairs_.push_back(pair);
  }
  ErrorSample& es = last_;
  es = ErrorSample{};
  es.t = tp.t;
  const Vec3 est = euler_from_dcm(tp.C_bw), tru = euler_from_dcm(ref.C_bw);
  for (int i = 0; i < 3; ++i) es.e[static_cast<std::size_t>(i)] = wrap_pi(est[i] - tru[i]) * kRadToDeg;
  const Vec3 dp = tp.p_w - ref.p_w;
  for (int i = 0; i < 3; ++i) es.e[static_cast<std::size_t>(3 + i)] = dp[i];
  if (tp.has_covariance) {
    const Vec3 phi = so3_log(tp.C_bw * ref.C_bw.transpose());  // C_est = Exp(phi) C_true
    es.nees_att = nees(phi, tp.P_att);
    es.nees_pos = nees(dp, tp.P_pos);
    if (es.nees_att >= 0) {
      sum_att_ += es.nees_att;
      ++n_att_;
    }
    if (es.nees_pos >= 0) {
      sum_pos_ += es.nees_pos;
      ++n_pos_;
    }
  }
  // Each channel's sums in estimate order, as a loop over the whole series would add them.
  for (std::size_t k = 0; k < kNumErrorChannels; ++k) {
    const double v = es.e[k];
    sum_[k] += v;
    sum2_[k] += v * v;
    max_abs_[k] = std::max(max_abs_[k], std::abs(v));
  }
  ++ev_.scored;
  if (keep_series_) ev_.series.push_back(es);
  return &last_;
}

Evaluation Evaluator::finish() {
  if (metrics_ != nullptr) {
    if (spilled_) {
      ev_.trajectory = trajectory_metrics(*spilled_, *metrics_);
      spilled_.reset();
    } else {
      ev_.trajectory = trajectory_metrics(pairs_, *metrics_);
      pairs_.clear();
      pairs_.shrink_to_fit();
    }
  }
  const double n = static_cast<double>(ev_.scored);
  if (n > 0) {
    for (std::size_t k = 0; k < kNumErrorChannels; ++k) {
      ChannelStats& s = ev_.stats[k];
      s.mean = sum_[k] / n;
      s.rmse = std::sqrt(sum2_[k] / n);
      s.max_abs = max_abs_[k];
    }
  }
  if (n_att_ > 0) ev_.mean_nees_att = sum_att_ / static_cast<double>(n_att_);
  if (n_pos_ > 0) ev_.mean_nees_pos = sum_pos_ / static_cast<double>(n_pos_);
  return std::move(ev_);
}

Evaluation evaluate(const MethodResult& result, const Stream& reference, const TrajectoryMetricsOptions* metrics) {
  Evaluator evaluator(reference, metrics, true);
  for (const TrajectoryPoint& tp : result.trajectory) evaluator.add(tp);
  return evaluator.finish();
}

void check_reference_coverage(const MethodResult& result, const Evaluation& evaluation, double min_share) {
  const std::size_t total = result.points;
  if (total == 0) return;
  const std::size_t scored = evaluation.scored;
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
