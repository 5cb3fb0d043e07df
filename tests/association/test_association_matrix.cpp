// The data-association scenario matrix (issue 9, part 3): floor_pattern_pose in the KF, Sage-Husa beta = 0.1 and
// the beta-matrix filter (our safeguards: gate, robust estimator) over start heights 1-20 m, grid spacings 0.5-2 m,
// pixel noise 0.2-1 px (R matched), an IMU 10x worse (Q matched) and structured-light outages of 20 s and 30 s in
// mid-flight, two seeds each. The reference (truth) is read only here, to score what the models did:
//  * no wrong cell stays accepted for more than 2 s without an association-loss event: a tracking epoch whose
//    estimate is more than half a cell from the truth is one whose committed cell is wrong;
//  * nothing diverges silently: a horizontal error beyond half a cell comes with a warning that names the
//    association (a loss, or no cell acquired);
//  * after a 20 s outage (the INS error stays below a cell) the model re-acquires within 5 s of the frames'
//    return and the horizontal error of the last 20 s is within 2x that of the same flight without the outage;
//  * after a 30 s outage (this IMU's error then reaches a cell: no data can tell the cell of a uniform grid) the
//    model declares the association lost and never tracks a wrong cell, and its error stops growing (the
//    relative rows it uses while acquiring).
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/graph.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

struct Cell {
  std::string name;
  double start_height_m = 10.0;
  double grid_m = 1.0;
  double pixel_noise_px = 0.5;
  double imu_scale = 1.0;
  double outage_start_s = 0.0, outage_end_s = 0.0;  ///< none when equal
  bool has_outage() const { return outage_end_s > outage_start_s; }
};

constexpr double kDuration = 120.0;
const char* const kFilters[] = {"kf_floor", "beta_floor", "bmat_floor"};

/// Hover at the start height, descend to 2.5 m, then laps of an 8 m x 4 m rectangle at 1 m/s until the end.
std::string waypoints(double H) {
  std::ostringstream w;
  w << "[0, 0, 0, " << H << ", 0, 8, 0, 0, " << H << ", 0";
  double t = 8.0;
  const double h = 2.5;
  if (std::abs(H - h) > 0.1) {
    t += std::max(8.0, 2.0 * std::abs(H - h));
    w << ", " << t << ", 0, 0, " << h << ", 0";
  }
  const double corners[4][2] = {{8, 0}, {8, 4}, {0, 4}, {0, 0}};
  double x = 0.0, y = 0.0;
  for (int k = 0; t < kDuration - 12.0; k = (k + 1) % 4) {
    t += std::abs(corners[k][0] - x) + std::abs(corners[k][1] - y) + 2.0;
    x = corners[k][0];
    y = corners[k][1];
    w << ", " << t << ", " << x << ", " << y << ", " << h << ", 0";
  }
  w << ", " << kDuration << ", " << x << ", " << y << ", " << h << ", 0]";
  return w.str();
}

std::string config(const Cell& c, int seed) {
  std::ostringstream imu;
  imu << "gyro_bias_sigma_deg_h: " << c.imu_scale << ", gyro_markov_sigma_deg_h: " << c.imu_scale
      << ", gyro_arw_deg_sqrt_h: " << 0.05 * c.imu_scale << ", accel_markov_sigma_mg: " << c.imu_scale;
  std::ostringstream outage;
  if (c.has_outage()) outage << "outages_s: [" << c.outage_start_s << ", " << c.outage_end_s << "], ";
  std::ostringstream y;
  y << "schema_version: 1\nseed: " << seed << "\nduration_s: " << kDuration << "\noutput: {rate_hz: 10}\n"
    << "definitions:\n"
    << "  earth: &earth {latitude_deg: 20, longitude_deg: 110, reference_height_m: 0, earth_rate: true}\n"
    << "  sensor: &sensor {hfov_deg: 60, projector_exit_m: [0.2, 0, 0], plane_1: [0.70710678, -0.70710678, 0, "
       "-0.14142136], plane_2: [0.70710678, 0.70710678, 0, -0.14142136]}\n"
    << "scenario:\n"
    << "  truth: {type: paper_trajectory, params: {<<: *earth, rate_hz: 50, waypoints: " << waypoints(c.start_height_m)
    << "}}\n"
    << "  imu: {type: imu_simulator, inputs: {truth: truth}, params: {" << imu.str() << "}}\n"
    << "  slv_sim: {type: cross_light_simulator, inputs: {truth: truth}, params: {<<: *sensor, rate_hz: 10, "
       "timestamp_jitter_s: 0.005, pixel_noise_px: "
    << c.pixel_noise_px << ", pattern: grid, grid_spacing_m: " << c.grid_m << "}}\n"
    << "  slv: {type: cross_light_solver, inputs: {observations: slv_sim}, params: *sensor}\n"
    << "reference: truth\n"
    << "methods:\n"
    << "  ins_only:\n"
    << "    propagator: {type: ins_error_model, params: {<<: *earth, " << imu.str() << "}}\n"
    << "    imu: imu\n"
    << "    initial_state: {attitude_error_deg: [0.1, -0.1, 0.5], velocity_error_m_s: [0.05, -0.05, 0], "
       "position_error_m: [0.1, -0.1, 0.05]}\n"
    << "  kf_floor:\n"
    << "    inherits: ins_only\n"
    << "    filter: {type: kalman_filter, params: {gate_probability: 0.999}}\n"
    << "    aiding: [{channel: slv, " << outage.str()
    << "model: {type: floor_pattern_pose, params: {<<: *sensor, pattern: grid, grid_spacing_m: " << c.grid_m
    << ", pixel_noise_px: " << c.pixel_noise_px << "}}}]\n"
    << "  beta_floor:\n"
    << "    inherits: kf_floor\n"
    << "    filter: {type: sage_husa_filter, params: {beta: 0.1, estimator: robust, gate_probability: 0.999}}\n"
    << "  bmat_floor:\n"
    << "    inherits: kf_floor\n"
    << "    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1], estimator: robust, "
       "gate_probability: 0.999}}\n";
  return y.str();
}

/// What the matrix measures of one filtered method.
struct Scored {
  double worst_wrong_cell_run_s = 0.0;  ///< longest run of accepted tracking epochs more than half a cell off
  double max_horizontal_m = 0.0;
  double max_after_outage_m = 0.0;      ///< from the outage's end on
  double horizontal_at_outage_end_m = 0.0;
  double reacquired_after_s = -1.0;     ///< first accepted tracking epoch after the outage, s after its end
  double rmse_last_20s_m = 0.0;
  bool warned_association = false;
  std::int64_t losses = 0, commits = 0;
};

Scored score(const MethodResult& m, const Evaluation& e, const Cell& c, Timestamp t0) {
  Scored s;
  auto horizontal_at = [&](Timestamp t) {
    // The error series is at 10 Hz; the sample at or just before t.
    std::size_t lo = 0, hi = e.series.size();
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (e.series[mid].t <= t ? lo : hi) = mid;
    }
    return std::hypot(e.series[lo].e[3], e.series[lo].e[4]);
  };
  const Timestamp outage_end = t0 + from_seconds(c.outage_end_s);
  double sum2 = 0.0;
  int n2 = 0;
  for (const ErrorSample& x : e.series) {
    const double h = std::hypot(x.e[3], x.e[4]);
    s.max_horizontal_m = std::max(s.max_horizontal_m, h);
    if (c.has_outage() && x.t >= outage_end) s.max_after_outage_m = std::max(s.max_after_outage_m, h);
    if (to_seconds(x.t - t0) >= kDuration - 20.0) {
      sum2 += h * h;
      ++n2;
    }
  }
  s.rmse_last_20s_m = n2 > 0 ? std::sqrt(sum2 / n2) : 0.0;
  if (c.has_outage()) s.horizontal_at_outage_end_m = horizontal_at(outage_end);
  Timestamp run_start = -1;
  for (const UpdateRecord& u : m.updates) {
    const bool tracking = std::string(u.model_state) == "tracking";
    if (tracking && u.result.accepted && horizontal_at(u.t) > 0.5 * c.grid_m) {
      if (run_start < 0) run_start = u.t;
      s.worst_wrong_cell_run_s = std::max(s.worst_wrong_cell_run_s, to_seconds(u.t - run_start));
    } else if (!tracking || u.result.accepted) {
      run_start = -1;  // a loss event (not tracking) or a right cell ends the run
    }
    if (c.has_outage() && s.reacquired_after_s < 0 && u.t >= outage_end && tracking && u.result.accepted) {
      s.reacquired_after_s = to_seconds(u.t - outage_end);
    }
  }
  for (const std::string& w : m.report.warnings)
    if (w.find("floor association lost") != std::string::npos || w.find("no floor cell acquired") != std::string::npos)
      s.warned_association = true;
  auto counter = [&](const char* k) {
    auto it = m.report.counters.find(k);
    return it == m.report.counters.end() ? std::int64_t{0} : it->second;
  };
  s.commits = counter("association_commits");
  s.losses = counter("association_lost_gate_run") + counter("association_lost_innovation_window") +
             counter("association_lost_prior_uncertain");
  return s;
}

class AssociationMatrix : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    reg_ = new PluginRegistry();
    reg_->add_search_path(std::string(SLVNAV_BINARY_DIR) + "/plugins");
    dir_ = new fs::path(fs::temp_directory_path() / fs::unique_path("slvnav-association-%%%%-%%%%"));
    fs::create_directories(*dir_);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete reg_;
  }
  /// Runs a cell with a seed; results per filter name.
  static std::map<std::string, Scored> run(const Cell& c, int seed) {
    const fs::path file = *dir_ / (c.name + "_" + std::to_string(seed) + ".yaml");
    std::ofstream(file.string()) << config(c, seed);
    const RunPlan plan = build_plan(file.string(), *reg_);
    const ComparisonResult r = run_comparison(plan, *reg_, {}, 2);
    std::map<std::string, Scored> out;
    for (std::size_t i = 0; i < plan.methods.size(); ++i) {
      if (plan.methods[i].name == "ins_only") continue;
      out[plan.methods[i].name] = score(r.methods[i], r.evaluations[i], c, r.scenario.t0);
    }
    return out;
  }
  static PluginRegistry* reg_;
  static fs::path* dir_;
};
PluginRegistry* AssociationMatrix::reg_ = nullptr;
fs::path* AssociationMatrix::dir_ = nullptr;

void expect_sound(const Cell& c, int seed, const std::string& method, const Scored& s) {
  // One line per cell, seed and filter: the figures the README's association limits quote.
  std::printf("%-22s seed %d %-10s commits %3lld losses %3lld  max |e_h| %7.3f m  wrong-cell run %5.2f s  "
              "re-acquired %6.2f s  rmse last 20 s %.4f m\n",
              c.name.c_str(), seed, method.c_str(), static_cast<long long>(s.commits),
              static_cast<long long>(s.losses), s.max_horizontal_m, s.worst_wrong_cell_run_s, s.reacquired_after_s,
              s.rmse_last_20s_m);
  SCOPED_TRACE(c.name + " seed " + std::to_string(seed) + " " + method);
  EXPECT_LE(s.worst_wrong_cell_run_s, 2.0) << "a wrong cell was accepted without an association-loss event";
  if (s.max_horizontal_m > 0.5 * c.grid_m) {
    EXPECT_TRUE(s.warned_association) << "horizontal error " << s.max_horizontal_m << " m without a warning";
  }
  if (s.commits == 0) {
    // Declining to guess is allowed (the prior may not single out a cell: a 0.5 m grid against a 0.1 m initial
    // position sigma), silently is not.
    EXPECT_TRUE(s.warned_association) << "never committed, and said nothing";
  }
}

TEST_F(AssociationMatrix, EveryCellEveryFilterAssociatesSoundly) {
  const std::vector<Cell> cells = {
      {"base"},
      {"start_1m", 1.0},
      {"start_5m", 5.0},
      {"start_20m", 20.0},
      {"grid_0.5m", 10.0, 0.5},
      {"grid_2m", 10.0, 2.0},
      {"grid_0.5m_start_20m", 20.0, 0.5},
      {"grid_2m_start_1m", 1.0, 2.0},
      {"noise_0.2px", 10.0, 1.0, 0.2},
      {"noise_1px", 10.0, 1.0, 1.0},
      {"noise_1px_start_20m", 20.0, 1.0, 1.0},
      {"imu_10x", 10.0, 1.0, 0.5, 10.0},
      {"imu_10x_grid_0.5m", 10.0, 0.5, 0.5, 10.0},
  };
  for (int seed : {1, 2}) {
    for (const Cell& c : cells) {
      const auto results = run(c, seed);
      for (const char* f : kFilters) {
        const Scored& s = results.at(f);
        expect_sound(c, seed, f, s);
        // Without faults a committed association never has to let go, and the position stays well inside a cell.
        SCOPED_TRACE(c.name + " seed " + std::to_string(seed) + " " + f);
        EXPECT_EQ(s.losses, 0);
        if (s.commits > 0) {
          EXPECT_LT(s.max_horizontal_m, 0.4 * c.grid_m);
        }
      }
    }
  }
}

TEST_F(AssociationMatrix, ReacquiresAfterAnOutageTheInsCanBridge) {
  Cell fault{"outage_20s"};
  fault.outage_start_s = 50.0;
  fault.outage_end_s = 70.0;
  for (int seed : {1, 2}) {
    const auto clean = run(Cell{"base"}, seed);
    const auto results = run(fault, seed);
    for (const char* f : kFilters) {
      const Scored& s = results.at(f);
      expect_sound(fault, seed, f, s);
      SCOPED_TRACE(std::string("outage_20s seed ") + std::to_string(seed) + " " + f);
      ASSERT_GE(s.reacquired_after_s, 0.0) << "never tracking again after the outage";
      EXPECT_LE(s.reacquired_after_s, 5.0);
      EXPECT_LE(s.rmse_last_20s_m, 2.0 * clean.at(f).rmse_last_20s_m)
          << "after the outage " << s.rmse_last_20s_m << " m against " << clean.at(f).rmse_last_20s_m
          << " m without it";
    }
  }
}

TEST_F(AssociationMatrix, AnOutageBeyondACellIsDeclaredNotGuessed) {
  Cell fault{"outage_30s"};
  fault.outage_start_s = 50.0;
  fault.outage_end_s = 80.0;
  for (int seed : {1, 2}) {
    const auto results = run(fault, seed);
    for (const char* f : kFilters) {
      const Scored& s = results.at(f);
      expect_sound(fault, seed, f, s);
      SCOPED_TRACE(std::string("outage_30s seed ") + std::to_string(seed) + " " + f);
      EXPECT_GE(s.losses, 1) << "the association outlived an outage that took the INS a cell away";
      EXPECT_TRUE(s.warned_association);
      // Whether or not it re-acquires, the error stops growing once frames return.
      EXPECT_LE(s.max_after_outage_m, 2.0 * s.horizontal_at_outage_end_m + 0.1);
    }
  }
}

}  // namespace
}  // namespace slvnav::engine
