// `slvnav tune` (tune.hpp): the objective over seeds, the searches (NLopt's BOBYQA and Nelder-Mead, a grid), the
// landscape, the held-out check and the output files.
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/effective_config.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/tune.hpp>

#include <nlohmann/json.hpp>
#include <nlopt.hpp>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <tuple>

namespace slvnav::engine {

namespace fs = boost::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// What the optimisers see for a point whose objective is not finite: BOBYQA builds a quadratic model of the
/// values and an infinity would spoil it; a value far above any real one steers the search away all the same.
constexpr double kPenalty = 1e30;

const char* algorithm_name(TuneSpec::Algorithm a) {
  switch (a) {
    case TuneSpec::Algorithm::kBobyqa: return "bobyqa";
    case TuneSpec::Algorithm::kNelderMead: return "neldermead";
    case TuneSpec::Algorithm::kGrid: return "grid";
  }
  return "?";
}

const char* nlopt_reason(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "tolerance reached (xtol)";
    case nlopt::MAXEVAL_REACHED: return "max_evaluations reached";
    case nlopt::MAXTIME_REACHED: return "maxtime reached";
    case nlopt::ROUNDOFF_LIMITED: return "roundoff limited";
    case nlopt::FORCED_STOP: return "forced stop";
    default: return "failure";
  }
}

/// JSON for a number that may be infinite (JSON has no infinity): null then.
Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

}  // namespace

double seed_objective(const TuneObjective& o, const Evaluation& ev) {
  double j = 0.0;
  for (std::size_t c = 0; c < static_cast<std::size_t>(kNumErrorChannels); ++c)
    j += o.rmse_weight[c] * ev.stats[c].rmse + o.max_abs_weight[c] * ev.stats[c].max_abs;
  // |ln(NEES / dof)|: 0 for a consistent filter, the same penalty for a factor too confident as too cautious (and
  // infinite for a NEES of exactly 0: an error of exactly zero, which only a noise-free test reaches).
  for (const auto& [w, nees, what] : {std::tuple{o.nees_attitude_weight, ev.mean_nees_att, "attitude"},
                                      std::tuple{o.nees_position_weight, ev.mean_nees_pos, "position"}}) {
    if (w == 0.0) continue;
    if (nees < 0.0)
      throw RuntimeError(std::string("tune.objective.nees.") + what +
                         ": the method has no covariance to judge (no NEES)");
    j += w * std::abs(std::log(nees / 3.0));
  }
  return j;
}

double combine_seeds(const TuneObjective& o, const std::vector<double>& per_seed) {
  if (per_seed.empty()) return kInf;
  for (double v : per_seed)
    if (!std::isfinite(v)) return kInf;
  if (!o.median) return std::accumulate(per_seed.begin(), per_seed.end(), 0.0) / static_cast<double>(per_seed.size());
  std::vector<double> v = per_seed;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::uint64_t held_out_base_seed(std::uint64_t seed) { return derive_seed(seed, "tune/held_out"); }

SearchResult search(const TuneSpec& spec, const std::vector<double>& start_u,
                    const std::function<double(const std::vector<double>&)>& f) {
  const std::size_t n = start_u.size();
  SearchResult r;
  r.best = kInf;
  if (spec.algorithm == TuneSpec::Algorithm::kGrid) {
    // Every point of the grid in lexicographic order (the last parameter fastest); the first minimum wins ties.
    const int p = spec.grid_points;
    std::vector<int> idx(n, 0);
    for (;;) {
      std::vector<double> u(n);
      for (std::size_t i = 0; i < n; ++i) u[i] = static_cast<double>(idx[i]) / (p - 1);
      const double v = f(u);
      if (v < r.best || r.best_u.empty()) {
        r.best = v;
        r.best_u = u;
      }
      std::size_t k = n;
      while (k > 0 && ++idx[k - 1] == p) idx[--k] = 0;
      if (k == 0) break;
    }
    r.stop_reason = "grid complete";
    return r;
  }
  nlopt::opt opt(spec.algorithm == TuneSpec::Algorithm::kBobyqa ? nlopt::LN_BOBYQA : nlopt::LN_NELDERMEAD,
                 static_cast<unsigned>(n));
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_maxeval(spec.max_evaluations);
  opt.set_xtol_abs(spec.tolerance);
  // A first step of a quarter of each range: wide enough to leave a local dip of the start, inside the bounds.
  opt.set_initial_step(0.25);
  std::exception_ptr failure;
  struct Ctx {
    const std::function<double(const std::vector<double>&)>* f;
    std::exception_ptr* failure;
    nlopt::opt* opt;
  } ctx{&f, &failure, &opt};
  opt.set_min_objective(
      [](const std::vector<double>& x, std::vector<double>&, void* data) -> double {
        Ctx& c = *static_cast<Ctx*>(data);
        try {
          const double v = (*c.f)(x);
          return std::isfinite(v) ? v : kPenalty;
        } catch (...) {
          // NLopt's C core cannot carry a C++ exception: keep it, stop the search, rethrow after.
          *c.failure = std::current_exception();
          c.opt->force_stop();
          return kPenalty;
        }
      },
      &ctx);
  std::vector<double> x = start_u;
  double best = kInf;
  nlopt::result res = nlopt::FAILURE;
  try {
    res = opt.optimize(x, best);
  } catch (const nlopt::roundoff_limited&) {
    res = nlopt::ROUNDOFF_LIMITED;  // x holds the best point found; NLopt reports this as an exception
    best = opt.last_optimum_value();
  } catch (const nlopt::forced_stop&) {
    res = nlopt::FORCED_STOP;
  } catch (const std::exception& e) {
    if (!failure) throw RuntimeError(std::string("tune: the optimiser failed: ") + e.what());
  }
  if (failure) std::rethrow_exception(failure);
  r.best_u = x;
  r.best = best;
  r.stop_reason = nlopt_reason(res);
  return r;
}

TuneResult run_tune(const ConfigNode& root, const RunPlan& plan, const TuneSpec& spec, const PluginRegistry& registry,
                    int threads, const std::function<void(std::size_t)>& on_evaluation, const TuneBatch& batch) {
  TuneResult result;
  const ConfigNode effective = effective_config(root, registry, plan.config_dir);
  result.effective_method = *effective.find("methods")->find(spec.method);
  for (int k = 0; k < spec.tune_seeds; ++k) result.tune_seeds.push_back(monte_carlo_seed(plan.seed, k));
  const std::uint64_t held_base = held_out_base_seed(plan.seed);
  for (int k = 0; k < spec.held_out_seeds; ++k) result.held_out_seeds.push_back(monte_carlo_seed(held_base, k));
  const std::set<std::uint64_t> tuning(result.tune_seeds.begin(), result.tune_seeds.end());
  for (std::uint64_t s : result.held_out_seeds)
    if (tuning.count(s) != 0)  // 64-bit hashes: not expected in practice, but the check is the claim
      throw RuntimeError("tune: held-out seed " + std::to_string(s) + " is also a tuning seed");

  // One evaluation: the values as the method <tuned_name>, run alone over the seeds by the Monte Carlo path.
  const auto evaluate_on = [&](const std::vector<double>& values, std::uint64_t base, int runs) {
    MonteCarloResult mc;
    if (batch) {
      mc = batch(tune_evaluation_yaml(spec, result.effective_method, values,
                                      fs::absolute(plan.file).lexically_normal().string(), base),
                 runs);
      if (mc.runs.size() != static_cast<std::size_t>(runs))
        throw RuntimeError("tune: an evaluation returned " + std::to_string(mc.runs.size()) + " runs, not " +
                           std::to_string(runs));
      for (const auto& run : mc.runs)
        if (run.size() != 1) throw RuntimeError("tune: an evaluation's run holds other methods than the tuned one");
    } else {
      const RunPlan p = with_seed(
          build_plan_from_tree(tune_evaluation_tree(root, spec, result.effective_method, values), plan.file, registry),
          base);
      std::vector<int> chosen;
      for (std::size_t i = 0; i < p.methods.size(); ++i)
        if (p.methods[i].name == spec.tuned_name) chosen.push_back(static_cast<int>(i));
      mc = run_monte_carlo(p, registry, chosen, runs, threads);
    }
    TuneEvaluation ev;
    ev.values = values;
    for (const auto& run : mc.runs) {
      const double j = seed_objective(spec.objective, run[0]);
      ev.per_seed.push_back(std::isfinite(j) ? j : kInf);
    }
    ev.objective = combine_seeds(spec.objective, ev.per_seed);
    return ev;
  };
  // Distinct points are run once: the optimisers ask for the start again, the landscape passes the optimum.
  std::map<std::vector<double>, std::size_t> seen;
  const auto evaluate = [&](const std::vector<double>& values, const char* phase) -> const TuneEvaluation& {
    const auto it = seen.find(values);
    if (it != seen.end()) return result.evaluations[it->second];
    TuneEvaluation ev = evaluate_on(values, plan.seed, spec.tune_seeds);
    ev.phase = phase;
    result.evaluations.push_back(std::move(ev));
    seen[values] = result.evaluations.size() - 1;
    if (on_evaluation) on_evaluation(result.evaluations.size() - 1);
    return result.evaluations.back();
  };
  const auto values_at = [&](const std::vector<double>& u) {
    std::vector<double> v(u.size());
    for (std::size_t i = 0; i < u.size(); ++i) v[i] = spec.parameters[i].value_at(u[i]);
    return v;
  };

  std::vector<double> start_values, start_u;
  for (const TuneParameter& par : spec.parameters) {
    start_values.push_back(par.start);
    start_u.push_back(par.unit_of(par.start));
  }
  evaluate(start_values, "start");
  result.start = 0;
  const SearchResult s =
      search(spec, start_u, [&](const std::vector<double>& u) { return evaluate(values_at(u), "search").objective; });
  result.stop_reason = s.stop_reason;
  // The best of every point run (the start included): an optimiser stopped early may report its last point.
  result.best = 0;
  for (std::size_t i = 1; i < result.evaluations.size(); ++i)
    if (result.evaluations[i].objective < result.evaluations[result.best].objective) result.best = i;

  if (spec.landscape_points >= 2) {
    const std::vector<double> best = result.evaluations[result.best].values;
    for (std::size_t p = 0; p < spec.parameters.size(); ++p) {
      std::vector<std::size_t> line;
      for (int k = 0; k < spec.landscape_points; ++k) {
        std::vector<double> v = best;
        v[p] = spec.parameters[p].value_at(static_cast<double>(k) / (spec.landscape_points - 1));
        evaluate(v, "landscape");
        line.push_back(seen.at(v));
      }
      line.push_back(result.best);
      std::sort(line.begin(), line.end(), [&](std::size_t a, std::size_t b) {
        return result.evaluations[a].values[p] < result.evaluations[b].values[p];
      });
      line.erase(std::unique(line.begin(), line.end()), line.end());
      result.landscape.push_back(line);
    }
    // A landscape point below the search's best is a better optimum: the search was local.
    for (std::size_t i = 0; i < result.evaluations.size(); ++i)
      if (result.evaluations[i].objective < result.evaluations[result.best].objective) result.best = i;
  }

  if (spec.held_out_seeds > 0) {
    result.held_out_start = evaluate_on(start_values, held_base, spec.held_out_seeds);
    result.held_out_start.phase = "held_out";
    result.held_out_tuned = evaluate_on(result.evaluations[result.best].values, held_base, spec.held_out_seeds);
    result.held_out_tuned.phase = "held_out";
  }
  return result;
}

namespace {

std::string objective_definition(const TuneObjective& o) {
  std::string terms;
  const auto add = [&](double w, const std::string& what) {
    if (w == 0.0) return;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", w);
    terms += (terms.empty() ? "" : " + ") + std::string(buf) + " " + what;
  };
  for (int c = 0; c < kNumErrorChannels; ++c)
    add(o.rmse_weight[static_cast<std::size_t>(c)],
        std::string("rmse(") + kErrorChannelNames[c] + ", " + kErrorChannelUnits[c] + ")");
  for (int c = 0; c < kNumErrorChannels; ++c)
    add(o.max_abs_weight[static_cast<std::size_t>(c)],
        std::string("max_abs(") + kErrorChannelNames[c] + ", " + kErrorChannelUnits[c] + ")");
  add(o.nees_attitude_weight, "|ln(NEES_att/3)|");
  add(o.nees_position_weight, "|ln(NEES_pos/3)|");
  return std::string(o.median ? "median" : "mean") + " over the seeds of J = " + terms;
}

Json evaluation_json(const TuneEvaluation& ev) {
  Json j;
  if (!ev.phase.empty()) j["phase"] = ev.phase;
  j["values"] = ev.values;
  j["objective"] = number(ev.objective);
  Json per = Json::array();
  for (double v : ev.per_seed) per.push_back(number(v));
  j["per_seed"] = per;
  return j;
}

}  // namespace

std::string tune_evaluation_yaml(const TuneSpec& spec, const ConfigNode& effective, const std::vector<double>& values,
                                 const std::string& config_file, std::uint64_t base) {
  ConfigNode top;
  top.kind = ConfigNode::Kind::kMap;
  const auto scalar = [](const std::string& text) {
    ConfigNode n;
    n.kind = ConfigNode::Kind::kScalar;
    n.scalar = text;
    n.mark = tune_mark();
    return n;
  };
  top.set("include", tune_mark(), scalar(config_file));
  top.set("seed", tune_mark(), scalar(std::to_string(base)));
  ConfigNode methods;
  methods.kind = ConfigNode::Kind::kMap;
  methods.set(spec.tuned_name, tune_mark(), tuned_method_node(spec, effective, values));
  top.set("methods", tune_mark(), methods);
  return effective_config_yaml(top, "slvnav tune: one evaluation of '" + spec.tuned_name + "' (slvnav tune --slurm)");
}

std::vector<std::pair<std::string, std::string>> tune_files(const RunPlan& plan, const TuneSpec& spec,
                                                            const TuneResult& r, const std::string& config_file,
                                                            const std::string& out_dir) {
  std::vector<std::pair<std::string, std::string>> files;
  const TuneEvaluation& best = r.evaluations[r.best];
  const TuneEvaluation& start = r.evaluations[r.start];

  // tuned.yaml: the tuned file included (named from the output folder, so that the two may move together), and
  // the tuned method over it.
  const fs::path cfg = fs::absolute(config_file).lexically_normal();
  const fs::path rel = cfg.lexically_relative(fs::absolute(out_dir).lexically_normal());
  ConfigNode top;
  top.kind = ConfigNode::Kind::kMap;
  ConfigNode inc;
  inc.kind = ConfigNode::Kind::kScalar;
  inc.scalar = rel.empty() ? cfg.string() : rel.string();
  inc.mark = tune_mark();
  top.set("include", tune_mark(), inc);
  ConfigNode methods;
  methods.kind = ConfigNode::Kind::kMap;
  methods.set(spec.tuned_name, tune_mark(), tuned_method_node(spec, r.effective_method, best.values));
  top.set("methods", tune_mark(), methods);
  std::ostringstream title;
  title << "slvnav tune " << config_file << ": method '" << spec.method << "' tuned as '" << spec.tuned_name << "'\n"
        << "objective on " << r.tune_seeds.size() << " tuning seeds: " << number(start.objective).dump()
        << " at the start, " << number(best.objective).dump() << " tuned";
  if (!r.held_out_seeds.empty())
    title << "; on " << r.held_out_seeds.size() << " held-out seeds: " << number(r.held_out_start.objective).dump()
          << " at the start, " << number(r.held_out_tuned.objective).dump() << " tuned";
  title << "\nrun it beside the file's methods: slvnav compare <this file>\n"
        << "after each value its origin (the tune: block's parameter for the tuned ones)";
  files.emplace_back("tuned.yaml", effective_config_yaml(top, title.str()));

  Json j;
  j["file"] = config_file;
  j["config_hash"] = plan.config_hash;
  j["method"] = spec.method;
  j["tuned_method"] = spec.tuned_name;
  Json params = Json::array();
  for (const TuneParameter& p : spec.parameters)
    params.push_back({{"path", p.path}, {"bounds", {p.lo, p.hi}}, {"scale", p.log_scale ? "log" : "linear"},
                      {"start", p.start}});
  j["parameters"] = params;
  Json obj;
  obj["definition"] = objective_definition(spec.objective);
  for (const auto& [key, w] : {std::pair{"rmse", &spec.objective.rmse_weight},
                               std::pair{"max_abs", &spec.objective.max_abs_weight}}) {
    Json m = Json::object();
    for (int c = 0; c < kNumErrorChannels; ++c)
      if ((*w)[static_cast<std::size_t>(c)] != 0.0) m[kErrorChannelNames[c]] = (*w)[static_cast<std::size_t>(c)];
    obj[key] = m;
  }
  obj["nees"] = {{"attitude", spec.objective.nees_attitude_weight},
                 {"position", spec.objective.nees_position_weight}};
  obj["over_seeds"] = spec.objective.median ? "median" : "mean";
  j["objective"] = obj;
  j["optimizer"] = {{"algorithm", algorithm_name(spec.algorithm)},
                    {"max_evaluations", spec.max_evaluations},
                    {"grid_points", spec.grid_points},
                    {"tolerance", spec.tolerance},
                    {"stop_reason", r.stop_reason}};
  j["tune_seeds"] = r.tune_seeds;
  j["held_out_seeds"] = r.held_out_seeds;
  Json evs = Json::array();
  for (const TuneEvaluation& ev : r.evaluations) evs.push_back(evaluation_json(ev));
  j["evaluations"] = evs;
  j["start"] = {{"evaluation", r.start}, {"values", start.values}, {"objective", number(start.objective)}};
  j["best"] = {{"evaluation", r.best}, {"values", best.values}, {"objective", number(best.objective)}};
  if (!r.held_out_seeds.empty())
    j["held_out"] = {{"start", evaluation_json(r.held_out_start)}, {"tuned", evaluation_json(r.held_out_tuned)}};
  files.emplace_back("tune.json", j.dump(2) + "\n");

  std::ostringstream csv;
  csv << "parameter,path,value,objective,is_best\n";
  csv.precision(17);
  for (std::size_t p = 0; p < r.landscape.size(); ++p)
    for (std::size_t i : r.landscape[p]) {
      const TuneEvaluation& ev = r.evaluations[i];
      csv << p << ',' << spec.parameters[p].path << ',' << ev.values[p] << ',';
      if (std::isfinite(ev.objective)) csv << ev.objective;
      csv << ',' << (i == r.best ? 1 : 0) << '\n';
    }
  files.emplace_back("landscape.csv", csv.str());
  files.emplace_back("tune.txt", format_tune_table(spec, r));
  return files;
}

std::string format_tune_table(const TuneSpec& spec, const TuneResult& r) {
  const TuneEvaluation& best = r.evaluations[r.best];
  const TuneEvaluation& start = r.evaluations[r.start];
  std::ostringstream os;
  char buf[256];
  os << "tune '" << spec.method << "' -> '" << spec.tuned_name << "': " << algorithm_name(spec.algorithm) << ", "
     << r.evaluations.size() << " evaluations on " << r.tune_seeds.size() << " tuning seeds (" << r.stop_reason
     << ")\nobjective: " << objective_definition(spec.objective) << "\n";
  std::size_t w = 10;
  for (const TuneParameter& p : spec.parameters) w = std::max(w, p.path.size() + 2);
  std::snprintf(buf, sizeof buf, "%-*s %14s %14s   %s\n", static_cast<int>(w), "parameter", "start", "tuned",
                "bounds");
  os << buf;
  for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
    const TuneParameter& p = spec.parameters[i];
    std::snprintf(buf, sizeof buf, "%-*s %14.6g %14.6g   [%g, %g]%s\n", static_cast<int>(w), p.path.c_str(),
                  start.values[i], best.values[i], p.lo, p.hi, p.log_scale ? " log" : "");
    os << buf;
  }
  const auto cell = [](double v) {
    char b[32];
    if (std::isfinite(v))
      std::snprintf(b, sizeof b, "%14.6g", v);
    else
      std::snprintf(b, sizeof b, "%14s", "inf");
    return std::string(b);
  };
  std::snprintf(buf, sizeof buf, "%-*s %14s %14s\n", static_cast<int>(w), "objective", "tuning seeds",
                "held-out seeds");
  os << buf;
  const bool held = !r.held_out_seeds.empty();
  os << std::string(w, ' ').replace(0, 5, "start") << " " << cell(start.objective) << " "
     << (held ? cell(r.held_out_start.objective) : std::string(14, ' ')) << "\n";
  os << std::string(w, ' ').replace(0, 5, "tuned") << " " << cell(best.objective) << " "
     << (held ? cell(r.held_out_tuned.objective) : std::string(14, ' ')) << "\n";
  return os.str();
}

}  // namespace slvnav::engine
