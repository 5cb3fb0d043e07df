// ATE and RPE (trajectory_metrics.hpp has the definitions this file implements).
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/trajectory_metrics.hpp>

#include "text_format.hpp"

#include <Eigen/SVD>

#include <boost/filesystem.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>

namespace slvnav::engine {

const char* alignment_word(Alignment a) { return kAlignmentWords[static_cast<int>(a)]; }

bool alignment_from_word(const std::string& word, Alignment& out) {
  for (std::size_t i = 0; i < std::size(kAlignmentWords); ++i) {
    if (word == kAlignmentWords[i]) {
      out = static_cast<Alignment>(i);
      return true;
    }
  }
  return false;
}

namespace {

/// Count, sums, RMSE and maximum of the values in their order (visit(f) calls f on each); the median is left to the
/// caller. One piece of code for a vector and a ValueList, so the same bits.
template <typename Visit>
ErrorStats sums_of(std::size_t count, const Visit& visit) {
  ErrorStats s;
  s.count = count;
  if (count == 0) return s;
  double sum = 0.0, sum2 = 0.0;
  visit([&](double v) {
    sum += v;
    sum2 += v * v;
    s.max = std::max(s.max, v);
  });
  const double n = static_cast<double>(count);
  s.mean = sum / n;
  s.rmse = std::sqrt(sum2 / n);
  return s;
}

/// Reads a PairSequence at indices that mostly grow, without a copy a pair: the held pairs themselves, or a block
/// of kBlock pairs read from index k on whenever k leaves the block (a step back, as RPE's end may take in a hover,
/// reads again from there). One per place the metrics read at; the reference it returns is valid until the next
/// call.
class PairCursor {
 public:
  static constexpr std::size_t kBlock = 256;  ///< 50 KiB of pairs
  explicit PairCursor(const PairSequence& pairs) : pairs_(pairs), held_(pairs.held()) {}
  const PosePair& operator[](std::size_t k) {
    if (held_ != nullptr) return held_[k];
    if (k < first_ || k - first_ >= block_.size()) {
      first_ = k;
      block_.resize(std::min(kBlock, pairs_.size() - k));
      pairs_.read(first_, block_.size(), block_.data());
    }
    return block_[k - first_];
  }

 private:
  const PairSequence& pairs_;
  const PosePair* held_;
  std::vector<PosePair> block_;
  std::size_t first_ = 0;
};

}  // namespace

void PairVector::read(std::size_t first, std::size_t count, PosePair* out) const {
  std::copy(pairs_.begin() + static_cast<std::ptrdiff_t>(first),
            pairs_.begin() + static_cast<std::ptrdiff_t>(first + count), out);
}

ErrorStats error_stats(std::vector<double>& values) {
  ErrorStats s = sums_of(values.size(), [&](const auto& f) {
    for (double v : values) f(v);
  });
  if (values.empty()) return s;
  // The median of an even count is the mean of the two middle values (numpy's convention).
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  s.median = values[mid];
  if (values.size() % 2 == 0) {
    const double below = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (s.median + below);
  }
  return s;
}

std::size_t alignment_window(const PairSequence& pairs, const TrajectoryMetricsOptions& options) {
  std::size_t n = pairs.size();
  if (options.align_first_poses > 0) n = std::min(n, options.align_first_poses);
  if (options.align_first_s > 0.0 && !pairs.empty()) {
    PairCursor at(pairs);
    const Timestamp t_end = at[0].t + static_cast<Timestamp>(std::llround(options.align_first_s * 1e9));
    std::size_t k = 0;
    while (k < n && at[k].t <= t_end) ++k;
    n = k;
  }
  return n;
}

namespace {

std::string text(const char* format, double a, double b = 0.0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, format, a, b);
  return buf;
}

struct Centered {
  Vec3 mu_x = Vec3::Zero(), mu_y = Vec3::Zero();
  Mat3 sigma = Mat3::Zero();  ///< 1/n sum (y - mu_y)(x - mu_x)^T
  double var_x = 0.0;         ///< 1/n sum |x - mu_x|^2
};

/// The means and cross-covariance of the window's estimate (x) and reference (y) positions.
Centered centered(const PairSequence& pairs, std::size_t n) {
  Centered c;
  PairCursor at(pairs);
  for (std::size_t k = 0; k < n; ++k) {
    const PosePair& p = at[k];
    c.mu_x += p.p_est;
    c.mu_y += p.p_ref;
  }
  c.mu_x /= static_cast<double>(n);
  c.mu_y /= static_cast<double>(n);
  for (std::size_t k = 0; k < n; ++k) {
    const PosePair& p = at[k];
    const Vec3 x = p.p_est - c.mu_x, y = p.p_ref - c.mu_y;
    c.sigma += y * x.transpose();
    c.var_x += x.squaredNorm();
  }
  c.sigma /= static_cast<double>(n);
  c.var_x /= static_cast<double>(n);
  return c;
}

SimilarityTransform posyaw(const Centered& c) {
  // Maximises sum y^T Rz(theta) x = cos(theta) (M00 + M11) + sin(theta) (M10 - M01) + M22.
  const double a = c.sigma(0, 0) + c.sigma(1, 1), b = c.sigma(1, 0) - c.sigma(0, 1);
  const double horizontal = c.sigma.topLeftCorner<2, 2>().norm();
  if (!(std::hypot(a, b) > 1e-12 * horizontal) || horizontal == 0.0)
    throw RuntimeError("alignment posyaw: the estimate has no horizontal extent in the alignment window, so the "
                       "yaw that aligns it is not determined");
  SimilarityTransform s;
  s.R = rot_z(std::atan2(b, a));
  s.t = c.mu_y - s.R * c.mu_x;
  return s;
}

SimilarityTransform umeyama(const Centered& c, bool with_scale) {
  const Eigen::JacobiSVD<Mat3> svd(c.sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 d = svd.singularValues();
  const char* name = with_scale ? "sim3" : "se3";
  // Umeyama's condition rank(Sigma) >= 2: with the points on a line the rotation about it is free.
  if (!(d[1] > 1e-12 * d[0]))
    throw RuntimeError(std::string("alignment ") + name + ": the estimate's or the reference's positions in the " +
                       "alignment window lie on a line or a point (singular values of the cross-covariance " + text("%.3g, %.3g", d[0], d[1]) +
                       "), so the rotation is not determined; use posyaw, first_pose or none");
  Vec3 w(1.0, 1.0, svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0 ? -1.0 : 1.0);
  SimilarityTransform s;
  s.R = svd.matrixU() * w.asDiagonal() * svd.matrixV().transpose();
  if (with_scale) s.scale = d.dot(w) / c.var_x;
  s.t = c.mu_y - s.scale * s.R * c.mu_x;
  return s;
}

/// The window's Centered, computed at the first alignment that needs it: posyaw, se3 and sim3 share one window
/// (alignment_window does not depend on the alignment), so trajectory_metrics() passes one over all of them.
struct CenteredCache {
  std::size_t window = 0;
  bool computed = false;
  Centered c;
  const Centered& of(const PairSequence& pairs, std::size_t n) {
    if (!computed || window != n) {
      c = centered(pairs, n);
      window = n;
      computed = true;
    }
    return c;
  }
};

SimilarityTransform align_with(const PairSequence& pairs, Alignment alignment, std::size_t window,
                               CenteredCache& cache) {
  if (alignment == Alignment::kNone) return {};
  if (window < 3)
    throw RuntimeError(std::string("alignment ") + alignment_word(alignment) + ": the alignment window holds " +
                       std::to_string(window) + " pair(s), fewer than 3 (align_first_poses / align_first_s)");
  if (alignment == Alignment::kFirstPose) {
    SimilarityTransform s;
    const PosePair first = pairs.at(0);
    s.R = first.C_ref * first.C_est.transpose();
    s.t = first.p_ref - s.R * first.p_est;
    return s;
  }
  const Centered& c = cache.of(pairs, window);
  if (alignment == Alignment::kPosYaw) return posyaw(c);
  return umeyama(c, alignment == Alignment::kSim3);
}

AteResult ate_with(const PairSequence& pairs, Alignment alignment, const TrajectoryMetricsOptions& options,
                   CenteredCache& cache) {
  AteResult r;
  r.alignment = alignment;
  r.pairs_aligned = alignment == Alignment::kNone ? 0 : alignment_window(pairs, options);
  r.transform = align_with(pairs, alignment, r.pairs_aligned, cache);
  const SimilarityTransform& s = r.transform;
  ValueList et, er;
  et.reserve(pairs.size());
  er.reserve(pairs.size());
  PairCursor at(pairs);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PosePair& p = at[k];
    et.push_back((p.p_ref - (s.scale * s.R * p.p_est + s.t)).norm());
    er.push_back(so3_log(s.R * p.C_est * p.C_ref.transpose()).norm() * kRadToDeg);
  }
  r.translation_m = error_stats(et);
  r.rotation_deg = error_stats(er);
  return r;
}

}  // namespace

SimilarityTransform align(const PairSequence& pairs, Alignment alignment, std::size_t window) {
  CenteredCache cache;
  return align_with(pairs, alignment, window, cache);
}

AteResult absolute_trajectory_error(const PairSequence& pairs, Alignment alignment,
                                    const TrajectoryMetricsOptions& options) {
  CenteredCache cache;
  return ate_with(pairs, alignment, options, cache);
}

namespace {

/// One RPE length over the starts i = 0, 1, ...: the end of each start (next_end) and the errors so far.
///
/// The end of start i is the pair j >= i whose distance D[j] - D[i] is closest to d (the earliest of equals), or
/// npos when it misses d by 0.2 d or more. D is non-decreasing, so the candidates are hi, the first pair at or past
/// the target D[i] + d, and lo, the first pair of the distance just below it (a hover repeats a distance). The
/// target grows with i (a rounded sum is monotonic in its terms), so the first pair of all at or past it, below
/// (h_), and the first pair of the distance before it (run_) only move forward: O(N) over the starts where a
/// search a start was O(N log N), to the same pairs (test_trajectory_metrics.cpp checks them against a search of
/// every pair).
class RpeRun {
 public:
  RpeRun(const PairSequence& pairs, const std::vector<double>& D, double d) : D_(D), d_(d), end_(pairs) {
    for (ValueList* v : {&et_, &ep_, &er_}) v->reserve(D.size());
  }

  /// The end of start i (each i once, in increasing order).
  std::size_t next_end(std::size_t i) {
    const double target = D_[i] + d_;
    while (h_ < D_.size() && D_[h_] < target) {
      // h_ joins the distances below the target: the first pair of its distance is run_ or h_ itself.
      if (h_ == 0 || D_[h_] != D_[h_ - 1]) run_ = h_;
      ++h_;
    }
    const std::size_t hi = std::max(i, h_);
    std::size_t best = std::string::npos;
    double best_error = 0.2 * d_;
    if (hi != i) {
      const std::size_t lo = std::max(i, run_);
      if (target - D_[lo] < best_error) {
        best = lo;
        best_error = target - D_[lo];
      }
    }
    if (hi != D_.size() && D_[hi] - target < best_error) best = hi;
    return best;
  }

  /// Adds the error of start a to end j (next_end(i)'s).
  void add(const PosePair& a, std::size_t j, double scale) {
    const PosePair& b = end_[j];
    const Mat3 dC_est = a.C_est.transpose() * b.C_est, dC_ref = a.C_ref.transpose() * b.C_ref;
    const Vec3 dp_est = scale * (a.C_est.transpose() * (b.p_est - a.p_est));
    const Vec3 dp_ref = a.C_ref.transpose() * (b.p_ref - a.p_ref);
    const double e = (dC_ref.transpose() * (dp_est - dp_ref)).norm();
    et_.push_back(e);
    ep_.push_back(100.0 * e / d_);
    er_.push_back(so3_log(dC_ref.transpose() * dC_est).norm() * kRadToDeg);
  }

  RpeLength result() {
    RpeLength r;
    r.length_m = d_;
    r.translation_m = error_stats(et_);
    r.translation_percent = error_stats(ep_);
    r.rotation_deg = error_stats(er_);
    return r;
  }

 private:
  const std::vector<double>& D_;
  double d_;
  PairCursor end_;  ///< at the ends, which move forward (but for a step back to lo in a hover)
  std::size_t h_ = 0;    ///< the first pair with D >= the last target (D_.size() when none)
  std::size_t run_ = 0;  ///< the first pair with D == D[h_ - 1] (when h_ > 0)
  ValueList et_, ep_, er_;
};

}  // namespace

RpeResult relative_pose_error(const PairSequence& pairs, const TrajectoryMetricsOptions& options, double scale) {
  RpeResult r;
  r.scale = scale;
  std::vector<double> D(pairs.size(), 0.0);
  PairCursor start(pairs);
  if (!pairs.empty()) {
    Vec3 prev = start[0].p_ref;
    for (std::size_t k = 1; k < pairs.size(); ++k) {
      const Vec3 p = start[k].p_ref;
      D[k] = D[k - 1] + (p - prev).norm();
      prev = p;
    }
  }
  r.path_length_m = D.empty() ? 0.0 : D.back();
  if (!(r.path_length_m > 0.0))
    throw RuntimeError("relative pose error: the reference path is 0 m long over the " +
                       std::to_string(pairs.size()) +
                       " pairs, so sub-trajectories of a travelled distance do not exist");
  std::vector<double> lengths = options.rpe_lengths_m;
  if (lengths.empty())
    for (double f : options.rpe_length_fractions) lengths.push_back(std::trunc(f * r.path_length_m * 100.0) / 100.0);
  // Every length in one pass over the starts: each start is read once for all of them, each length's ends by
  // its own cursor. Each length's errors are still added in start order, so its statistics are a pass's.
  std::vector<std::unique_ptr<RpeRun>> runs;
  for (double d : lengths) {
    if (!(d > 0.0))
      throw RuntimeError("relative pose error: a sub-trajectory length of " + text("%.6g", d) +
                         " m (a fraction of the " + text("%.6g", r.path_length_m) +
                         " m path truncated to centimetres?): lengths must be above 0");
    runs.push_back(std::make_unique<RpeRun>(pairs, D, d));
  }
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const PosePair& a = start[i];
    for (const auto& run : runs) {
      const std::size_t j = run->next_end(i);
      if (j != std::string::npos) run->add(a, j, scale);
    }
  }
  for (const auto& run : runs) r.lengths.push_back(run->result());
  return r;
}

TrajectoryMetrics trajectory_metrics(const PairSequence& pairs, const TrajectoryMetricsOptions& options) {
  TrajectoryMetrics m;
  m.computed = true;
  m.pairs = pairs.size();
  if (pairs.size() < 3) {
    m.refused = "trajectory metrics need at least 3 estimates inside the reference's span, got " +
                std::to_string(pairs.size());
    return m;
  }
  m.duration_s = to_seconds(pairs.at(pairs.size() - 1).t - pairs.at(0).t);
  CenteredCache centered;
  for (Alignment a : options.alignments) {
    try {
      m.ate.push_back(ate_with(pairs, a, options, centered));
    } catch (const RuntimeError& e) {
      AteResult r;
      r.alignment = a;
      r.refused = e.what();
      m.ate.push_back(r);
    }
  }
  // RPE takes the headline alignment's scale (1 unless sim3); a refused headline leaves it at 1.
  const double scale = m.ate.empty() ? 1.0 : m.ate.front().transform.scale;
  try {
    m.rpe = relative_pose_error(pairs, options, scale);
  } catch (const RuntimeError& e) {
    m.rpe.refused = e.what();
  }
  return m;
}

namespace {

std::string head(const std::string& text, int width) {
  return std::string(static_cast<std::size_t>(std::max(0, width - static_cast<int>(text.size()))), ' ') + text;
}

std::string padded(std::string name, std::size_t w) {
  name.resize(std::max(w, name.size() + 1), ' ');
  return name;
}

/// The RPE lengths of the first computed RPE (every method of a comparison shares the reference, so the default
/// fractions give the same lengths unless the methods' spans differ; a row with other lengths says so).
const RpeResult* first_rpe(const std::vector<const TrajectoryMetrics*>& metrics) {
  for (const TrajectoryMetrics* m : metrics)
    if (m->computed && m->refused.empty() && m->rpe.refused.empty()) return &m->rpe;
  return nullptr;
}

}  // namespace

std::string format_trajectory_metrics(const std::vector<std::string>& names,
                                      const std::vector<const TrajectoryMetrics*>& metrics,
                                      const TrajectoryMetricsOptions& options) {
  constexpr int kRpeWidth = 13;  // "12.34 m/deg" and a space
  std::size_t w = 14;
  for (const auto& n : names) w = std::max(w, n.size() + 2);
  std::string ate = padded("ATE RMSE", w), notes;
  std::vector<int> widths;
  for (Alignment a : options.alignments) {
    for (const char* unit : {"/m", "/deg"}) {
      const std::string h = std::string(alignment_word(a)) + unit;
      widths.push_back(std::max(11, static_cast<int>(h.size()) + 1));
      ate += head(h, widths.back());
    }
  }
  ate += '\n';
  const RpeResult* lengths = first_rpe(metrics);
  std::string rpe = padded("RPE mean", w);
  if (lengths != nullptr)
    for (const RpeLength& l : lengths->lengths)
      rpe += head(text("%.4g m/%%", l.length_m), kRpeWidth) + head(text("%.4g m/deg", l.length_m), kRpeWidth);
  rpe += '\n';
  bool any = false;
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    const TrajectoryMetrics& m = *metrics[k];
    if (!m.computed) continue;
    any = true;
    ate += padded(names[k], w);
    for (std::size_t i = 0; i < options.alignments.size(); ++i) {
      const AteResult* a = i < m.ate.size() ? &m.ate[i] : nullptr;
      const bool has = m.refused.empty() && a != nullptr && a->refused.empty();
      ate += table_cell(has, has ? a->translation_m.rmse : 0.0, widths[2 * i]);
      ate += table_cell(has, has ? a->rotation_deg.rmse : 0.0, widths[2 * i + 1]);
      if (m.refused.empty() && a != nullptr && !a->refused.empty()) notes += names[k] + ": " + a->refused + "\n";
    }
    ate += '\n';
    rpe += padded(names[k], w);
    const bool rpe_ok = m.refused.empty() && m.rpe.refused.empty();
    for (std::size_t i = 0; lengths != nullptr && i < lengths->lengths.size(); ++i) {
      const RpeLength* l = rpe_ok && i < m.rpe.lengths.size() ? &m.rpe.lengths[i] : nullptr;
      const bool has = l != nullptr && l->translation_m.count > 0;
      rpe += table_cell(has, has ? l->translation_percent.mean : 0.0, kRpeWidth);
      rpe += table_cell(has, has ? l->rotation_deg.mean : 0.0, kRpeWidth);
    }
    rpe += '\n';
    // A method whose pairs span another part of the reference has other default lengths than the header's.
    if (rpe_ok && lengths != nullptr && !m.rpe.lengths.empty() &&
        m.rpe.lengths[0].length_m != lengths->lengths[0].length_m)
      notes += names[k] + ": RPE lengths differ from the header's (its reference path is " +
               text("%.4g m", m.rpe.path_length_m) + "; summary.json has them)\n";
    if (!m.refused.empty()) notes += names[k] + ": " + m.refused + "\n";
    else if (!m.rpe.refused.empty()) notes += names[k] + ": " + m.rpe.refused + "\n";
  }
  if (!any) return "";
  return ate + "\n" + rpe + notes;
}

// ---- the vector forms ----

std::size_t alignment_window(const std::vector<PosePair>& pairs, const TrajectoryMetricsOptions& options) {
  return alignment_window(PairVector(pairs), options);
}
SimilarityTransform align(const std::vector<PosePair>& pairs, Alignment alignment, std::size_t window) {
  return align(PairVector(pairs), alignment, window);
}
AteResult absolute_trajectory_error(const std::vector<PosePair>& pairs, Alignment alignment,
                                    const TrajectoryMetricsOptions& options) {
  return absolute_trajectory_error(PairVector(pairs), alignment, options);
}
RpeResult relative_pose_error(const std::vector<PosePair>& pairs, const TrajectoryMetricsOptions& options,
                              double scale) {
  return relative_pose_error(PairVector(pairs), options, scale);
}
TrajectoryMetrics trajectory_metrics(const std::vector<PosePair>& pairs, const TrajectoryMetricsOptions& options) {
  return trajectory_metrics(PairVector(pairs), options);
}

// ---- ValueList ----

namespace {

/// A key whose unsigned order is the doubles' order (IEEE 754: the sign bit set for positives, every bit flipped for
/// negatives), and back.
std::uint64_t order_key(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return (b >> 63) != 0 ? ~b : b | (std::uint64_t{1} << 63);
}
double from_order_key(std::uint64_t k) {
  const std::uint64_t b = (k >> 63) != 0 ? k & ~(std::uint64_t{1} << 63) : ~k;
  double v = 0.0;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

/// "slvnav-spool-<pid>-<what>-XXXX-XXXX-XXXX.bin" in $TMPDIR: named like a spool folder (stream_spool.cpp), so that
/// the next run removes it if this process is killed.
std::string spill_path(const char* what) {
  namespace fs = boost::filesystem;
  const std::string name = "slvnav-spool-" + std::to_string(::getpid()) + "-" + what + "-%%%%-%%%%-%%%%.bin";
  return (fs::temp_directory_path() / fs::unique_path(name)).string();
}

}  // namespace

ValueList::ValueList(std::size_t held_limit) : held_limit_(std::max<std::size_t>(held_limit, 1)) {}

ValueList::~ValueList() {
  if (file_ != nullptr) {
    std::fclose(file_);
    std::remove(path_.c_str());
  }
}

void ValueList::spill() {
  if (file_ == nullptr) {
    path_ = spill_path("values");
    file_ = std::fopen(path_.c_str(), "w+b");
    if (file_ == nullptr)
      throw RuntimeError("cannot create '" + path_ + "' for the trajectory metrics' errors; set TMPDIR to a "
                         "writable folder");
  }
  if (std::fwrite(held_.data(), sizeof(double), held_.size(), file_) != held_.size())
    throw RuntimeError("cannot write '" + path_ + "' (disk full?)");
  spilled_ += held_.size();
  held_.clear();
}

void ValueList::visit(const std::function<void(double)>& f) const {
  if (file_ != nullptr) {
    std::fflush(file_);
    std::rewind(file_);
    std::vector<double> chunk(held_limit_);
    for (std::size_t done = 0; done < spilled_;) {
      const std::size_t n = std::min(chunk.size(), spilled_ - done);
      if (std::fread(chunk.data(), sizeof(double), n, file_) != n)
        throw RuntimeError("cannot read '" + path_ + "' back");
      for (std::size_t i = 0; i < n; ++i) f(chunk[i]);
      done += n;
    }
  }
  for (double v : held_) f(v);
}

double ValueList::select(std::size_t k) const {
  // Radix selection on order_key, eight bits a pass from the top: each pass counts the values that share the
  // prefix found so far by their next byte and keeps the byte in which the k-th lies. The result is exactly the
  // k-th value of the sorted list (std::nth_element's), in eight reads of the list and 2 KiB of counts.
  std::uint64_t prefix = 0, mask = 0;
  for (int shift = 56; shift >= 0; shift -= 8) {
    std::size_t counts[256] = {};
    visit([&](double v) {
      const std::uint64_t key = order_key(v);
      if ((key & mask) == prefix) ++counts[(key >> shift) & 0xff];
    });
    std::size_t byte = 0;
    while (byte < 255 && k >= counts[byte]) k -= counts[byte++];
    prefix |= static_cast<std::uint64_t>(byte) << shift;
    mask |= std::uint64_t{0xff} << shift;
  }
  return from_order_key(prefix);
}

ErrorStats error_stats(ValueList& values) {
  if (!values.spilled()) return error_stats(values.held_);
  ErrorStats s = sums_of(values.size(), [&](const auto& f) { values.visit(f); });
  const std::size_t mid = values.size() / 2;
  s.median = values.select(mid);
  // As error_stats(vector): an even count's median is the mean of the two middle values.
  if (values.size() % 2 == 0) s.median = 0.5 * (s.median + values.select(mid - 1));
  return s;
}

// ---- PairFile ----

namespace {

// A record: t, C_est, p_est, C_ref, p_ref as their doubles (200 bytes), read back bit for bit.
constexpr std::size_t kPairBytes = sizeof(Timestamp) + sizeof(double) * (9 + 3 + 9 + 3);
constexpr std::size_t kPendingPairs = (std::size_t{1} << 16) / kPairBytes;  ///< 64 KiB of appends

template <typename Derived>
char* put(char* q, const Eigen::MatrixBase<Derived>& m) {
  const std::size_t n = sizeof(double) * static_cast<std::size_t>(m.size());
  std::memcpy(q, m.derived().data(), n);
  return q + n;
}
template <typename Derived>
const char* get(const char* p, Eigen::MatrixBase<Derived>& m) {
  const std::size_t n = sizeof(double) * static_cast<std::size_t>(m.size());
  std::memcpy(m.derived().data(), p, n);
  return p + n;
}

}  // namespace

PairFile::PairFile(std::size_t held_limit) : held_limit_(held_limit) {}

PairFile::~PairFile() {
  if (file_ == nullptr) return;
  std::fclose(file_);
  std::remove(path_.c_str());
}

void PairFile::spill() {
  path_ = spill_path("pairs");
  file_ = std::fopen(path_.c_str(), "w+b");
  if (file_ == nullptr)
    throw RuntimeError("cannot create '" + path_ + "' for the trajectory metrics' pose pairs; set TMPDIR to a "
                       "writable folder");
  pending_.reset(new char[kPendingPairs * kPairBytes]);
  for (const PosePair& p : held_) append(p);
  held_ = std::vector<PosePair>();  // an empty vector assigned frees the memory
}

void PairFile::push_back(const PosePair& p) {
  ++count_;
  if (file_ == nullptr) {
    if (held_.size() < held_limit_) {
      if (held_.empty()) held_.reserve(held_limit_);  // one block, its pages touched as they fill (no regrowth copies)
      held_.push_back(p);
      return;
    }
    spill();
  }
  append(p);
}

void PairFile::append(const PosePair& p) {
  // Into the buffer field by field (fixed-size copies, which the compiler turns into moves).
  char* q = pending_.get() + pending_bytes_;
  std::memcpy(q, &p.t, sizeof p.t);
  q = put(q + sizeof p.t, p.C_est);
  q = put(q, p.p_est);
  q = put(q, p.C_ref);
  put(q, p.p_ref);
  pending_bytes_ += kPairBytes;
  if (pending_bytes_ == kPendingPairs * kPairBytes) flush();
}

void PairFile::flush() const {
  if (pending_bytes_ == 0) return;
  if (std::fseek(file_, 0, SEEK_END) != 0 || std::fwrite(pending_.get(), 1, pending_bytes_, file_) != pending_bytes_)
    throw RuntimeError("cannot write '" + path_ + "' (disk full?)");
  pending_bytes_ = 0;
}

void PairFile::read(std::size_t first, std::size_t count, PosePair* out) const {
  if (file_ == nullptr) {
    std::copy(held_.begin() + static_cast<std::ptrdiff_t>(first),
              held_.begin() + static_cast<std::ptrdiff_t>(first + count), out);
    return;
  }
  flush();
  bytes_.resize(count * kPairBytes);
  if (std::fseek(file_, static_cast<long>(first * kPairBytes), SEEK_SET) != 0 ||
      std::fread(bytes_.data(), 1, bytes_.size(), file_) != bytes_.size())
    throw RuntimeError("cannot read '" + path_ + "' back (pairs " + std::to_string(first) + " to " +
                       std::to_string(first + count) + " of " + std::to_string(count_) + ")");
  const char* q = bytes_.data();
  for (std::size_t k = 0; k < count; ++k) {
    PosePair& p = out[k];
    std::memcpy(&p.t, q, sizeof p.t);
    q = get(q + sizeof p.t, p.C_est);
    q = get(q, p.p_est);
    q = get(q, p.C_ref);
    q = get(q, p.p_ref);
  }
}

}  // namespace slvnav::engine
