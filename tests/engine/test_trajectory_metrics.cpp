// ATE and RPE (engine/include/slvnav/engine/trajectory_metrics.hpp): each alignment recovers a known transform,
// the refusals say why, RPE matches hand-computed values on constructed trajectories, and the `metrics:` block of a
// configuration is read and checked with file:line:col. The cross-check against an independent implementation
// on a recorded trajectory is tests/metrics (numpy).
#include "test_support.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/evaluation.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/trajectory_metrics.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <iterator>
#include <random>

namespace slvnav::engine {
namespace {

/// A reference that moves in all three axes (so that no alignment is degenerate) and turns, n poses at 10 Hz.
std::vector<PosePair> reference_only(std::size_t n) {
  std::vector<PosePair> pairs;
  for (std::size_t k = 0; k < n; ++k) {
    const double s = 0.1 * static_cast<double>(k);
    PosePair p;
    p.t = from_seconds(s);
    p.p_ref = Vec3(10.0 * std::cos(0.3 * s), 6.0 * std::sin(0.5 * s), 0.4 * s + std::sin(1.1 * s));
    p.C_ref = dcm_from_euler(0.1 * std::sin(s), 0.05 * std::cos(0.7 * s), 0.3 * s);
    pairs.push_back(p);
  }
  return pairs;
}

/// The estimate in a world that `s` maps onto the reference's: x_est = S^-1 (x_ref), so that align() must
/// return `s` itself.
std::vector<PosePair> estimated_through(const SimilarityTransform& s, std::size_t n) {
  std::vector<PosePair> pairs = reference_only(n);
  for (PosePair& p : pairs) {
    p.p_est = s.R.transpose() * (p.p_ref - s.t) / s.scale;
    p.C_est = s.R.transpose() * p.C_ref;
  }
  return pairs;
}

SimilarityTransform transform(double scale, const Mat3& R, const Vec3& t) {
  SimilarityTransform s;
  s.scale = scale;
  s.R = R;
  s.t = t;
  return s;
}

void expect_transform(const SimilarityTransform& got, const SimilarityTransform& want, double tol) {
  EXPECT_NEAR(got.scale, want.scale, tol);
  EXPECT_LT((got.R - want.R).cwiseAbs().maxCoeff(), tol) << got.R;
  EXPECT_LT((got.t - want.t).cwiseAbs().maxCoeff(), tol) << got.t.transpose();
}

TrajectoryMetricsOptions with_alignment(Alignment a) {
  TrajectoryMetricsOptions o;
  o.alignments = {a};
  return o;
}

TEST(TrajectoryMetrics, Sim3RecoversAKnownSimilarity) {
  const SimilarityTransform want = transform(1.37, dcm_from_euler(0.4, -0.2, 2.1), Vec3(5.0, -3.0, 12.0));
  const std::vector<PosePair> pairs = estimated_through(want, 200);
  expect_transform(align(pairs, Alignment::kSim3, pairs.size()), want, 1e-9);
  const AteResult ate = absolute_trajectory_error(pairs, Alignment::kSim3, with_alignment(Alignment::kSim3));
  EXPECT_LT(ate.translation_m.max, 1e-9);
  EXPECT_LT(ate.rotation_deg.max, 1e-6);
  EXPECT_EQ(ate.translation_m.count, 200u);
  EXPECT_EQ(ate.pairs_aligned, 200u);
}

TEST(TrajectoryMetrics, Se3RecoversARigidTransformAndLeavesAScaleErrorVisible) {
  const SimilarityTransform rigid = transform(1.0, dcm_from_euler(-0.3, 0.25, -1.2), Vec3(-4.0, 8.0, 1.5));
  const std::vector<PosePair> pairs = estimated_through(rigid, 200);
  expect_transform(align(pairs, Alignment::kSe3, pairs.size()), rigid, 1e-9);
  // A scale error: se3 keeps scale 1 and leaves an error, sim3 recovers the scale.
  const SimilarityTransform scaled = transform(0.8, rigid.R, rigid.t);
  const std::vector<PosePair> shrunk = estimated_through(scaled, 200);
  const SimilarityTransform se3 = align(shrunk, Alignment::kSe3, shrunk.size());
  EXPECT_EQ(se3.scale, 1.0);
  EXPECT_GT(absolute_trajectory_error(shrunk, Alignment::kSe3, with_alignment(Alignment::kSe3)).translation_m.rmse,
            0.5);
  expect_transform(align(shrunk, Alignment::kSim3, shrunk.size()), scaled, 1e-9);
}

TEST(TrajectoryMetrics, PosYawRecoversAYawAndATranslation) {
  const SimilarityTransform yaw = transform(1.0, rot_z(-2.5), Vec3(3.0, 4.0, -7.0));
  const std::vector<PosePair> pairs = estimated_through(yaw, 200);
  expect_transform(align(pairs, Alignment::kPosYaw, pairs.size()), yaw, 1e-9);
  EXPECT_LT(absolute_trajectory_error(pairs, Alignment::kPosYaw, with_alignment(Alignment::kPosYaw)).translation_m.max,
            1e-9);
  // A roll of the world is outside posyaw's 4 degrees of freedom: it stays in the error, se3 removes it.
  const std::vector<PosePair> tilted = estimated_through(transform(1.0, rot_x(0.1) * rot_z(0.5), Vec3::Zero()), 200);
  const SimilarityTransform py = align(tilted, Alignment::kPosYaw, tilted.size());
  EXPECT_LT(std::abs(py.R(2, 0)) + std::abs(py.R(2, 1)) + std::abs(py.R(0, 2)) + std::abs(py.R(1, 2)), 1e-15);
  const AteResult tilted_ate = absolute_trajectory_error(tilted, Alignment::kPosYaw, with_alignment(Alignment::kPosYaw));
  // The angle of Rz(a) Rx(0.1) is at least 0.1 rad whatever a.
  EXPECT_GT(tilted_ate.rotation_deg.median, 0.1 * kRadToDeg - 1e-9);
  EXPECT_LT(absolute_trajectory_error(tilted, Alignment::kSe3, with_alignment(Alignment::kSe3)).rotation_deg.max, 1e-6);
}

TEST(TrajectoryMetrics, FirstPoseMapsTheFirstEstimateOntoTheFirstReference) {
  const SimilarityTransform want = transform(1.0, dcm_from_euler(0.7, -0.4, 1.9), Vec3(1.0, 2.0, 3.0));
  std::vector<PosePair> pairs = estimated_through(want, 50);
  // Later poses drift: first_pose still takes the first pair only.
  for (std::size_t k = 1; k < pairs.size(); ++k) pairs[k].p_est += Vec3(0.01, 0.0, 0.0) * static_cast<double>(k);
  expect_transform(align(pairs, Alignment::kFirstPose, pairs.size()), want, 1e-9);
  const AteResult ate = absolute_trajectory_error(pairs, Alignment::kFirstPose, with_alignment(Alignment::kFirstPose));
  // The drift of pose k is 0.01 k m in the estimate's world, the same length in the reference's.
  EXPECT_NEAR(ate.translation_m.max, 0.49, 1e-9);
  EXPECT_NEAR(ate.translation_m.mean, 0.01 * 49.0 / 2.0, 1e-9);
}

TEST(TrajectoryMetrics, NoneScoresTheEstimateAsItIs) {
  std::vector<PosePair> pairs = reference_only(4);
  for (PosePair& p : pairs) {
    p.C_est = rot_z(2.0 * kDegToRad) * p.C_ref;
    p.p_est = p.p_ref;
  }
  pairs[0].p_est += Vec3(3.0, 4.0, 0.0);  // 5 m
  pairs[1].p_est += Vec3(0.0, 0.0, -1.0);  // 1 m
  const AteResult ate = absolute_trajectory_error(pairs, Alignment::kNone, with_alignment(Alignment::kNone));
  EXPECT_EQ(ate.pairs_aligned, 0u);
  EXPECT_DOUBLE_EQ(ate.translation_m.rmse, std::sqrt(26.0 / 4.0));
  EXPECT_DOUBLE_EQ(ate.translation_m.mean, 1.5);
  EXPECT_DOUBLE_EQ(ate.translation_m.median, 0.5);  // (0 + 1) / 2: the mean of the two middle values
  EXPECT_DOUBLE_EQ(ate.translation_m.max, 5.0);
  EXPECT_NEAR(ate.rotation_deg.rmse, 2.0, 1e-9);
}

TEST(TrajectoryMetrics, TheAlignmentWindowIsTheTighterOfPosesAndSeconds) {
  const SimilarityTransform want = transform(1.0, rot_z(0.8), Vec3(2.0, -1.0, 0.5));
  std::vector<PosePair> pairs = estimated_through(want, 100);
  // After 2 s (pair 20 on) the estimate is 1 m off in height: a window of the first 20 pairs still recovers `want`.
  for (std::size_t k = 20; k < pairs.size(); ++k) pairs[k].p_est.z() += 1.0;
  TrajectoryMetricsOptions o = with_alignment(Alignment::kSe3);
  o.align_first_poses = 50;
  o.align_first_s = 1.9;  // pairs 0 .. 19 (t = 0 .. 1.9 s)
  EXPECT_EQ(alignment_window(pairs, o), 20u);
  const AteResult ate = absolute_trajectory_error(pairs, Alignment::kSe3, o);
  EXPECT_EQ(ate.pairs_aligned, 20u);
  expect_transform(ate.transform, want, 1e-9);
  EXPECT_NEAR(ate.translation_m.max, 1.0, 1e-9);
  o.align_first_s = 0.0;
  o.align_first_poses = 10;
  EXPECT_EQ(alignment_window(pairs, o), 10u);
  o.align_first_poses = 0;
  EXPECT_EQ(alignment_window(pairs, o), 100u);
  // All 100 pairs: the offset of the later ones pulls the alignment away from `want`.
  EXPECT_GT((align(pairs, Alignment::kSe3, 100).t - want.t).norm(), 0.1);
}

std::string refusal(const std::vector<PosePair>& pairs, Alignment a, std::size_t window) {
  try {
    align(pairs, a, window);
  } catch (const RuntimeError& e) {
    return e.what();
  }
  return "";
}

TEST(TrajectoryMetrics, DegenerateAlignmentsAreRefusedSayingWhy) {
  const std::vector<PosePair> pairs = estimated_through(transform(1.0, Mat3::Identity(), Vec3::Zero()), 50);
  EXPECT_EQ(refusal(pairs, Alignment::kSe3, 2),
            "alignment se3: the alignment window holds 2 pair(s), fewer than 3 (align_first_poses / align_first_s)");
  EXPECT_EQ(refusal(pairs, Alignment::kNone, 0), "");  // none needs no pairs
  // Estimates on a line (the x axis): the rotation about it is free.
  std::vector<PosePair> line = pairs;
  for (std::size_t k = 0; k < line.size(); ++k) line[k].p_est = Vec3(static_cast<double>(k), 0.0, 0.0);
  for (Alignment a : {Alignment::kSe3, Alignment::kSim3}) {
    const std::string e = refusal(line, a, line.size());
    EXPECT_NE(e.find("lie on a line or a point"), std::string::npos) << e;
    EXPECT_NE(e.find(std::string("alignment ") + alignment_word(a)), std::string::npos) << e;
  }
  EXPECT_EQ(refusal(line, Alignment::kPosYaw, line.size()), "");  // a horizontal line fixes the yaw
  // Straight up: no horizontal extent, so no yaw.
  std::vector<PosePair> vertical = pairs;
  for (std::size_t k = 0; k < vertical.size(); ++k) vertical[k].p_est = Vec3(1.0, 2.0, static_cast<double>(k));
  EXPECT_NE(refusal(vertical, Alignment::kPosYaw, vertical.size()).find("no horizontal extent"), std::string::npos);
}

TEST(TrajectoryMetrics, RefusedPartsAreRecordedNotThrown) {
  TrajectoryMetricsOptions o;
  o.alignments = {Alignment::kNone, Alignment::kSe3};
  const TrajectoryMetrics two = trajectory_metrics(reference_only(2), o);
  EXPECT_TRUE(two.computed);
  EXPECT_EQ(two.refused, "trajectory metrics need at least 3 estimates inside the reference's span, got 2");
  EXPECT_TRUE(two.ate.empty());
  // A reference that does not move: ATE without alignment is defined; se3 (the reference a point) and RPE over
  // travelled distance are not.
  std::vector<PosePair> still = reference_only(10);
  for (std::size_t k = 0; k < still.size(); ++k) {
    still[k].p_ref = Vec3(1.0, 1.0, 1.0);
    still[k].p_est = Vec3(static_cast<double>(k), static_cast<double>(k * k), 0.0);
  }
  const TrajectoryMetrics m = trajectory_metrics(still, o);
  EXPECT_EQ(m.refused, "");
  ASSERT_EQ(m.ate.size(), 2u);
  EXPECT_EQ(m.ate[0].refused, "");
  EXPECT_NE(m.ate[1].refused.find("alignment se3: the estimate's or the reference's positions in the alignment "
                                   "window lie on a line or a point"),
            std::string::npos) << m.ate[1].refused;
  EXPECT_NE(m.rpe.refused.find("the reference path is 0 m long over the 10 pairs"), std::string::npos) << m.rpe.refused;
  const std::string table = format_trajectory_metrics({"still"}, {&m}, o);
  EXPECT_NE(table.find("still: relative pose error: the reference path is 0 m long"), std::string::npos) << table;
}

/// The reference along x at 1 m per pair (pairs 0 .. 10), attitude identity; the estimate as `est` says.
std::vector<PosePair> straight(const std::function<void(std::size_t, PosePair&)>& est) {
  std::vector<PosePair> pairs(11);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    pairs[k].t = from_seconds(static_cast<double>(k));
    pairs[k].p_ref = Vec3(static_cast<double>(k), 0.0, 0.0);
    pairs[k].p_est = pairs[k].p_ref;
    est(k, pairs[k]);
  }
  return pairs;
}

TEST(TrajectoryMetrics, RpeOfAScaleErrorIsItsShareOfTheLength) {
  // The estimate travels 1.1 m per metre: over every 2 m of reference it is 0.2 m long, 10 %.
  const std::vector<PosePair> pairs =
      straight([](std::size_t k, PosePair& p) { p.p_est = Vec3(1.1 * static_cast<double>(k), 0.0, 0.0); });
  TrajectoryMetricsOptions o;
  o.rpe_lengths_m = {2.0};
  const RpeResult r = relative_pose_error(pairs, o);
  EXPECT_DOUBLE_EQ(r.path_length_m, 10.0);
  ASSERT_EQ(r.lengths.size(), 1u);
  const RpeLength& l = r.lengths[0];
  EXPECT_EQ(l.translation_m.count, 9u);  // starts 0 .. 8, each ending 2 pairs later
  EXPECT_NEAR(l.translation_m.mean, 0.2, 1e-12);
  EXPECT_NEAR(l.translation_m.max, 0.2, 1e-12);
  EXPECT_NEAR(l.translation_percent.mean, 10.0, 1e-10);
  EXPECT_EQ(l.rotation_deg.max, 0.0);
  // Sim3's scale applied to the estimate's relative motion removes the error.
  const RpeResult scaled = relative_pose_error(pairs, o, 1.0 / 1.1);
  EXPECT_LT(scaled.lengths[0].translation_m.max, 1e-12);
}

TEST(TrajectoryMetrics, RpeOfAHeadingDriftTurnsTheRelativeMotion) {
  // The estimate's heading drifts 1 deg per pair at the right positions: over 2 m from pair i its relative
  // rotation is 2 deg too much, and the 2 m it sees in its body frame at i are turned by i deg:
  // |Rz(-i deg) (2, 0, 0) - (2, 0, 0)| = 4 sin(i deg / 2).
  const std::vector<PosePair> pairs =
      straight([](std::size_t k, PosePair& p) { p.C_est = rot_z(static_cast<double>(k) * kDegToRad); });
  TrajectoryMetricsOptions o;
  o.rpe_lengths_m = {2.0};
  const RpeLength l = relative_pose_error(pairs, o).lengths[0];
  ASSERT_EQ(l.rotation_deg.count, 9u);
  EXPECT_NEAR(l.rotation_deg.mean, 2.0, 1e-9);
  EXPECT_NEAR(l.rotation_deg.max, 2.0, 1e-9);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i <= 8; ++i) {
    const double e = 4.0 * std::sin(0.5 * i * kDegToRad);
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(l.translation_m.mean, sum / 9.0, 1e-12);
  EXPECT_NEAR(l.translation_m.rmse, std::sqrt(sum2 / 9.0), 1e-12);
  EXPECT_NEAR(l.translation_m.max, 4.0 * std::sin(4.0 * kDegToRad), 1e-12);
  EXPECT_NEAR(l.translation_m.median, 4.0 * std::sin(2.0 * kDegToRad), 1e-12);  // i = 4
}

TEST(TrajectoryMetrics, RpeEndsAreTheClosestDistanceWithinAFifthOfTheLength) {
  const std::vector<PosePair> pairs = straight([](std::size_t, PosePair&) {});
  TrajectoryMetricsOptions o;
  // 2.45 m: the end 2 pairs on misses by 0.45 m < 0.49 m; 2.5 m: both neighbours miss by 0.5 m = a fifth, too much;
  // 20 m: longer than the path.
  o.rpe_lengths_m = {2.45, 2.5, 20.0};
  const RpeResult r = relative_pose_error(pairs, o);
  ASSERT_EQ(r.lengths.size(), 3u);
  EXPECT_EQ(r.lengths[0].translation_m.count, 9u);
  EXPECT_EQ(r.lengths[1].translation_m.count, 0u);
  EXPECT_EQ(r.lengths[2].translation_m.count, 0u);
  // The default lengths: 10 .. 50 % of the 10 m path.
  o.rpe_lengths_m.clear();
  const RpeResult d = relative_pose_error(pairs, o);
  ASSERT_EQ(d.lengths.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_DOUBLE_EQ(d.lengths[k].length_m, static_cast<double>(k + 1));
    EXPECT_EQ(d.lengths[k].translation_m.count, 10u - k);
  }
  // A hover repeats a distance: D = 0 1 2 3 3 3 3 3 3 4 5. Over 3 m, start 0 ends at pair 3, the first at 3 m
  // (pair 4, also at 3 m, holds an estimate 5 m off, which would show); starts 1 and 2 end at 4 and 5 m; later
  // starts have no end within 0.6 m.
  std::vector<PosePair> hover = straight([](std::size_t, PosePair&) {});
  for (std::size_t k = 0; k < hover.size(); ++k) {
    const double x = static_cast<double>(k);
    hover[k].p_ref.x() = std::min(x, 3.0) + std::max(0.0, x - 8.0);
    hover[k].p_est = hover[k].p_ref;
  }
  hover[4].p_est.y() += 5.0;
  o.rpe_lengths_m = {3.0};
  const RpeLength h = relative_pose_error(hover, o).lengths[0];
  EXPECT_EQ(h.translation_m.count, 3u);
  EXPECT_EQ(h.translation_m.max, 0.0);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_stats(const ErrorStats& a, const ErrorStats& b) {
  return a.count == b.count && same_bits(a.rmse, b.rmse) && same_bits(a.mean, b.mean) &&
         same_bits(a.median, b.median) && same_bits(a.max, b.max);
}

/// RPE as its definition reads (trajectory_metrics.hpp), without the engine's sliding ends: for each length and
/// each start i, every pair j >= i is tried and the first of the closest kept; the errors are the same expressions.
std::vector<RpeLength> rpe_by_search(const std::vector<PosePair>& pairs, const std::vector<double>& lengths,
                                     double scale) {
  std::vector<double> D(pairs.size(), 0.0);
  for (std::size_t k = 1; k < pairs.size(); ++k) D[k] = D[k - 1] + (pairs[k].p_ref - pairs[k - 1].p_ref).norm();
  std::vector<RpeLength> out;
  for (double d : lengths) {
    std::vector<double> et, ep, er;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const double target = D[i] + d;
      std::size_t j = pairs.size();
      double best = 0.2 * d;
      for (std::size_t k = i; k < pairs.size(); ++k) {
        const double miss = std::abs(D[k] - target);
        if (miss < best) {
          best = miss;
          j = k;
        }
      }
      if (j == pairs.size()) continue;
      const PosePair &a = pairs[i], &b = pairs[j];
      const Mat3 dC_est = a.C_est.transpose() * b.C_est, dC_ref = a.C_ref.transpose() * b.C_ref;
      const Vec3 dp_est = scale * (a.C_est.transpose() * (b.p_est - a.p_est));
      const Vec3 dp_ref = a.C_ref.transpose() * (b.p_ref - a.p_ref);
      const double e = (dC_ref.transpose() * (dp_est - dp_ref)).norm();
      et.push_back(e);
      ep.push_back(100.0 * e / d);
      er.push_back(so3_log(dC_ref.transpose() * dC_est).norm() * kRadToDeg);
    }
    RpeLength r;
    r.length_m = d;
    r.translation_m = error_stats(et);
    r.translation_percent = error_stats(ep);
    r.rotation_deg = error_stats(er);
    out.push_back(r);
  }
  return out;
}

TEST(TrajectoryMetrics, RpeEqualsASearchOfEveryEndBitForBit) {
  // Random walks with hovers (runs of one position, which repeat a distance), steps from millimetres to metres,
  // and lengths from a step to more than the path: the engine's ends and statistics equal the search's bit for
  // bit, from a vector and from a PairFile. A sliding end that lagged or overtook the search would change a count
  // or a statistic of some length here.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<PosePair> pairs;
    PairFile spilled(0);  // every pair in the file
    Vec3 p = Vec3::Zero();
    Mat3 C = Mat3::Identity();
    const std::size_t n = 300 + 250 * static_cast<std::size_t>(trial);
    for (std::size_t k = 0; k < n; ++k) {
      const bool hover = (k / 40) % 3 == 1;
      const double step = trial % 2 == 0 ? 0.5 : (u(rng) > 0.0 ? 0.002 : 2.0);
      if (!hover) p += step * Vec3(u(rng), u(rng), 0.3 * u(rng));
      C = C * so3_exp(0.05 * Vec3(u(rng), u(rng), u(rng)));
      PosePair q;
      q.t = from_seconds(0.1 * static_cast<double>(k));
      q.p_ref = p;
      q.C_ref = C;
      q.p_est = 1.02 * p + 0.1 * Vec3(u(rng), u(rng), u(rng));
      q.C_est = so3_exp(0.01 * Vec3(u(rng), u(rng), u(rng))) * C;
      pairs.push_back(q);
      spilled.push_back(q);
    }
    TrajectoryMetricsOptions o;
    o.rpe_length_fractions = {0.001, 0.05, 0.1, 0.3, 0.5, 0.9, 1.5};
    const double scale = trial == 3 ? 1.0 / 1.02 : 1.0;
    const RpeResult got = relative_pose_error(pairs, o, scale);
    ASSERT_TRUE(spilled.spilled());
    const RpeResult from_file = relative_pose_error(spilled, o, scale);
    std::vector<double> lengths;
    for (const RpeLength& l : got.lengths) lengths.push_back(l.length_m);
    lengths.push_back(got.path_length_m * 0.999);  // the last start's end only
    o.rpe_lengths_m = lengths;
    const RpeResult given = relative_pose_error(pairs, o, scale);
    const std::vector<RpeLength> want = rpe_by_search(pairs, lengths, scale);
    ASSERT_EQ(given.lengths.size(), want.size());
    ASSERT_EQ(got.lengths.size(), want.size() - 1);
    std::size_t formed = 0;
    for (std::size_t i = 0; i < want.size(); ++i) {
      for (const RpeResult* r : {&given, &got, &from_file}) {
        if (r != &given && i + 1 == want.size()) continue;
        const RpeLength& l = r->lengths[i];
        EXPECT_TRUE(same_bits(l.length_m, want[i].length_m)) << trial << " " << i;
        EXPECT_TRUE(same_stats(l.translation_m, want[i].translation_m))
            << "trial " << trial << " length " << want[i].length_m << ": " << l.translation_m.count << " pairs, "
            << want[i].translation_m.count << " by the search";
        EXPECT_TRUE(same_stats(l.translation_percent, want[i].translation_percent)) << trial << " " << i;
        EXPECT_TRUE(same_stats(l.rotation_deg, want[i].rotation_deg)) << trial << " " << i;
      }
      formed += want[i].translation_m.count;
    }
    EXPECT_GT(want[1].translation_m.count, n * 4 / 5) << trial;  // 5 % of the path: most starts have an end
    EXPECT_EQ(want[want.size() - 2].translation_m.count, 0u) << trial;  // 1.5 paths: none
    EXPECT_GT(formed, n) << trial;
  }
}

TEST(TrajectoryMetrics, AlignmentWordsRoundTrip) {
  for (std::size_t i = 0; i < std::size(kAlignmentWords); ++i) {
    Alignment a;
    ASSERT_TRUE(alignment_from_word(kAlignmentWords[i], a));
    EXPECT_EQ(std::string(alignment_word(a)), kAlignmentWords[i]);
  }
  Alignment a;
  EXPECT_FALSE(alignment_from_word("SE3", a));
}

using testing::plan_from_text;

/// The messages of a configuration whose second line is `metrics` (so its marks are inline.yaml:2:<col>).
std::string config_error(const std::string& metrics, const PluginRegistry& r) {
  return testing::config_error("schema_version: 1\n" + metrics + "\nscenario:\n  truth: {type: test_truth}\n"
                               "reference: truth\nmethods:\n  m: {pose_channel: truth}\n", r);
}

TEST(TrajectoryMetrics, TheMetricsBlockIsReadWithItsUnits) {
  PluginRegistry r = testing::test_registry();
  const RunPlan plan = plan_from_text(
      "schema_version: 1\nmetrics: {alignment: [sim3, none], align_first_poses: 7, align_first_s: 2.5, "
      "rpe_lengths_m: [1, 2.5]}\nscenario:\n  truth: {type: test_truth}\nreference: truth\nmethods:\n"
      "  m: {pose_channel: truth}\n", r);
  EXPECT_EQ(plan.metrics.alignments, (std::vector<Alignment>{Alignment::kSim3, Alignment::kNone}));
  EXPECT_EQ(plan.metrics.align_first_poses, 7u);
  EXPECT_EQ(plan.metrics.align_first_s, 2.5);
  EXPECT_EQ(plan.metrics.rpe_lengths_m, (std::vector<double>{1.0, 2.5}));
  const RunPlan scalar = plan_from_text(
      "schema_version: 1\nmetrics: {alignment: posyaw, rpe_length_fractions: [0.5]}\nscenario:\n"
      "  truth: {type: test_truth}\nreference: truth\nmethods:\n  m: {pose_channel: truth}\n", r);
  EXPECT_EQ(scalar.metrics.alignments, (std::vector<Alignment>{Alignment::kPosYaw}));
  EXPECT_EQ(scalar.metrics.rpe_length_fractions, (std::vector<double>{0.5}));
  const RunPlan defaults = plan_from_text(
      "schema_version: 1\nscenario:\n  truth: {type: test_truth}\nreference: truth\nmethods:\n"
      "  m: {pose_channel: truth}\n", r);
  EXPECT_EQ(defaults.metrics.alignments,
            (std::vector<Alignment>{Alignment::kNone, Alignment::kPosYaw, Alignment::kSe3}));
  EXPECT_TRUE(defaults.metrics.rpe_lengths_m.empty());
}

TEST(TrajectoryMetrics, ABadMetricsBlockIsAConfigurationErrorAtItsPosition) {
  PluginRegistry r = testing::test_registry();
  std::string e = config_error("metrics: {alignment: [none, se4]}", r);
  EXPECT_NE(e.find("inline.yaml:2:29: error: metrics.alignment: unknown alignment 'se4'; did you mean 'se3'? (none, "
                   "first_pose, posyaw, se3, sim3)"),
            std::string::npos) << e;
  e = config_error("metrics: {alignment: [se3, se3]}", r);
  EXPECT_NE(e.find("inline.yaml:2:28: error: metrics.alignment: 'se3' is listed twice"), std::string::npos) << e;
  e = config_error("metrics: {alignment: []}", r);
  EXPECT_NE(e.find("inline.yaml:2:22: error: metrics.alignment: expected an alignment or a list of them"),
            std::string::npos) << e;
  e = config_error("metrics: {alignment: [{a: 1}]}", r);
  EXPECT_NE(e.find("inline.yaml:2:23: error: metrics.alignment: expected an alignment word, got a map"), std::string::npos) << e;
  e = config_error("metrics: {rpe_lengths_m: [10, -1]}", r);
  EXPECT_NE(e.find("inline.yaml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("rpe_lengths_m"), std::string::npos) << e;
  e = config_error("metrics: {align_first: 3}", r);
  EXPECT_NE(e.find("inline.yaml:2:11:"), std::string::npos) << e;
  EXPECT_NE(e.find("align_first_s"), std::string::npos) << e;
  e = config_error("metrics: {rpe_length_fractions: [0.5, 1.5]}", r);
  EXPECT_NE(e.find("rpe_length_fractions"), std::string::npos) << e;
  e = config_error("metrics: {align_first_poses: 2.5}", r);
  EXPECT_NE(e.find("align_first_poses"), std::string::npos) << e;
  e = config_error("metrics: [none]", r);
  EXPECT_NE(e.find("inline.yaml:2:10:"), std::string::npos) << e;
}

TEST(TrajectoryMetrics, AComparisonScoresEveryMethodAndTabulatesIt) {
  PluginRegistry r = testing::test_registry();
  // test_truth is a straight line: se3 is refused (recorded and listed under the table), none and posyaw are not.
  const RunPlan plan = plan_from_text(
      "schema_version: 1\nmetrics: {rpe_lengths_m: [2]}\nscenario:\n  truth: {type: test_truth}\n"
      "reference: truth\nmethods:\n  m: {pose_channel: truth}\n", r);
  const ComparisonResult c = run_comparison(plan, r, {}, 1);
  const TrajectoryMetrics& m = c.evaluations[0].trajectory;
  ASSERT_TRUE(m.computed);
  EXPECT_EQ(m.pairs, c.evaluations[0].series.size());
  ASSERT_EQ(m.ate.size(), 3u);
  EXPECT_EQ(m.ate[0].translation_m.max, 0.0);
  EXPECT_EQ(m.ate[1].refused, "");
  EXPECT_NE(m.ate[2].refused.find("alignment se3: the estimate's or the reference's positions"), std::string::npos) << m.ate[2].refused;
  ASSERT_EQ(m.rpe.lengths.size(), 1u);
  EXPECT_GT(m.rpe.lengths[0].translation_m.count, 0u);
  EXPECT_EQ(m.rpe.lengths[0].translation_m.max, 0.0);
  const std::string table = format_metrics_table(plan, c, {});
  EXPECT_NE(table.find("ATE RMSE"), std::string::npos) << table;
  EXPECT_NE(table.find("m: alignment se3:"), std::string::npos) << table;
  EXPECT_NE(table.find("n/a"), std::string::npos) << table;
}

}  // namespace
}  // namespace slvnav::engine
