// The fault soak (issue 12 item 7): many short runs of the paper's simulated flight through the engine, each with
// faults drawn at random and injected by imu_faults and slv_faults (plugins/fault_injection), asserting of every
// run:
//   * no crash and no exception but the engine's documented refusals (RuntimeError: a stream left empty or an IMU
//     with fewer than two samples, IMU and reference apart, too little of a method scored), counted by reason and
//     required to be a small minority (at most 5 %);
//   * no NaN or infinity in any trajectory point, update record or evaluation;
//   * the whole 18 x 18 covariance symmetric (to 1e-9 of its largest variance) and positive definite at every output
//     point and after every accepted update of every filtered method: the engine checks it there
//     (method_runner.cpp check_covariance, counter covariance_not_positive_definite), the soak asserts that the
//     check never fired; the blocks P_att and P_pos (world frame, rad^2 and m^2) that the outputs carry exactly
//     symmetric and positive definite at every output point;
//   * U, the adapted measurement noise, positive definite at every epoch: the filter checks each adapted U
//     (counter noise_not_positive_definite), the soak asserts that it never fired; and sqrt(diag U) in each
//     accepted update record finite and positive;
//   * every fault counted: each fault counter present in the injector's report, the engine's own drop counters on
//     the injector's node equal to what the injector says it sent (NaN samples, out-of-order stamps), and the
//     samples conserved (in = out + gap samples).
// The number of runs is SLVNAV_SOAK_RUNS (default kDefaultRuns, sized for CI), the first run's index
// SLVNAV_SOAK_FIRST (to re-run a failing run alone: its index is in the failure message), the worker threads
// SLVNAV_SOAK_THREADS (default 2). Every run's faults derive from its index alone, so a run reproduces whatever
// the count, order or threads.
#include "build_plugins.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/plugin_registry.hpp>
#include <slvnav/random.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace slvnav::engine {
namespace {

// The 10 000 runs: 40 s wall (74 s CPU) on the 2-core CI machine in the Release build (README, "Reliability").
constexpr long kDefaultRuns = 10000;
constexpr double kFlightSeconds = 2.0;

long env_long(const char* name, long fallback, long min) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (*end != '\0' || n < min) {
    ADD_FAILURE() << name << "=" << v << ": expected a whole number of at least " << min;
    return fallback;
  }
  return n;
}

PluginRegistry& registry() { return testing::build_plugins(); }

/// The faults of one run, drawn from its index: each kind switched on with probability 1/2, its rate and lengths
/// drawn inside ranges that make a few events per kind in a 2 s flight (IMU 50 Hz, SLV 10 Hz).
struct FaultDraw {
  std::string imu, slv;  ///< the nodes' `params:` maps, YAML flow style
};

FaultDraw draw_faults(long run) {
  Xoshiro256 rng(stream_seed(static_cast<std::uint64_t>(run), "fault_soak"));
  auto on = [&] { return rng.uniform01() < 0.5; };
  auto in = [&](double a, double b) { return a + (b - a) * rng.uniform01(); };
  auto num = [](double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", x);
    return std::string(buf);
  };
  auto range = [&](double lo_a, double lo_b, double span) {
    const double lo = in(lo_a, lo_b);
    return "[" + num(lo) + ", " + num(lo + in(0.0, span)) + "]";
  };
  auto common = [&](double rate_max) {
    std::string p;
    if (on()) p += "gap_rate_hz: " + num(in(0.0, rate_max)) + ", gap_length_s: " + range(0.0, 0.2, 0.5) + ", ";
    if (rng.uniform01() < 0.2) {  // a window of any length, the whole flight included
      const double a = in(0.0, kFlightSeconds);
      p += "gap_windows_s: [" + num(a) + ", " + num(a + in(0.0, 2.0 * kFlightSeconds)) + "], ";
    }
    if (on()) p += "nan_probability: " + num(in(0.0, 0.1)) + ", ";
    if (on()) p += "stuck_rate_hz: " + num(in(0.0, rate_max)) + ", stuck_length_s: " + range(0.0, 0.2, 0.5) + ", ";
    if (on()) {
      const double lo = in(-0.1, 0.05);
      p += "time_jump_rate_hz: " + num(in(0.0, rate_max)) + ", time_jump_s: [" + num(lo) + ", " +
           num(lo + in(0.0, 0.15)) + "], ";
    }
    if (on()) p += "latency_spike_rate_hz: " + num(in(0.0, rate_max)) + ", latency_spike_s: " + range(0.0, 0.1, 0.3) + ", ";
    return p;
  };
  FaultDraw d;
  d.imu = common(2.0);
  d.slv = common(2.0);
  if (on()) {
    d.slv += "association_burst_rate_hz: " + num(in(0.0, 2.0)) + ", association_burst_length_s: " +
             range(0.1, 0.3, 0.7) + ", association_shift_px: " + num(in(10.0, 80.0)) + ", ";
  }
  auto braces = [](std::string p) {
    if (p.size() >= 2) p.resize(p.size() - 2);
    return "{" + p + "}";
  };
  d.imu = braces(d.imu);
  d.slv = braces(d.slv);
  return d;
}

/// The paper's simulated flight (config/paper/compare.yaml), 2 s, with the injectors between the sensors and their
/// consumers, and six filtered methods: the paper's three filters as published, the safeguarded beta matrix, and
/// the two consistent models (cloning, floor grid) with the filters' defaults.
std::string config_text(long run, const FaultDraw& f) {
  std::ostringstream os;
  os << "schema_version: 1\nseed: " << (1000 + run) << "\nduration_s: " << kFlightSeconds
     << "\noutput: {rate_hz: 10}\n"
        "definitions:\n"
        "  earth: &earth {latitude_deg: 20, longitude_deg: 110, reference_height_m: 0, earth_rate: true, gravity: normal}\n"
        "  sensor: &sensor\n"
        "    hfov_deg: 60\n"
        "    projector_exit_m: [0.2, 0, 0]\n"
        "    plane_1: [0.70710678, -0.70710678, 0, -0.14142136]\n"
        "    plane_2: [0.70710678, 0.70710678, 0, -0.14142136]\n"
        "  initial_error: &initial_error\n"
        "    attitude_error_deg: [0.1, -0.1, 0.5]\n"
        "    velocity_error_m_s: [0.05, -0.05, 0.0]\n"
        "    position_error_m: [0.1, -0.1, 0.05]\n"
        "scenario:\n"
        "  truth: {type: paper_trajectory, params: {<<: *earth, rate_hz: 50}}\n"
        "  imu_clean: {type: imu_simulator, inputs: {truth: truth}}\n"
        "  imu: {type: imu_faults, inputs: {imu: imu_clean}, params: " << f.imu << "}\n"
        "  slv_sim:\n"
        "    type: cross_light_simulator\n"
        "    inputs: {truth: truth}\n"
        "    params: {<<: *sensor, rate_hz: 10, timestamp_jitter_s: 0.005, pixel_noise_px: 0.5}\n"
        "  slv_faulty: {type: slv_faults, inputs: {observations: slv_sim.observations}, params: " << f.slv << "}\n"
        "  slv: {type: cross_light_solver, inputs: {observations: slv_faulty}, params: *sensor}\n"
        "reference: truth\n"
        "methods:\n"
        "  kf:\n"
        "    propagator: {type: ins_error_model, params: {<<: *earth}}\n"
        "    imu: imu\n"
        "    initial_state: *initial_error\n"
        "    filter: {type: kalman_filter, params: {gate_probability: 1}}\n"
        "    aiding: [{channel: slv, model: {type: relative_pose_paper}}]\n"
        "  beta_0_1:\n"
        "    inherits: kf\n"
        "    filter: {type: sage_husa_filter, params: {beta: 0.1, estimator: paper, gate_probability: 1}}\n"
        "  beta_matrix:\n"
        "    inherits: kf\n"
        "    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1], estimator: paper, "
        "gate_probability: 1}}\n"
        "  beta_matrix_safeguarded:\n"
        "    inherits: kf\n"
        "    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1], estimator: robust, "
        "gate_probability: 0.999, noise_ceiling_sigma: [0.35, 0.35, 0.35, 3.5, 3.5, 2.0]}}\n"
        "  kf_clone:\n"
        "    inherits: kf\n"
        "    filter: {type: kalman_filter}\n"
        "    aiding: [{channel: slv, model: {type: relative_pose_clone, params: {<<: *sensor, pixel_noise_px: 0.5}}}]\n"
        "  beta_matrix_floor:\n"
        "    inherits: kf\n"
        "    filter: {type: adaptive_sage_husa_filter, params: {beta: [0.1, 0.1, 0.1, 0, 0, 0.1]}}\n"
        "    aiding: [{channel: slv, model: {type: floor_pattern_pose, params: {<<: *sensor, pattern: grid, "
        "grid_spacing_m: 1, pixel_noise_px: 0.5}}}]\n";
  return os.str();
}

template <typename Derived>
bool finite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}

/// Empty when P is symmetric and positive definite (a Cholesky factor exists and every diagonal entry is
/// positive); else what is wrong. Symmetric exactly: the filters end every time and measurement update with
/// 0.5 (P + P^T), whose two halves are the same sums (error_state_filter.cpp), so any difference is a bug.
std::string spd_problem(const Mat3& P) {
  if (!finite(P)) return "not finite";
  if (P != P.transpose()) return "not symmetric";
  Eigen::LLT<Mat3> llt(P);
  if (llt.info() != Eigen::Success || !(P.diagonal().minCoeff() > 0.0)) return "not positive definite";
  return "";
}

/// The totals of the soak, for the figures it prints.
struct Totals {
  std::mutex mutex;
  long runs = 0;
  std::map<std::string, long> refusals;            ///< reason -> runs
  std::map<std::string, std::int64_t> faults;      ///< "<node>.<counter>" summed over runs
  std::map<std::string, std::int64_t> engine;      ///< the engine's drop counters on the injectors, summed
  std::map<std::string, std::int64_t> filters;     ///< method counters (skips, guards) summed
  std::vector<std::string> failures;
};

/// The reason of a documented refusal (the engine's RuntimeError), or "" when the message is none of them.
std::string refusal_reason(const std::string& what) {
  if (what.find("has no samples") != std::string::npos) return "a stream left empty (e.g. a gap over the whole flight)";
  if (what.find("has fewer than two samples") != std::string::npos)
    return "an IMU left with fewer than two samples (a gap window over nearly the whole flight)";
  if (what.find("do not overlap") != std::string::npos) return "IMU and reference do not overlap";
  if (what.find("min_reference_coverage") != std::string::npos || what.find("scored") != std::string::npos)
    return "too little of a method scored (limits.min_reference_coverage)";
  return "";
}

constexpr const char* kInjectors[] = {"imu", "slv_faulty"};

/// Runs one soak run and returns every broken promise (empty when none).
std::vector<std::string> soak_run(long run, Totals& totals) {
  std::vector<std::string> problems;
  const FaultDraw faults = draw_faults(run);
  const std::string text = config_text(run, faults);
  const std::string file = "<soak run " + std::to_string(run) + ">";
  RunPlan plan;
  try {
    Diagnostics d;
    const ConfigNode root = parse_config_text(text, file, d);
    if (!d.empty()) throw ConfigError(d);
    plan = build_plan_from_tree(root, file, registry());
    configure_check(plan, registry());
  } catch (const std::exception& e) {
    return {std::string("the configuration was refused: ") + e.what() + "\nimu: " + faults.imu + "\nslv: " + faults.slv};
  }
  ComparisonResult r;
  try {
    r = run_comparison(plan, registry(), {}, 1);
  } catch (const RuntimeError& e) {
    const std::string reason = refusal_reason(e.what());
    if (reason.empty()) return {std::string("an undocumented refusal: ") + e.what()};
    std::lock_guard<std::mutex> lock(totals.mutex);
    ++totals.refusals[reason];
    ++totals.runs;
    return {};
  } catch (const std::exception& e) {
    return {std::string("an exception: ") + e.what()};
  }

  auto fail = [&](const std::string& what) {
    if (problems.size() < 5) problems.push_back(what);
  };
  // Outputs: finite, P symmetric positive definite, U's diagonal positive.
  for (const MethodResult& m : r.methods) {
    for (const char* k : {"covariance_not_positive_definite", "noise_not_positive_definite"}) {
      const auto it = m.report.counters.find(k);
      if (it != m.report.counters.end() && it->second != 0)
        fail(m.name + ": " + k + " = " + std::to_string(it->second) + " (the full P or an adapted U is no covariance)");
    }
    std::size_t with_cov = 0;
    for (const TrajectoryPoint& p : m.trajectory) {
      if (!finite(p.C_bw) || !finite(p.p_w) || !finite(p.v_w))
        fail(m.name + ": a non-finite state at t=" + std::to_string(p.t) + " ns");
      if (!p.has_covariance) continue;
      ++with_cov;
      for (const auto& [name, P] : {std::pair<const char*, const Mat3&>{"P_att", p.P_att}, {"P_pos", p.P_pos}}) {
        const std::string bad = spd_problem(P);
        if (!bad.empty()) fail(m.name + ": " + name + " " + bad + " at t=" + std::to_string(p.t) + " ns");
      }
    }
    if (with_cov != m.trajectory.size()) fail(m.name + ": a filtered method's output point without a covariance");
    for (const UpdateRecord& u : m.updates) {
      if (!u.formed) continue;
      const int dim = u.result.dim;
      if (dim < 0 || dim > kMaxMeasDim) {
        fail(m.name + ": an update of dimension " + std::to_string(dim));
        continue;
      }
      if (!std::isfinite(u.result.nis) || u.result.nis < 0.0 || !finite(u.result.innovation.head(dim)) ||
          !finite(u.result.innovation_sigma.head(dim)))
        fail(m.name + ": a non-finite NIS or innovation at t=" + std::to_string(u.t) + " ns");
      if (u.result.accepted && !(u.result.noise_sigma.head(dim).array() > 0.0).all())
        fail(m.name + ": U's diagonal not positive (or not finite) in an accepted update at t=" + std::to_string(u.t) +
             " ns");
      if (u.result.accepted && !finite(u.result.noise_sigma.head(dim)))
        fail(m.name + ": a non-finite U at t=" + std::to_string(u.t) + " ns");
    }
  }
  for (std::size_t i = 0; i < r.evaluations.size(); ++i) {
    const Evaluation& e = r.evaluations[i];
    for (const ChannelStats& s : e.stats)
      if (!std::isfinite(s.rmse) || !std::isfinite(s.mean) || !std::isfinite(s.max_abs))
        fail(r.methods[i].name + ": a non-finite evaluation statistic");
    if (!std::isfinite(e.mean_nees_att) || !std::isfinite(e.mean_nees_pos))
      fail(r.methods[i].name + ": a non-finite mean NEES");
    for (const ErrorSample& s : e.series)
      for (double x : s.e)
        if (!std::isfinite(x)) fail(r.methods[i].name + ": a non-finite error at t=" + std::to_string(s.t) + " ns");
  }
  // Every fault counted: the injector's counters, and the engine's drops on its node agreeing with them.
  std::map<std::string, std::int64_t> faults_seen, engine_seen;
  for (const char* node : kInjectors) {
    int index = -1;
    for (std::size_t i = 0; i < plan.nodes.size(); ++i)
      if (plan.nodes[i].name == node) index = static_cast<int>(i);
    if (index < 0) {
      fail(std::string("no node ") + node + " in the plan");
      continue;
    }
    const std::map<std::string, std::int64_t>& c = r.scenario.reports[static_cast<std::size_t>(index)].counters;
    auto get = [&](const char* name) -> std::int64_t {
      const auto it = c.find(name);
      if (it == c.end() && std::string(name).rfind("samples_dropped", 0) != 0)
        fail(std::string(node) + ": counter " + name + " not reported");
      return it == c.end() ? 0 : it->second;
    };
    const char* kinds[] = {"faults_gap_samples", "faults_gaps", "faults_gap_windows_hit", "faults_stuck_samples",
                           "faults_stuck_episodes", "faults_nan_samples", "faults_time_jumps",
                           "faults_time_jump_out_of_order", "faults_latency_spikes", "faults_latency_samples"};
    for (const char* k : kinds) faults_seen[std::string(node) + "." + k] += get(k);
    if (std::string(node) == "slv_faulty") {
      faults_seen["slv_faulty.faults_association_bursts"] += get("faults_association_bursts");
      faults_seen["slv_faulty.faults_association_samples"] += get("faults_association_samples");
    }
    const std::int64_t nonfinite = get("samples_dropped_nonfinite");
    const std::int64_t out_of_order = get("samples_dropped_out_of_order") + get("samples_dropped_repeated");
    engine_seen[std::string(node) + ".samples_dropped_nonfinite"] += nonfinite;
    engine_seen[std::string(node) + ".samples_dropped_out_of_order_or_repeated"] += out_of_order;
    if (nonfinite != get("faults_nan_samples"))
      fail(std::string(node) + ": the engine dropped " + std::to_string(nonfinite) + " non-finite samples, the "
           "injector sent " + std::to_string(get("faults_nan_samples")));
    if (out_of_order != get("faults_time_jump_out_of_order"))
      fail(std::string(node) + ": the engine dropped " + std::to_string(out_of_order) + " out-of-order samples, the "
           "injector sent " + std::to_string(get("faults_time_jump_out_of_order")));
    if (get("samples_in") != get("samples_out") + get("faults_gap_samples"))
      fail(std::string(node) + ": samples not conserved: in " + std::to_string(get("samples_in")) + ", out " +
           std::to_string(get("samples_out")) + ", gap samples " + std::to_string(get("faults_gap_samples")));
    // What reached the consumers: the samples sent less those the engine dropped (and, at most, the duration crop).
    const std::size_t kept = r.scenario.outputs[static_cast<std::size_t>(index)][0].size();
    if (static_cast<std::int64_t>(kept) > get("samples_out") - nonfinite - out_of_order)
      fail(std::string(node) + ": " + std::to_string(kept) + " samples recorded, more than sent and kept");
  }
  std::map<std::string, std::int64_t> filters_seen;
  for (const MethodResult& m : r.methods)
    for (const char* k : {"updates_skipped_not_positive_definite", "updates_skipped_non_finite", "noise_eq44_pd_guard"}) {
      const auto it = m.report.counters.find(k);
      if (it != m.report.counters.end()) filters_seen[k] += it->second;
    }
  if (!problems.empty()) {
    problems.front() += "\nimu: " + faults.imu + "\nslv: " + faults.slv;
    return problems;
  }
  std::lock_guard<std::mutex> lock(totals.mutex);
  ++totals.runs;
  for (const auto& [k, n] : faults_seen) totals.faults[k] += n;
  for (const auto& [k, n] : engine_seen) totals.engine[k] += n;
  for (const auto& [k, n] : filters_seen) totals.filters[k] += n;
  return {};
}

TEST(FaultSoak, ShortFaultyRunsKeepEveryPromise) {
  const long runs = env_long("SLVNAV_SOAK_RUNS", kDefaultRuns, 1);
  const long first = env_long("SLVNAV_SOAK_FIRST", 0, 0);
  const long threads = env_long("SLVNAV_SOAK_THREADS", 2, 1);
  registry().throw_if_errors();
  Totals totals;
  std::atomic<long> next{first};
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> workers;
  for (long w = 0; w < threads; ++w) {
    workers.emplace_back([&] {
      for (long run = next++; run < first + runs; run = next++) {
        std::vector<std::string> problems = soak_run(run, totals);
        if (problems.empty()) continue;
        std::lock_guard<std::mutex> lock(totals.mutex);
        for (const std::string& p : problems)
          totals.failures.push_back("run " + std::to_string(run) + " (SLVNAV_SOAK_FIRST=" + std::to_string(run) +
                                    " SLVNAV_SOAK_RUNS=1 re-runs it): " + p);
      }
    });
  }
  for (std::thread& t : workers) t.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf("fault soak: runs %ld..%ld, %ld threads, %.1f s (%.1f ms per run)\n", first, first + runs - 1, threads,
              seconds, 1e3 * seconds / static_cast<double>(runs));
  long refused = 0;
  for (const auto& [reason, n] : totals.refusals) {
    std::printf("  refused: %ld runs: %s\n", n, reason.c_str());
    refused += n;
  }
  for (const auto& [k, n] : totals.faults) std::printf("  injected %-45s %lld\n", k.c_str(), static_cast<long long>(n));
  for (const auto& [k, n] : totals.engine) std::printf("  engine   %-45s %lld\n", k.c_str(), static_cast<long long>(n));
  for (const auto& [k, n] : totals.filters) std::printf("  filters  %-45s %lld\n", k.c_str(), static_cast<long long>(n));

  for (std::size_t i = 0; i < totals.failures.size() && i < 20; ++i) ADD_FAILURE() << totals.failures[i];
  EXPECT_TRUE(totals.failures.empty()) << totals.failures.size() << " broken promises in all";
  // Refusals must stay the exception: a soak in which most runs are refused tests nothing.
  EXPECT_LE(refused * 20, runs) << refused << " of " << runs << " runs refused (more than 5 %)";
  // Every fault kind happened somewhere (at a few hundred runs and more: with fewer, a kind may be absent).
  if (runs >= 200) {
    for (const auto& [k, n] : totals.faults)
      if (k.find("windows_hit") == std::string::npos && k.find("out_of_order") == std::string::npos) {
        EXPECT_GT(n, 0) << k << ": never injected";
      }
    EXPECT_GT(totals.faults["imu.faults_time_jump_out_of_order"], 0) << "no backward clock step sent a sample out of order";
    EXPECT_GT(totals.faults["slv_faulty.faults_gap_windows_hit"], 0) << "no gap window dropped a sample";
  }
}

}  // namespace
}  // namespace slvnav::engine
