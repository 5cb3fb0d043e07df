#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <mutex>
#include <thread>

namespace slvnav::engine {

ComparisonResult run_comparison(const RunPlan& plan, const PluginRegistry& registry, const std::vector<int>& chosen,
                                int threads, const std::function<void(double)>& on_progress) {
  using Clock = std::chrono::steady_clock;
  ComparisonResult r;
  const auto t0 = Clock::now();
  r.scenario = run_scenario(plan, registry);
  const auto t1 = Clock::now();
  std::vector<int> idx = chosen;
  if (idx.empty())
    for (std::size_t i = 0; i < plan.methods.size(); ++i) idx.push_back(static_cast<int>(i));
  const std::size_t n = idx.size();
  r.methods.resize(n);
  r.evaluations.resize(n);
  const Stream& ref = r.scenario.stream(plan.reference);
  std::vector<std::atomic<double>> progress(n);
  for (auto& p : progress) p = 0.0;
  std::vector<std::exception_ptr> failures(n);
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    for (std::size_t k = next++; k < n; k = next++) {
      try {
        r.methods[k] = run_method(plan, plan.methods[static_cast<std::size_t>(idx[k])], r.scenario, registry, &progress[k]);
        // Scored by the same worker: evaluate() only reads the reference and this method's result.
        r.evaluations[k] = evaluate(r.methods[k], ref, &plan.metrics);
        check_reference_coverage(r.methods[k], r.evaluations[k], plan.min_reference_coverage);
      } catch (...) {
        failures[k] = std::current_exception();
      }
      progress[k] = 1.0;
    }
  };
  const int nthreads = std::max(1, std::min<int>(threads, static_cast<int>(n)));
  std::vector<std::thread> pool;
  for (int t = 0; t < nthreads; ++t) pool.emplace_back(worker);
  if (on_progress) {
    // The calling thread only reports progress (it sleeps between reports); the pool does the work.
    auto done = [&] {
      for (auto& p : progress)
        if (p.load() < 1.0) return false;
      return true;
    };
    while (!done()) {
      double sum = 0.0;
      for (auto& p : progress) sum += p.load();
      on_progress(sum / static_cast<double>(n));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  for (auto& t : pool) t.join();
  if (on_progress) on_progress(1.0);
  for (std::size_t k = 0; k < n; ++k)
    if (failures[k]) std::rethrow_exception(failures[k]);  // the first failing method, in method order
  const auto t2 = Clock::now();
  r.seconds_scenario = std::chrono::duration<double>(t1 - t0).count();
  r.seconds_methods = std::chrono::duration<double>(t2 - t1).count();
  return r;
}

}  // namespace slvnav::engine
