// `slvnav tune` (tune.hpp): the tune: block's refusals (data/invalid: each fixture's "# expect:" lines), the searches
// on objectives whose minimum is known, and tuning on the engine's test plugins (data/valid.yaml over base.yaml):
// the start equals the untuned method, the result is the same for any thread count and run, the held-out seeds are
// disjoint, and tuned.yaml builds a plan holding the tuned value.
#include "invalid_fixtures.hpp"

#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/tune.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

std::string data_file(const std::string& rel) { return std::string(SLVNAV_TEST_DATA_DIR) + "/" + rel; }

PluginRegistry test_registry() {
  PluginRegistry r;
  r.add_search_path(std::string(SLVNAV_TEST_PLUGIN_ROOT) + "/good");
  r.load();
  return r;
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(TuneConfig, EveryInvalidFixtureProducesItsMessages) {
  int checked = 0;
  for (fs::directory_iterator it(data_file("invalid")), end; it != end; ++it) {
    const std::string path = it->path().string();
    PluginRegistry r = test_registry();
    testing::expect_fixture_refused(path, testing::read_fixture_expectation(path), [&] { build_plan(path, r); });
    ++checked;
  }
  EXPECT_GE(checked, 13);
}

TEST(TuneConfig, TheValidBlockIsReadWithTheMethodsCurrentValueAsStart) {
  PluginRegistry r = test_registry();
  const RunPlan plan = build_plan(data_file("valid.yaml"), r);
  EXPECT_EQ(plan.methods.size(), 3u);  // compare and run ignore the block: no method is added
  Diagnostics d;
  const ConfigNode root = load_config_file(data_file("valid.yaml"), d);
  const std::optional<TuneSpec> spec = read_tune(root, plan, r, d, true);
  ASSERT_TRUE(d.empty()) << d.str();
  ASSERT_TRUE(spec);
  EXPECT_EQ(spec->tuned_name, "fused_tuned");
  ASSERT_EQ(spec->parameters.size(), 1u);
  EXPECT_EQ(spec->parameters[0].start, 0.05);  // base.yaml's sigma_m
  EXPECT_TRUE(spec->parameters[0].log_scale);
  EXPECT_DOUBLE_EQ(spec->parameters[0].value_at(spec->parameters[0].unit_of(0.05)), 0.05);
}

// ---- the searches, on objectives with a known minimum ----

TuneSpec search_spec(TuneSpec::Algorithm a) {
  TuneSpec s;
  s.algorithm = a;
  s.max_evaluations = 400;
  s.tolerance = 1e-6;
  return s;
}

double quadratic(const std::vector<double>& u) {
  // A tilted, coupled bowl with its minimum at (0.3, 0.7): value 1.
  const double a = u[0] - 0.3, b = u[1] - 0.7;
  return 1.0 + 4 * a * a + 2 * b * b + 1.5 * a * b;
}

TEST(TuneSearch, BobyqaFindsTheMinimumOfAQuadratic) {
  const SearchResult r = search(search_spec(TuneSpec::Algorithm::kBobyqa), {0.9, 0.1}, quadratic);
  EXPECT_NEAR(r.best_u[0], 0.3, 1e-4);
  EXPECT_NEAR(r.best_u[1], 0.7, 1e-4);
  EXPECT_NEAR(r.best, 1.0, 1e-8);
}

TEST(TuneSearch, NelderMeadFindsTheMinimumOfAQuadratic) {
  const SearchResult r = search(search_spec(TuneSpec::Algorithm::kNelderMead), {0.9, 0.1}, quadratic);
  EXPECT_NEAR(r.best_u[0], 0.3, 1e-4);
  EXPECT_NEAR(r.best_u[1], 0.7, 1e-4);
  EXPECT_NEAR(r.best, 1.0, 1e-8);
}

TEST(TuneSearch, OneParameterAndAMinimumOnTheBound) {
  for (TuneSpec::Algorithm a : {TuneSpec::Algorithm::kBobyqa, TuneSpec::Algorithm::kNelderMead}) {
    const auto f = [](const std::vector<double>& u) { return (u[0] - 0.62) * (u[0] - 0.62); };
    const SearchResult r = search(search_spec(a), {0.1}, f);
    EXPECT_NEAR(r.best_u[0], 0.62, 1e-4) << static_cast<int>(a);
    // The unconstrained minimum at -0.5 lies outside: the search ends on the lower bound.
    const auto g = [](const std::vector<double>& u) { return (u[0] + 0.5) * (u[0] + 0.5); };
    const SearchResult b = search(search_spec(a), {0.8}, g);
    EXPECT_NEAR(b.best_u[0], 0.0, 1e-4) << static_cast<int>(a);
  }
}

TEST(TuneSearch, TheSearchStopsAtMaxEvaluations) {
  TuneSpec s = search_spec(TuneSpec::Algorithm::kBobyqa);
  s.max_evaluations = 7;
  int calls = 0;
  const SearchResult r = search(s, {0.9, 0.1}, [&](const std::vector<double>& u) {
    ++calls;
    return quadratic(u);
  });
  EXPECT_EQ(calls, 7);
  EXPECT_EQ(r.stop_reason, "max_evaluations reached");
}

TEST(TuneSearch, GridGivesTheGridsMinimum) {
  TuneSpec s = search_spec(TuneSpec::Algorithm::kGrid);
  s.grid_points = 6;  // u = 0, 0.2, ..., 1: the nearest to (0.3, 0.7) by this metric is found by brute force below
  std::vector<std::vector<double>> asked;
  const SearchResult r = search(s, {0.5, 0.5}, [&](const std::vector<double>& u) {
    asked.push_back(u);
    return quadratic(u);
  });
  ASSERT_EQ(asked.size(), 36u);
  double best = 1e300;
  std::vector<double> at;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const std::vector<double> u = {i / 5.0, j / 5.0};
      if (quadratic(u) < best) {
        best = quadratic(u);
        at = u;
      }
    }
  EXPECT_EQ(r.best, best);
  EXPECT_EQ(r.best_u, at);
  EXPECT_EQ(asked.front(), (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(asked.back(), (std::vector<double>{1.0, 1.0}));
}

TEST(TuneSearch, AnObjectivesExceptionReachesTheCaller) {
  const auto f = [](const std::vector<double>&) -> double { throw RuntimeError("a run failed"); };
  EXPECT_THROW(search(search_spec(TuneSpec::Algorithm::kBobyqa), {0.5}, f), RuntimeError);
  EXPECT_THROW(search(search_spec(TuneSpec::Algorithm::kNelderMead), {0.5}, f), RuntimeError);
}

TEST(TuneObjectiveTest, WeightedRmseMaxAndNeesPerSeedMedianOrMeanOverSeeds) {
  Evaluation ev;
  ev.stats[2].rmse = 0.5;  // heading, deg
  ev.stats[3].rmse = 2.0;  // east, m
  ev.stats[3].max_abs = 5.0;
  ev.mean_nees_att = 3.0 * std::exp(1.0);  // |ln(NEES/3)| = 1
  ev.mean_nees_pos = 3.0 / std::exp(2.0);  // = 2
  TuneObjective o;
  o.rmse_weight[2] = 2.0;
  o.rmse_weight[3] = 1.0;
  o.max_abs_weight[3] = 0.1;
  EXPECT_DOUBLE_EQ(seed_objective(o, ev), 2 * 0.5 + 2.0 + 0.5);
  o.nees_attitude_weight = 0.5;
  EXPECT_DOUBLE_EQ(seed_objective(o, ev), 3.5 + 0.5 * 1.0);
  o.nees_position_weight = 0.25;
  EXPECT_DOUBLE_EQ(seed_objective(o, ev), 3.5 + 0.5 * 1.0 + 0.25 * 2.0);
  ev.mean_nees_att = -1.0;  // no covariance
  EXPECT_THROW(seed_objective(o, ev), RuntimeError);
  EXPECT_EQ(combine_seeds(o, {3.0, 1.0, 10.0}), 3.0);
  EXPECT_EQ(combine_seeds(o, {3.0, 1.0, 10.0, 2.0}), 2.5);
  o.median = false;
  EXPECT_EQ(combine_seeds(o, {3.0, 1.0, 11.0}), 5.0);
}

// ---- tuning on the test plugins ----

struct Tuned {
  RunPlan plan;
  TuneSpec spec;
  TuneResult result;
};

Tuned tune_file(const std::string& path, PluginRegistry& r, int threads) {
  Tuned t;
  t.plan = build_plan(path, r);
  Diagnostics d;
  const ConfigNode root = load_config_file(path, d);
  std::optional<TuneSpec> spec = read_tune(root, t.plan, r, d, true);
  if (!spec) throw ConfigError(d);
  t.spec = *spec;
  t.result = run_tune(root, t.plan, t.spec, r, threads);
  return t;
}

std::string tune_json(const Tuned& t, const std::string& file, const std::string& out) {
  for (const auto& [name, content] : tune_files(t.plan, t.spec, t.result, file, out))
    if (name == "tune.json") return content;
  return "";
}

TEST(Tune, FindsTheSmallestFixSigmaOnTheTestPlugins) {
  PluginRegistry r = test_registry();
  const Tuned t = tune_file(data_file("valid.yaml"), r, 1);
  const TuneResult& res = t.result;
  // The fixes are the truth's own samples: the smaller the sigma, the closer the estimate, so the optimum is the
  // lower bound 0.001. The search works on log(sigma) scaled to [0, 1] with tolerance 1e-3 there: within a factor
  // 1000^0.002 = 1.014 of the bound.
  const double best = res.evaluations[res.best].values[0];
  EXPECT_LT(best, 0.001 * 1.014);
  EXPECT_LT(res.evaluations[res.best].objective, res.evaluations[res.start].objective);
  // The landscape along sigma through the optimum: the bounds, two points between, in order; it rises with sigma.
  ASSERT_EQ(res.landscape.size(), 1u);
  ASSERT_GE(res.landscape[0].size(), 4u);
  EXPECT_EQ(res.evaluations[res.landscape[0].front()].values[0], 0.001);
  EXPECT_EQ(res.evaluations[res.landscape[0].back()].values[0], 1.0);
  for (std::size_t k = 1; k < res.landscape[0].size(); ++k)
    EXPECT_GE(res.evaluations[res.landscape[0][k]].objective, res.evaluations[res.landscape[0][k - 1]].objective);
  for (const TuneEvaluation& ev : res.evaluations) EXPECT_GE(ev.objective, res.evaluations[res.best].objective);
  EXPECT_LE(res.held_out_tuned.objective, res.held_out_start.objective);
}

TEST(Tune, TheStartIsTheUntunedMethodOnTheSeedsOfCompareSeeds) {
  PluginRegistry r = test_registry();
  const Tuned t = tune_file(data_file("valid.yaml"), r, 2);
  int fused = -1;
  for (std::size_t i = 0; i < t.plan.methods.size(); ++i)
    if (t.plan.methods[i].name == "fused") fused = static_cast<int>(i);
  const MonteCarloResult mc = run_monte_carlo(t.plan, r, {fused}, 2, 1);
  EXPECT_EQ(t.result.tune_seeds, mc.seeds);
  std::vector<double> per_seed;
  for (const auto& run : mc.runs) per_seed.push_back(seed_objective(t.spec.objective, run[0]));
  EXPECT_EQ(t.result.evaluations[t.result.start].per_seed, per_seed);
}

TEST(Tune, HeldOutSeedsAreDisjointFromTheTuningSeeds) {
  PluginRegistry r = test_registry();
  const Tuned t = tune_file(data_file("valid.yaml"), r, 1);
  ASSERT_EQ(t.result.tune_seeds.size(), 2u);
  ASSERT_EQ(t.result.held_out_seeds.size(), 2u);
  EXPECT_EQ(t.result.tune_seeds[0], t.plan.seed);
  EXPECT_EQ(t.result.held_out_seeds[0], held_out_base_seed(t.plan.seed));
  std::set<std::uint64_t> all(t.result.tune_seeds.begin(), t.result.tune_seeds.end());
  all.insert(t.result.held_out_seeds.begin(), t.result.held_out_seeds.end());
  EXPECT_EQ(all.size(), 4u);
  // More of them: the first 200 of each sequence share none.
  std::set<std::uint64_t> tuning, held;
  for (int k = 0; k < 200; ++k) {
    tuning.insert(monte_carlo_seed(t.plan.seed, k));
    held.insert(monte_carlo_seed(held_out_base_seed(t.plan.seed), k));
  }
  for (std::uint64_t s : held) EXPECT_EQ(tuning.count(s), 0u);
}

TEST(Tune, TheSameFileGivesTheSameTuneJsonForAnyThreadCount) {
  PluginRegistry r = test_registry();
  const std::string file = data_file("valid.yaml");
  // Two runs of the file, on 1 and on 3 threads (the CLI test runs the program twice on one thread as well).
  const std::string a = tune_json(tune_file(file, r, 1), file, "out");
  const std::string c = tune_json(tune_file(file, r, 3), file, "out");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, c);
  const nlohmann::json j = nlohmann::json::parse(a);
  EXPECT_EQ(j["best"]["values"][0], j["evaluations"][j["best"]["evaluation"].get<int>()]["values"][0]);
  EXPECT_EQ(j["evaluations"][0]["phase"], "start");
  EXPECT_TRUE(j["held_out"]["tuned"]["objective"].is_number());
}

TEST(Tune, TunedYamlBuildsAPlanWithTheTunedValue) {
  PluginRegistry r = test_registry();
  const std::string file = data_file("valid.yaml");
  const Tuned t = tune_file(file, r, 1);
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-tune-%%%%%%");
  fs::create_directories(out);
  for (const auto& [name, content] : tune_files(t.plan, t.spec, t.result, file, out.string())) {
    std::ofstream f((out / name).string());
    f << content;
  }
  const RunPlan tuned = build_plan((out / "tuned.yaml").string(), r);
  const MethodSpec* m = nullptr;
  for (const MethodSpec& x : tuned.methods)
    if (x.name == "fused_tuned") m = &x;
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(m->aiding.size(), 1u);
  EXPECT_EQ(m->aiding[0].model_params.real("sigma"), t.result.evaluations[t.result.best].values[0]);
  EXPECT_EQ(tuned.methods.size(), 4u);  // the file's three, and the tuned one
  // Its Monte Carlo on the tuning seeds scores what the search scored.
  int idx = -1;
  for (std::size_t i = 0; i < tuned.methods.size(); ++i)
    if (tuned.methods[i].name == "fused_tuned") idx = static_cast<int>(i);
  const MonteCarloResult mc = run_monte_carlo(tuned, r, {idx}, 2, 1);
  std::vector<double> per_seed;
  for (const auto& run : mc.runs) per_seed.push_back(seed_objective(t.spec.objective, run[0]));
  EXPECT_EQ(per_seed, t.result.evaluations[t.result.best].per_seed);
  fs::remove_all(out);
}

TEST(Tune, GridOnTheTestPluginsReturnsTheBestGridPoint) {
  PluginRegistry r = test_registry();
  const fs::path file = fs::temp_directory_path() / fs::unique_path("slvnav-tune-grid-%%%%%%.yaml");
  std::ofstream(file.string()) << "include: " << data_file("base.yaml") << "\n"
                               << "tune:\n  method: fused\n  parameters:\n"
                                  "    - {path: 'aiding[0].model.params.sigma_m', bounds: [0.01, 1], scale: log}\n"
                                  "    - {path: 'initial_state.position_error_m[0]', bounds: [0, 1]}\n"
                                  "  objective: {rmse: {east: 1, north: 1}, over_seeds: mean}\n"
                                  "  tune_seeds: 1\n  held_out_seeds: 0\n  landscape_points: 0\n"
                                  "  optimizer: {algorithm: grid, grid_points: 3}\n";
  const Tuned t = tune_file(file.string(), r, 1);
  fs::remove(file);
  ASSERT_EQ(t.result.evaluations.size(), 9u + 1u);  // the start (0.05, 0.5) is not a grid point
  std::size_t best = 1;
  for (std::size_t i = 1; i < t.result.evaluations.size(); ++i)
    if (t.result.evaluations[i].objective < t.result.evaluations[best].objective) best = i;
  EXPECT_EQ(t.result.best, t.result.evaluations[0].objective < t.result.evaluations[best].objective ? 0 : best);
  EXPECT_EQ(t.result.evaluations[1].values, (std::vector<double>{0.01, 0.0}));
  EXPECT_EQ(t.result.evaluations[2].values, (std::vector<double>{0.01, 0.5}));
  EXPECT_DOUBLE_EQ(t.result.evaluations[4].values[0], 0.1);  // the log grid's middle
  EXPECT_TRUE(t.result.held_out_seeds.empty());
  EXPECT_TRUE(t.result.landscape.empty());
}

/// A file over base.yaml with `block` as its tune: block, in the temporary folder; removed by the caller.
std::string tune_over_base(const std::string& block) {
  const fs::path file = fs::temp_directory_path() / fs::unique_path("slvnav-tune-%%%%%%.yaml");
  std::ofstream(file.string()) << "include: " << data_file("base.yaml") << "\ntune:\n" << block;
  return file.string();
}

TEST(Tune, AnInteriorOptimumIsFoundWithinTheTolerance) {
  // Dead reckoning along east: a north initial error e stays e (the IMU is ideal but for its x bias), so the north
  // RMSE is |e| and the optimum is e = 0, inside the bounds, off the lattice of the first steps (u = 1 / 2.3). No
  // landscape (its points would include 0 by chance of the grid): the search alone, to its tolerance 1e-3 of the
  // range 2.3, |e| < 2.3e-3 (measured: 1.8e-4 bobyqa, 6.1e-4 neldermead).
  PluginRegistry r = test_registry();
  for (const char* algorithm : {"bobyqa", "neldermead"}) {
    const std::string file = tune_over_base(
        "  method: dead_reckoning\n  parameters:\n"
        "    - {path: 'initial_state.position_error_m[1]', bounds: [-1, 1.3], start: 0.37}\n"
        "  objective: {rmse: {north: 1}}\n  tune_seeds: 1\n  held_out_seeds: 0\n  landscape_points: 0\n"
        "  optimizer: {algorithm: " + std::string(algorithm) + ", max_evaluations: 60, tolerance: 0.001}\n");
    const Tuned t = tune_file(file, r, 1);
    fs::remove(file);
    const TuneEvaluation& best = t.result.evaluations[t.result.best];
    EXPECT_LT(std::abs(best.values[0]), 2.3e-3) << algorithm;
    EXPECT_NEAR(best.objective, std::abs(best.values[0]), 1e-9) << algorithm;  // RMSE = |e|
    EXPECT_NEAR(t.result.evaluations[t.result.start].objective, 0.37, 1e-9) << algorithm;
  }
}

TEST(Tune, TheNeesTermJudgesTheFiltersConsistency) {
  PluginRegistry r = test_registry();
  const std::string file = tune_over_base(
      "  method: fused\n  parameters:\n"
      "    - {path: 'aiding[0].model.params.sigma_m', bounds: [0.01, 1], scale: log}\n"
      "  objective: {nees: {position: 1}}\n  tune_seeds: 1\n  held_out_seeds: 0\n  landscape_points: 0\n"
      "  optimizer: {algorithm: grid, grid_points: 3}\n");
  const Tuned t = tune_file(file, r, 1);
  fs::remove(file);
  ASSERT_EQ(t.result.evaluations.size(), 4u);
  int fused = -1;
  for (std::size_t i = 0; i < t.plan.methods.size(); ++i)
    if (t.plan.methods[i].name == "fused") fused = static_cast<int>(i);
  // The start is the untuned method: its J is the NEES term of its own evaluation.
  const MonteCarloResult mc = run_monte_carlo(t.plan, r, {fused}, 1, 1);
  const Evaluation& ev = mc.runs[0][0];
  ASSERT_GT(ev.mean_nees_pos, 0.0);
  EXPECT_DOUBLE_EQ(t.result.evaluations[0].objective, std::abs(std::log(ev.mean_nees_pos / 3)));
  EXPECT_NE(t.result.evaluations[1].objective, t.result.evaluations[3].objective);
}

TEST(TuneCli, TuneWritesItsFolderAndOtherCommandsIgnoreTheBlock) {
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-tune-cli-%%%%%%");
  const std::string plugins = std::string(" --plugin-path ") + SLVNAV_TEST_PLUGIN_ROOT + "/good";
  const std::string tune = std::string(SLVNAV_EXE) + " tune " + data_file("valid.yaml") + plugins + " --quiet --out " +
                           out.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(tune.c_str()), 0) << tune;
  for (const char* f : {"tuned.yaml", "tune.json", "landscape.csv", "tune.txt", ".slvnav-output"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_EQ(read((out / "landscape.csv").string()).substr(0, 39), "parameter,path,value,objective,is_best\n");
  // Again into the same folder: it is slvnav's, replaced whole, with the same tune.json.
  const std::string first = read((out / "tune.json").string());
  ASSERT_EQ(std::system(tune.c_str()), 0);
  EXPECT_EQ(read((out / "tune.json").string()), first);
  const std::string compare = std::string(SLVNAV_EXE) + " compare " + data_file("valid.yaml") + plugins +
                              " --quiet --out " + (out / "compare").string() + " > /dev/null 2>&1";
  EXPECT_EQ(std::system(compare.c_str()), 0);
  const std::string invalid = std::string(SLVNAV_EXE) + " validate " + data_file("invalid/no_method.yaml") + plugins +
                              " > /dev/null 2>&1";
  const int rc = std::system(invalid.c_str());
  EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 2) << rc;
  const std::string none = std::string(SLVNAV_EXE) + " tune " + data_file("base.yaml") + plugins +
                           " --quiet --out " + (out / "none").string() + " > /dev/null 2>&1";
  const int rc2 = std::system(none.c_str());
  EXPECT_TRUE(WIFEXITED(rc2) && WEXITSTATUS(rc2) == 2) << rc2;
  fs::remove_all(out);
}

}  // namespace
}  // namespace slvnav::engine
