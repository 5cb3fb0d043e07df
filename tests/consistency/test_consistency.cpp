// Filter consistency as the falsifiable check (docs/math.md §5.4, §10): over 20 seeds of the first 120 s of the simulated
// flight, the KF with the consistent models (relative_pose_clone, floor_pattern_pose) keeps its NEES and NIS under
// their chi-square bounds, while the KF with the paper's relative-as-absolute model does not; the absolute model
// also recovers from a 0.4 m / 20 deg initial error when its prior singles out the cell, and declines (saying so)
// when it does not. Runs the real plugins through run_comparison.
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/plugin_registry.hpp>
#include <slvnav_filters/error_state_filter.hpp>
#include <slvnav_slv_models/relative_pose_clone.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

namespace slvnav::engine {
namespace {

using slv_models::kFramePixels;
using slv_models::kPairRows;
using slv_models::kSingleRows;

constexpr int kSeeds = 20;

/// Chi-square bounds (probabilities 0.999 and 0.001) of the mean of n independent chi-square(dof) samples.
double mean_upper_bound_of(int dof, long n) {
  return filters::chi_square_quantile(static_cast<int>(dof * n), 0.999) / static_cast<double>(n);
}
double mean_lower_bound_of(int dof, long n) {
  return filters::chi_square_quantile(static_cast<int>(dof * n), 0.001) / static_cast<double>(n);
}

struct Stats {
  double nees_att_sum = 0.0, nees_pos_sum = 0.0;
  int runs = 0;
  std::map<int, double> nis_sum;  ///< per measurement dimension, over every formed update (accepted or gated)
  std::map<int, long> nis_count;
  int recovered = 0;  ///< runs whose last 60 s stay within 0.3 deg heading and 0.15 m horizontal error
  int heading_recovered = 0;  ///< runs whose last 60 s stay within 0.3 deg heading error
  std::int64_t commits = 0;   ///< floor_pattern_pose's association commits over all runs
  int warned = 0;             ///< runs with a warning that no floor cell was acquired
  int committed_unrecovered = 0;  ///< runs that committed a cell and did not recover (a wrong cell kept)
  int declined_warned = 0;        ///< runs that never committed, with the warning
  double recovery_heading_max = 0.0, recovery_position_max = 0.0;  ///< over the recovered runs
};

class Consistency : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    registry_ = new PluginRegistry();
    registry_->add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
    registry_->load();
    registry_->throw_if_errors();
    const RunPlan plan = build_plan(std::string(SLVNAV_SOURCE_DIR) + "/tests/consistency/data/consistency.yaml",
                                    *registry_);
    stats_ = new std::map<std::string, Stats>();
    std::vector<int> methods;  // every method but ins_only (only there to be inherited)
    for (std::size_t i = 0; i < plan.methods.size(); ++i) {
      if (plan.methods[i].name != "ins_only") methods.push_back(static_cast<int>(i));
    }
    for (int k = 0; k < kSeeds; ++k) {
      const RunPlan p = with_seed(plan, monte_carlo_seed(plan.seed, k));
      const ComparisonResult r = run_comparison(p, *registry_, methods, 2);
      for (std::size_t m = 0; m < r.methods.size(); ++m) {
        Stats& s = (*stats_)[r.methods[m].name];
        const Evaluation& e = r.evaluations[m];
        if (e.mean_nees_att < 0.0) continue;
        s.nees_att_sum += e.mean_nees_att;
        s.nees_pos_sum += e.mean_nees_pos;
        ++s.runs;
        for (const UpdateRecord& u : r.methods[m].updates) {
          if (!u.formed || u.result.dim == 0) continue;
          s.nis_sum[u.result.dim] += u.result.nis;
          ++s.nis_count[u.result.dim];
        }
        // Recovery: errors over the last 60 s of the run.
        const Timestamp t_end = e.series.empty() ? 0 : e.series.back().t;
        double heading = 0.0, horizontal = 0.0;
        for (const ErrorSample& x : e.series) {
          if (x.t < t_end - from_seconds(60.0)) continue;
          heading = std::max(heading, std::abs(x.e[2]));
          horizontal = std::max(horizontal, std::hypot(x.e[3], x.e[4]));
        }
        if (heading < 0.3) ++s.heading_recovered;
        const auto& counters = r.methods[m].report.counters;
        std::int64_t commits = 0;
        if (auto it = counters.find("association_commits"); it != counters.end()) commits = it->second;
        s.commits += commits;
        bool warned = false;
        for (const std::string& w : r.methods[m].report.warnings)
          if (w.find("no floor cell acquired") != std::string::npos) warned = true;
        s.warned += warned ? 1 : 0;
        const bool recovered = heading < 0.3 && horizontal < 0.15;
        if (commits > 0 && !recovered) ++s.committed_unrecovered;
        if (commits == 0 && warned) ++s.declined_warned;
        if (heading < 0.3 && horizontal < 0.15) {
          ++s.recovered;
          s.recovery_heading_max = std::max(s.recovery_heading_max, heading);
          s.recovery_position_max = std::max(s.recovery_position_max, horizontal);
        }
      }
    }
  }
  static void TearDownTestSuite() {
    delete stats_;
    delete registry_;
  }
  static const Stats& of(const std::string& method) { return stats_->at(method); }

  static PluginRegistry* registry_;
  static std::map<std::string, Stats>* stats_;
};
PluginRegistry* Consistency::registry_ = nullptr;
std::map<std::string, Stats>* Consistency::stats_ = nullptr;

// NEES: each run's time-averaged NEES (3 dof) is treated as one chi-square(3) sample, the conservative reading
// (the time samples are strongly correlated); the mean over 20 runs then has the bounds chi2_60(p) / 20. The
// consistent models must sit inside both (0.001 and 0.999).
void expect_nees(const Stats& s, bool consistent, const char* name) {
  ASSERT_EQ(s.runs, kSeeds) << name;
  const double att = s.nees_att_sum / s.runs, pos = s.nees_pos_sum / s.runs;
  const double upper = filters::chi_square_quantile(3 * s.runs, 0.999) / s.runs;
  const double lower = filters::chi_square_quantile(3 * s.runs, 0.001) / s.runs;
  std::printf("%-18s mean NEES att %.3f pos %.3f (bounds %.3f .. %.3f)\n", name, att, pos, lower, upper);
  if (consistent) {
    EXPECT_LT(att, upper) << name;
    EXPECT_LT(pos, upper) << name;
    EXPECT_GT(att, lower) << name;
    EXPECT_GT(pos, lower) << name;
  } else {
    EXPECT_TRUE(att > upper || pos > upper) << name;
  }
}

// NIS over thousands of updates (white innovations: each frame's noise enters one update) has chi-square bounds
// within ~1 % of the dof; the pixel-space rows, whose R is the pixel noise itself, must meet both. (The earlier
// pose-space rows, with a first-order R conditioned by an eigenvalue floor, gave 0.55-0.65 of the dof.)
void expect_nis(const Stats& s, int dim, const char* name) {
  ASSERT_GT(s.nis_count.at(dim), 1000) << name << " dim " << dim;
  const long n = s.nis_count.at(dim);
  const double nis = s.nis_sum.at(dim) / n;
  std::printf("%-18s mean NIS (dim %d) %.3f (chi-square bounds %.3f .. %.3f, %ld updates)\n", name, dim, nis,
              mean_lower_bound_of(dim, n), mean_upper_bound_of(dim, n), n);
  EXPECT_LT(nis, mean_upper_bound_of(dim, n)) << name << " dim " << dim;
  EXPECT_GT(nis, mean_lower_bound_of(dim, n)) << name << " dim " << dim;
}

TEST_F(Consistency, PaperModelIsInconsistent) {
  const Stats& s = of("kf");
  expect_nees(s, false, "kf (paper)");
  // NIS over every formed 6-channel update (accepted or gated): far above chi2_6.
  ASSERT_GT(s.nis_count.at(6), 1000);
  const double nis = s.nis_sum.at(6) / s.nis_count.at(6);
  std::printf("kf (paper) mean NIS/6 %.2f\n", nis / 6.0);
  EXPECT_GT(nis, mean_upper_bound_of(6, s.nis_count.at(6)));
}

TEST_F(Consistency, CloneModelIsConsistent) {
  const Stats& s = of("kf_clone");
  expect_nees(s, true, "kf_clone");
  // 13 rows: the pairs; 5 rows: an open frame whose next frame saw another segment or node.
  for (int dim : {kPairRows, kSingleRows}) expect_nis(s, dim, "kf_clone");
}

TEST_F(Consistency, FloorModelIsConsistent) {
  const Stats& s = of("kf_floor");
  expect_nees(s, true, "kf_floor");
  expect_nis(s, kFramePixels, "kf_floor");  // (the few 6-row frames of the association hold are not tested here)
}

TEST_F(Consistency, FloorModelRecoversFromInitialError) {
  // 0.4 m horizontal and 20 deg heading at t = 0, P0 sigmas 0.15 m per axis and 15 deg. A run has recovered when
  // over its last 60 s the heading error stays below 0.3 deg and the horizontal error below 0.15 m (steady state
  // is a few hundredths of both). The association sees the frames' INS error modulo the cell and lets the prior
  // pick the cell; the start at 10 m needs a few frames for that.
  // The error is 2 sigma of the prior on each axis, so a run may also decline to commit (the neighbouring cell
  // keeps more than 1/commit_ratio of the posterior); it must then say so. A committed run must recover.
  const Stats& s = of("kf_floor_recovery");
  std::printf("recovery: %d of %d seeds (%d declined with a warning); over those, max |heading| %.3f deg, max "
              "horizontal %.3f m (last 60 s)\n",
              s.recovered, s.runs, s.declined_warned, s.recovery_heading_max, s.recovery_position_max);
  EXPECT_EQ(s.committed_unrecovered, 0) << "a committed cell that did not recover: a wrong cell kept";
  EXPECT_EQ(s.recovered + s.declined_warned, kSeeds);
  EXPECT_GE(s.recovered, 3 * kSeeds / 4);
}

TEST_F(Consistency, FloorModelDeclinesACellThePriorCannotSingleOut) {
  // The same error with P0 0.4 m per axis: the neighbouring cells keep too much of the posterior, so the model
  // never commits, warns in every run, and still corrects the heading with the cell-independent rows.
  const Stats& s = of("kf_floor_wide_prior");
  std::printf("wide prior: %lld commits over %d runs, %d warned, heading recovered in %d\n",
              static_cast<long long>(s.commits), s.runs, s.warned, s.heading_recovered);
  EXPECT_EQ(s.commits, 0);
  EXPECT_EQ(s.warned, kSeeds);
  EXPECT_EQ(s.heading_recovered, kSeeds);
}

}  // namespace
}  // namespace slvnav::engine
