// slvnav engine: the trajectory metrics of the field: absolute trajectory error (ATE) after an alignment, and
// relative pose error (RPE) over sub-trajectories of a given travelled distance.
//
// Callers: evaluate() (evaluation.hpp) computes them for every method of a compare, Monte Carlo run and `slvnav
// evaluate` from the plan's `metrics:` block (graph.hpp, RunPlan::metrics); output.cpp writes them to summary.json
// (trajectory_metrics per method) and formats the tables; the figures script draws summary.json's blocks. All
// positions are in metres in the reference's world frame (ENU for the shipped runs: posyaw's axis is world z, up),
// times int64 ns, angles in the results in degrees.
//
// Poses. A pose is T = (C, p) with C = C_bw (body -> world) and p = p_w: a body point x_b lies at C x_b + p.
//
// Association (evaluation.hpp's associate()). Each estimate is paired with the reference interpolated to the
// estimate's time (interpolate_pose: linear position, geodesic attitude), the same pairing as the per-axis errors
// of evaluation.hpp; estimates outside the reference's span are not paired. There is no time tolerance: the
// interpolation spans any gap between reference samples, as the per-axis errors do.
//
// Alignment. A similarity S = (s, R, t) maps the estimate's world into the reference's: p' = s R p + t, C' = R C.
// It is estimated from the alignment window, pairs k = 0 .. n-1 (all pairs, or the first `align_first_poses`
// pairs and / or the pairs within `align_first_s` seconds of the first: the tighter), and applied to every pair.
// With x_k = p_est,k and y_k = p_ref,k, means mu_x, mu_y over the window:
//   none        S = (1, I, 0).
//   first_pose  the SE(3) of the first pair: R = C_ref,0 C_est,0^T, t = p_ref,0 - R p_est,0, s = 1.
//   posyaw      4 DoF (position and a rotation about world z, the up axis): R = Rz(theta), s = 1, minimising
//               sum |y_k - R x_k - t|^2: with M = sum (y_k - mu_y)(x_k - mu_x)^T, theta = atan2(M10 - M01,
//               M00 + M11), t = mu_y - R mu_x. The right choice for a VIO or INS, whose roll and pitch gravity
//               makes observable (Zhang and Scaramuzza, "A Tutorial on Quantitative Trajectory Evaluation for
//               Visual(-Inertial) Odometry", IROS 2018, Table I).
//   se3, sim3   Umeyama's closed form (S. Umeyama, "Least-squares estimation of transformation parameters between
//               two point patterns", IEEE TPAMI 13(4), 1991, eqs 38-42): Sigma = 1/n sum (y_k - mu_y)(x_k - mu_x)^T
//               = U D V^T, W = diag(1, 1, det(U) det(V)), R = U W V^T, s = tr(D W) / sigma_x^2 for sim3 (sigma_x^2
//               = 1/n sum |x_k - mu_x|^2), s = 1 for se3, t = mu_y - s R mu_x.
// Refused (RuntimeError, with what was seen): fewer than 3 pairs in the window; posyaw with no horizontal extent;
// se3 and sim3 with the window's estimates or references on a line or a point (the second singular value of Sigma
// below 1e-12 of the first: the rotation about that line is not determined).
//
// ATE over every pair after the alignment: translation e_k = |p_ref,k - p'_k| (m); rotation the angle
// |Log(C'_k C_ref,k^T)| (deg, evaluation.hpp's phi). RMSE, mean, median and max of each.
//
// RPE. D_k = sum_{m=1..k} |p_ref,m - p_ref,m-1| is the reference's travelled distance along the pairs. For a
// length d and every start i, the end j is the pair with j >= i whose D_j - D_i is closest to d (the earliest of
// equally close ones), kept only when |D_j - D_i - d| < 0.2 d (rpg_trajectory_evaluation's rule and tolerance);
// starts without such an end form no pair. With the relative motions dT = T_i^-1 T_j = (C_i^T C_j, C_i^T (p_j -
// p_i)) of the estimate (its translation times the headline alignment's scale s, which is 1 unless it is sim3)
// and of the reference, the error is E = dT_ref^-1 dT_est = (dC_ref^T dC_est, dC_ref^T (dp_est - dp_ref)): its
// translation is expressed in the reference's body frame at the end j (the norm |dp_est - dp_ref| does not depend
// on that frame), its rotation angle |Log(dC_ref^T dC_est)|. Reported per length: translation (m), translation
// in % of d (100 |t_E| / d, the nominal d as rpg and KITTI divide by), rotation (deg): RMSE, mean, median, max,
// count. RPE is unchanged by any rigid alignment of the estimate (T_i^-1 T_j cancels it), so it is computed on the
// estimate as it is. Default lengths: 10, 20, 30, 40 and 50 % of the reference path D_last, each truncated to
// centimetres (rpg_trajectory_evaluation's default); given lengths are used as they are. Refused: a reference
// path of zero length. A length longer than the path forms no pair (count 0, statistics absent).
#pragma once

#include <slvnav/nav_math.hpp>
#include <slvnav/samples.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace slvnav::engine {

enum class Alignment { kNone, kFirstPose, kPosYaw, kSe3, kSim3 };
/// The YAML and command-line words, in enum order.
inline constexpr const char* kAlignmentWords[] = {"none", "first_pose", "posyaw", "se3", "sim3"};
const char* alignment_word(Alignment a);
/// The alignment named `word`; false when there is none.
bool alignment_from_word(const std::string& word, Alignment& out);

/// The `metrics:` block of a configuration (graph.hpp), and the flags of `slvnav evaluate`.
struct TrajectoryMetricsOptions {
  /// ATE is reported for each; the first is the headline (summary.json's ate_* keys, the table's first columns)
  /// and gives RPE its scale (sim3 only). For this project's runs, which start from a declared initial state in
  /// the reference's world frame, none is the honest headline: an alignment would hide the initial error and the
  /// drift that the run is about; posyaw and se3 show how much of the error a frame change would absorb.
  std::vector<Alignment> alignments = {Alignment::kNone, Alignment::kPosYaw, Alignment::kSe3};
  std::size_t align_first_poses = 0;  ///< 0 = no limit
  double align_first_s = 0.0;         ///< 0 = no limit
  std::vector<double> rpe_lengths_m;  ///< empty = rpe_length_fractions of the reference path
  std::vector<double> rpe_length_fractions = {0.1, 0.2, 0.3, 0.4, 0.5};
};

/// One estimate and the reference at its time.
struct PosePair {
  Timestamp t = 0;
  Mat3 C_est = Mat3::Identity();
  Vec3 p_est = Vec3::Zero();
  Mat3 C_ref = Mat3::Identity();
  Vec3 p_ref = Vec3::Zero();
};

/// The pose pairs of one evaluation by index, held or spilled to a file (PairFile), so that the metrics below are
/// one piece of code for both. The metrics read a sequence in order, at a few places at once (RPE at every start
/// and at each length's end), each place through a cursor of its own (trajectory_metrics.cpp): the held pairs
/// themselves when held() gives them, else blocks copied by read(). Not thread-safe.
class PairSequence {
 public:
  virtual ~PairSequence() = default;
  virtual std::size_t size() const = 0;
  /// Copies pairs first .. first + count - 1 (all below size()) to out[0 .. count - 1].
  virtual void read(std::size_t first, std::size_t count, PosePair* out) const = 0;
  /// The pairs in memory, contiguous, or nullptr when they are not (PairFile).
  virtual const PosePair* held() const { return nullptr; }
  /// Pair k (a copy; one read() a call: for a few pairs, not for a pass).
  PosePair at(std::size_t k) const {
    PosePair p;
    read(k, 1, &p);
    return p;
  }
  bool empty() const { return size() == 0; }
};

/// A vector of pairs as a PairSequence (tests, `slvnav evaluate`, a run that keeps its rows).
class PairVector final : public PairSequence {
 public:
  explicit PairVector(const std::vector<PosePair>& pairs) : pairs_(pairs) {}
  std::size_t size() const override { return pairs_.size(); }
  void read(std::size_t first, std::size_t count, PosePair* out) const override;
  const PosePair* held() const override { return pairs_.data(); }

 private:
  const std::vector<PosePair>& pairs_;
};

/// The pairs of the Evaluator of a user's run (comparison.cpp), whose pairs would otherwise grow with the flight (200
/// bytes a pair): held in memory up to `held_limit` pairs, then appended to a file in the system's temporary folder
/// (removed with the object) and read back in blocks (read(): one seek and one fread a block; the metrics' cursors
/// ask for 256 pairs, 50 KiB, at a time). The first pair beyond the limit moves the held ones to the file; appends
/// then go through a buffer of 64 KiB. Append all pairs, then read (the first read() flushes).
class PairFile final : public PairSequence {
 public:
  /// 4096 pairs, 800 KiB: a 300 s flight's 3001 output points at 10 Hz stay in memory, which its metrics then read
  /// in place, with no file and none of the seeks and reads of their cursors (two system calls a block, each a
  /// trap of a virtual machine); a block below glibc's mmap threshold, reused by the next method's pairs.
  static constexpr std::size_t kHeldLimit = 4096;
  explicit PairFile(std::size_t held_limit = kHeldLimit);
  ~PairFile() override;
  PairFile(const PairFile&) = delete;
  PairFile& operator=(const PairFile&) = delete;
  void push_back(const PosePair& p);
  std::size_t size() const override { return count_; }
  void read(std::size_t first, std::size_t count, PosePair* out) const override;
  const PosePair* held() const override { return file_ == nullptr ? held_.data() : nullptr; }
  /// True once the pairs are in the file (more than the limit were appended).
  bool spilled() const { return file_ != nullptr; }

 private:
  std::size_t held_limit_;
  std::vector<PosePair> held_;       ///< every pair while not spilled
  std::string path_;
  std::unique_ptr<char[]> pending_;  ///< records not yet written (a full buffer or the first read() writes them)
  mutable std::size_t pending_bytes_ = 0;
  std::FILE* file_ = nullptr;
  std::size_t count_ = 0;
  mutable std::vector<char> bytes_;  ///< the records of the last read()
  void spill();
  void append(const PosePair& p);
  void flush() const;
};

/// p' = scale R p + t, C' = R C.
struct SimilarityTransform {
  double scale = 1.0;
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
};

struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0, mean = 0.0, median = 0.0, max = 0.0;
};
/// Statistics of non-negative errors (`values` is reordered); all 0 with count 0 when empty.
ErrorStats error_stats(std::vector<double>& values);

/// The error values of one statistic in the order computed (ATE's and RPE's, trajectory_metrics.cpp): held up to
/// `held_limit` values, then written to a file in $TMPDIR (removed with the list) in blocks of that many, so that a
/// ten-hour flight's errors (8 bytes each, a few statistics a method) do not sit in memory.
class ValueList {
 public:
  static constexpr std::size_t kHeldLimit = 8192;  ///< 64 KiB of values
  explicit ValueList(std::size_t held_limit = kHeldLimit);
  ~ValueList();
  ValueList(const ValueList&) = delete;
  ValueList& operator=(const ValueList&) = delete;
  void push_back(double v) {
    held_.push_back(v);
    ++count_;
    if (held_.size() >= held_limit_) spill();
  }
  /// Room for n values (at most the held limit), so that a list of a known length grows without copies.
  void reserve(std::size_t n) { held_.reserve(std::min(n, held_limit_)); }
  std::size_t size() const { return count_; }
  bool spilled() const { return spilled_ > 0; }
  /// Calls f on every value, in order.
  void visit(const std::function<void(double)>& f) const;
  /// The k-th smallest value (0-based, k < size()), as std::nth_element places it.
  double select(std::size_t k) const;

 private:
  friend ErrorStats error_stats(ValueList& values);
  std::size_t held_limit_;
  std::vector<double> held_;  ///< the values after the spilled ones
  std::size_t count_ = 0, spilled_ = 0;
  std::string path_;
  std::FILE* file_ = nullptr;
  void spill();  ///< writes the held values to the file
};

/// error_stats() of a ValueList: the same bits as the vector's (the sums in order; the median sorted in memory while
/// the values are held, by selection once they are spilled).
ErrorStats error_stats(ValueList& values);

struct AteResult {
  Alignment alignment = Alignment::kNone;
  std::string refused;  ///< why it could not be computed ("" = computed)
  std::size_t pairs_aligned = 0;  ///< the alignment window
  SimilarityTransform transform;
  ErrorStats translation_m, rotation_deg;
};

struct RpeLength {
  double length_m = 0.0;
  ErrorStats translation_m, translation_percent, rotation_deg;
};

struct RpeResult {
  std::string refused;  ///< "" = computed
  double path_length_m = 0.0;
  double scale = 1.0;  ///< applied to the estimate's relative translations
  std::vector<RpeLength> lengths;
};

struct TrajectoryMetrics {
  bool computed = false;  ///< false: not asked for (trajectory_metrics() was not run)
  std::string refused;    ///< the whole evaluation refused (too few pairs); "" otherwise
  std::size_t pairs = 0;
  double duration_s = 0.0;  ///< first to last pair
  std::vector<AteResult> ate;  ///< one per options.alignments entry
  RpeResult rpe;
};

/// The number of leading pairs the alignment is estimated from (see the file comment).
std::size_t alignment_window(const std::vector<PosePair>& pairs, const TrajectoryMetricsOptions& options);

/// The alignment from pairs[0 .. window-1]; throws RuntimeError when it is refused (see the file comment).
SimilarityTransform align(const std::vector<PosePair>& pairs, Alignment alignment, std::size_t window);

/// ATE of `pairs` after `alignment`; throws RuntimeError when the alignment is refused.
AteResult absolute_trajectory_error(const std::vector<PosePair>& pairs, Alignment alignment,
                                    const TrajectoryMetricsOptions& options);

/// RPE of `pairs` (translations of the estimate scaled by `scale`); throws RuntimeError on a zero-length path.
RpeResult relative_pose_error(const std::vector<PosePair>& pairs, const TrajectoryMetricsOptions& options,
                              double scale = 1.0);

/// Every metric of `options`. Never throws for a refused part: it is recorded in its `refused` (fewer than 3
/// pairs refuses the whole, in TrajectoryMetrics::refused), so that one degenerate method does not stop a
/// comparison of many.
TrajectoryMetrics trajectory_metrics(const std::vector<PosePair>& pairs, const TrajectoryMetricsOptions& options);
/// The same on a PairSequence (each function above takes one as well): the same bits for the same pairs.
TrajectoryMetrics trajectory_metrics(const PairSequence& pairs, const TrajectoryMetricsOptions& options);
std::size_t alignment_window(const PairSequence& pairs, const TrajectoryMetricsOptions& options);
SimilarityTransform align(const PairSequence& pairs, Alignment alignment, std::size_t window);
AteResult absolute_trajectory_error(const PairSequence& pairs, Alignment alignment,
                                    const TrajectoryMetricsOptions& options);
RpeResult relative_pose_error(const PairSequence& pairs, const TrajectoryMetricsOptions& options, double scale = 1.0);

/// The compact text tables (ATE RMSE per alignment; RPE mean per length) of table.txt and the console, for
/// `compare` and `slvnav evaluate` (output.cpp). `names[k]` labels `metrics[k]`; a row whose metrics were not
/// computed is left out; refusals are listed below the tables. "" when no row was computed.
std::string format_trajectory_metrics(const std::vector<std::string>& names,
                                      const std::vector<const TrajectoryMetrics*>& metrics,
                                      const TrajectoryMetricsOptions& options);

}  // namespace slvnav::engine
