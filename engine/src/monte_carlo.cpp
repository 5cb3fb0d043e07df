// Monte Carlo over seeds: the same comparison with derived seeds, reported as median and spread.
#include "text_format.hpp"

#include <slvnav/engine/comparison.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <sstream>
#include <thread>

namespace slvnav::engine {

using Json = nlohmann::ordered_json;

std::uint64_t monte_carlo_seed(std::uint64_t base, int k) {
  return k == 0 ? base : derive_seed(base, "monte_carlo/" + std::to_string(k));
}

namespace {

/// Linear-interpolated percentile of `v` (p in [0, 1]).
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

Json spread(const std::vector<double>& v) {
  return {{"median", percentile(v, 0.5)}, {"p25", percentile(v, 0.25)}, {"p75", percentile(v, 0.75)},
          {"min", percentile(v, 0.0)}, {"max", percentile(v, 1.0)}};
}

}  // namespace

MonteCarloResult run_monte_carlo(const RunPlan& plan, const PluginRegistry& registry, const std::vector<int>& chosen,
                                 int n_runs, int threads, const ProgressCallback& on_progress,
                                 ComparisonResult* first, const RowOutput& first_rows, ShardSpec shard) {
  MonteCarloResult mc;
  for (int k = shard.index; k < std::max(1, n_runs); k += std::max(1, shard.count)) mc.run_numbers.push_back(k);
  const std::size_t n = mc.run_numbers.size();
  mc.seeds.resize(n);
  mc.runs.resize(n);
  mc.accepted.resize(n);
  mc.formed.resize(n);
  for (std::size_t k = 0; k < n; ++k) mc.seeds[k] = monte_carlo_seed(plan.seed, mc.run_numbers[k]);
  std::vector<std::exception_ptr> failures(n);
  std::atomic<std::size_t> next{0}, done{0};
  auto worker = [&]() {
    for (std::size_t k = next++; k < n; k = next++) {
      try {
        const RunPlan p = with_seed(plan, mc.seeds[k]);
        const bool keep = mc.run_numbers[k] == 0 && first != nullptr;  // run 0 whole, for the output folder
        ComparisonResult r = run_comparison(p, registry, chosen, 1, {}, keep ? first_rows : RowOutput{RowPolicy::kDrop, {}});
        for (std::size_t m = 0; m < r.methods.size(); ++m) {
          Evaluation ev = keep ? r.evaluations[m] : std::move(r.evaluations[m]);
          ev.series.clear();
          ev.series.shrink_to_fit();
          mc.runs[k].push_back(std::move(ev));
          mc.accepted[k].push_back(r.methods[m].tally.accepted);
          mc.formed[k].push_back(r.methods[m].tally.formed);
        }
        if (keep) *first = std::move(r);
      } catch (...) {
        failures[k] = std::current_exception();
      }
      ++done;
    }
  };
  const int nthreads = std::max(1, std::min<int>(threads, static_cast<int>(n)));
  std::vector<std::thread> pool;
  for (int t = 0; t < nthreads; ++t) pool.emplace_back(worker);
  if (on_progress) {
    while (done.load() < n) {
      const std::size_t d = done.load();
      on_progress({"Monte Carlo runs", d, n, static_cast<double>(d) / static_cast<double>(n)});
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    on_progress({"Monte Carlo runs", n, n, 1.0});
  }
  for (auto& t : pool) t.join();
  for (std::size_t k = 0; k < n; ++k)
    if (failures[k]) std::rethrow_exception(failures[k]);
  return mc;
}

std::vector<std::string> method_names(const RunPlan& plan, const std::vector<int>& chosen) {
  std::vector<std::string> names;
  for (int i : plan.chosen_or_all(chosen)) names.push_back(plan.methods[static_cast<std::size_t>(i)].name);
  return names;
}

std::string format_monte_carlo_table(const RunPlan& plan, const MonteCarloResult& mc, const std::vector<int>& chosen) {
  return format_monte_carlo_table(method_names(plan, chosen), mc);
}

std::string format_monte_carlo_table(const std::vector<std::string>& names, const MonteCarloResult& mc) {
  std::size_t w = 14;
  for (const std::string& name : names) w = std::max(w, name.size() + 2);
  std::ostringstream os;
  std::string head = "RMSE, median [p25, p75] of " + std::to_string(mc.runs.size()) + " runs";
  os << head << "\n";
  std::string h = "";
  h.resize(w, ' ');
  os << h;
  os << channel_column_heads(24);
  os << "\n";
  for (std::size_t m = 0; m < names.size(); ++m) {
    std::string name = names[m];
    name.resize(w, ' ');
    os << name;
    for (int c = 0; c < kNumErrorChannels; ++c) {
      std::vector<double> v;
      for (const auto& run : mc.runs) v.push_back(run[m].stats[static_cast<std::size_t>(c)].rmse);
      char buf[64];
      const double med = percentile(v, 0.5), lo = percentile(v, 0.25), hi = percentile(v, 0.75);
      if (std::max(std::abs(med), std::abs(hi)) >= 1000)
        std::snprintf(buf, sizeof(buf), "%9.3g [%5.3g,%5.3g]", med, lo, hi);
      else
        std::snprintf(buf, sizeof(buf), "%8.3f [%6.3f,%6.3f]", med, lo, hi);
      char cell[64];
      std::snprintf(cell, sizeof(cell), "%24s", buf);
      os << cell;
    }
    os << "\n";
  }
  return os.str();
}

OutputExtras monte_carlo_files(const RunPlan& plan, const MonteCarloResult& mc, const std::vector<int>& chosen) {
  return monte_carlo_files(method_names(plan, chosen), mc);
}

OutputExtras monte_carlo_files(const std::vector<std::string>& names, const MonteCarloResult& mc) {
  OutputExtras out;
  Json j;
  j["runs"] = mc.runs.size();
  j["seeds"] = mc.seeds;
  Json methods = Json::object();
  TextBuffer csv;
  csv.put("run,seed,method,channel,rmse,mean,max_abs\n");
  for (std::size_t m = 0; m < names.size(); ++m) {
    const std::string& name = names[m];
    Json mj;
    Json metrics = Json::object();
    for (int c = 0; c < kNumErrorChannels; ++c) {
      std::vector<double> rmse, mean, mx;
      for (const auto& run : mc.runs) {
        const ChannelStats& s = run[m].stats[static_cast<std::size_t>(c)];
        rmse.push_back(s.rmse);
        mean.push_back(s.mean);
        mx.push_back(s.max_abs);
      }
      metrics[kErrorChannelNames[c]] = {{"unit", kErrorChannelUnits[c]}, {"rmse", spread(rmse)}, {"mean", spread(mean)},
                                        {"max_abs", spread(mx)}};
    }
    mj["metrics"] = metrics;
    std::vector<double> nees_att, nees_pos, acc_frac;
    for (std::size_t k = 0; k < mc.runs.size(); ++k) {
      if (mc.runs[k][m].mean_nees_att >= 0) nees_att.push_back(mc.runs[k][m].mean_nees_att);
      if (mc.runs[k][m].mean_nees_pos >= 0) nees_pos.push_back(mc.runs[k][m].mean_nees_pos);
      if (mc.formed[k][m] > 0)
        acc_frac.push_back(static_cast<double>(mc.accepted[k][m]) / static_cast<double>(mc.formed[k][m]));
    }
    if (!nees_att.empty()) mj["mean_nees_attitude"] = spread(nees_att);
    if (!nees_pos.empty()) mj["mean_nees_position"] = spread(nees_pos);
    if (!acc_frac.empty()) mj["accepted_fraction"] = spread(acc_frac);
    methods[name] = mj;
    for (std::size_t k = 0; k < mc.runs.size(); ++k)
      for (int c = 0; c < kNumErrorChannels; ++c) {
        const ChannelStats& s = mc.runs[k][m].stats[static_cast<std::size_t>(c)];
        csv.integer(mc.run_numbers[k]).put(',').integer(mc.seeds[k]).put(',').put(name).put(',').put(kErrorChannelNames[c]).put(',');
        csv.general9(s.rmse).put(',').general9(s.mean).put(',').general9(s.max_abs).put('\n');
      }
  }
  j["methods"] = methods;
  out.files.push_back({"montecarlo.json", j.dump(2) + "\n"});
  out.files.push_back({"montecarlo_runs.csv", csv.take()});
  out.files.push_back({"montecarlo.txt", format_monte_carlo_table(names, mc)});
  return out;
}

}  // namespace slvnav::engine
