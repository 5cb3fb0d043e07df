#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/errors.hpp>

#include "method_files.hpp"
#include "row_queue.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace slvnav::engine {

std::string format_progress(const Progress& p, double phase_elapsed_s) {
  const double f = std::clamp(p.fraction, 0.0, 1.0);
  constexpr int kWidth = 40;
  const int filled = static_cast<int>(f * kWidth);
  std::string line = "[" + std::string(static_cast<std::size_t>(filled), '#') +
                     std::string(static_cast<std::size_t>(kWidth - filled), ' ') + "] ";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%3d%%  %s", static_cast<int>(f * 100), p.phase);
  line += buf;
  if (p.total > 1) line += " " + std::to_string(p.done) + "/" + std::to_string(p.total);
  if (f >= 0.01 && f < 1.0 && phase_elapsed_s >= 1.0) {
    const long left = std::lround(phase_elapsed_s * (1.0 - f) / f);
    std::snprintf(buf, sizeof buf, "  about %ld:%02ld left", left / 60, left % 60);
    line += buf;
  }
  return line;
}

namespace {

/// A method's rows as it produces them, on its thread: scored at once and, with files, written to them.
class ScoringSink final : public RowSink {
 public:
  ScoringSink(Evaluator& evaluator, MethodFiles* files) : evaluator_(evaluator), files_(files) {}
  void point(const TrajectoryPoint& tp) override {
    const ErrorSample* e = evaluator_.add(tp);
    if (files_ == nullptr) return;
    files_->point(tp);
    if (e != nullptr) files_->error(*e);
  }
  void update(const UpdateRecord& u) override {
    if (files_ != nullptr) files_->update(u);
  }

 private:
  Evaluator& evaluator_;
  MethodFiles* files_;
};

}  // namespace

ComparisonResult run_comparison(const RunPlan& plan, const PluginRegistry& registry, const std::vector<int>& chosen,
                                int threads, const ProgressCallback& on_progress, const RowOutput& rows) {
  using Clock = std::chrono::steady_clock;
  ComparisonResult r;
  r.rows = rows.policy;
  const auto t0 = Clock::now();
  if (on_progress) on_progress({"scenario", 0, 1, 0.0});
  r.scenario = run_scenario(plan, registry, rows.policy != RowPolicy::kKeep, threads);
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
  // The jobs, heaviest first so that no long one starts last while the other threads idle: the methods with a
  // filter, then those with only a propagator, then (when the rows are written) the reference's files, then the
  // pose-only methods. Every result goes to its method's own slot, so the order changes no output byte.
  const auto weight = [&](std::size_t k) {
    const MethodSpec& spec = plan.methods[static_cast<std::size_t>(idx[k])];
    return spec.filter != nullptr ? 3 : spec.propagator != nullptr ? 2 : 0;
  };
  constexpr std::size_t kReferenceJob = static_cast<std::size_t>(-1);
  std::vector<std::size_t> jobs;
  for (std::size_t k = 0; k < n; ++k) jobs.push_back(k);
  std::stable_sort(jobs.begin(), jobs.end(), [&](std::size_t a, std::size_t b) { return weight(a) > weight(b); });
  std::exception_ptr reference_failure;
  if (rows.policy == RowPolicy::kWrite) {
    const auto light = std::find_if(jobs.begin(), jobs.end(), [&](std::size_t k) { return weight(k) < 2; });
    jobs.insert(light, kReferenceJob);
  }
  const int nthreads = std::max(1, std::min<int>(threads, static_cast<int>(jobs.size())));
  // With more than one thread, the rows of every method with a sink pass through a RowQueue that the workers without
  // jobs help to empty (README "Two cores"). `queues` holds the running methods' queues; a helper holds its own
  // reference, so a queue outlives a helper's last look at it.
  const bool share_rows = nthreads > 1 && rows.policy != RowPolicy::kKeep;
  std::mutex queues_mutex;
  std::condition_variable rows_ready;
  std::vector<std::shared_ptr<RowQueue>> queues;
  std::atomic<std::size_t> jobs_left{jobs.size()};
  const auto help_until_done = [&] {
    std::vector<std::shared_ptr<RowQueue>> running;
    while (jobs_left.load() > 0) {
      {
        std::lock_guard<std::mutex> lock(queues_mutex);
        running = queues;
      }
      bool helped = false;
      for (const std::shared_ptr<RowQueue>& q : running) helped = q->help() || helped;
      if (!helped) {
        std::unique_lock<std::mutex> lock(queues_mutex);
        rows_ready.wait_for(lock, std::chrono::milliseconds(2));
      }
    }
  };
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    // jobs_left falls when a job is done (the loop's step), so that helpers stay while any job runs.
    for (std::size_t j = next++; j < jobs.size(); j = next++, --jobs_left) {
      const std::size_t k = jobs[j];
      if (k == kReferenceJob) {
        try {
          write_reference_files(boost::filesystem::path(rows.folder), plan, r.scenario);
        } catch (...) {
          reference_failure = std::current_exception();
        }
        continue;
      }
      try {
        const MethodSpec& spec = plan.methods[static_cast<std::size_t>(idx[k])];
        // Scored by this worker (with several threads, partly by one without jobs: RowQueue); the evaluator only
        // reads the reference and this method's rows.
        if (rows.policy == RowPolicy::kKeep) {
          r.methods[k] = run_method(plan, spec, r.scenario, registry, &progress[k]);
          r.evaluations[k] = evaluate(r.methods[k], ref, &plan.metrics);
        } else {
          Evaluator evaluator(ref, &plan.metrics, false, true);
          std::optional<MethodFiles> files;
          if (rows.policy == RowPolicy::kWrite)
            files.emplace(boost::filesystem::path(rows.folder) / spec.name, plan, spec.name, r.scenario.t0);
          ScoringSink sink(evaluator, files ? &*files : nullptr);
          if (share_rows) {
            const auto queue = std::make_shared<RowQueue>(sink, rows_ready);
            {
              std::lock_guard<std::mutex> lock(queues_mutex);
              queues.push_back(queue);
            }
            // Off the list when the method is done, run or failed; abandon() first: after finish() it finds
            // nothing, after a failure it waits for a helper's batch so that the sink can go.
            struct Unlist {
              std::vector<std::shared_ptr<RowQueue>>& queues;
              std::mutex& mutex;
              const std::shared_ptr<RowQueue>& queue;
              ~Unlist() {
                queue->abandon();
                std::lock_guard<std::mutex> lock(mutex);
                queues.erase(std::find(queues.begin(), queues.end(), queue));
              }
            } unlist{queues, queues_mutex, queue};
            r.methods[k] = run_method(plan, spec, r.scenario, registry, &progress[k], queue.get());
            queue->finish();
          } else {
            r.methods[k] = run_method(plan, spec, r.scenario, registry, &progress[k], &sink);
          }
          if (files) files->close();
          r.evaluations[k] = evaluator.finish();
        }
        check_reference_coverage(r.methods[k], r.evaluations[k], plan.min_reference_coverage);
      } catch (...) {
        failures[k] = std::current_exception();
      }
      progress[k] = 1.0;
    }
    if (share_rows) help_until_done();
  };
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
      std::size_t finished = 0;
      for (auto& p : progress) {
        const double f = p.load();
        sum += f;
        finished += f >= 1.0 ? 1 : 0;
      }
      on_progress({"methods", finished, n, sum / static_cast<double>(n)});
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  for (auto& t : pool) t.join();
  if (on_progress) on_progress({"methods", n, n, 1.0});
  for (std::size_t k = 0; k < n; ++k)
    if (failures[k]) std::rethrow_exception(failures[k]);  // the first failing method, in method order
  if (reference_failure) std::rethrow_exception(reference_failure);
  const auto t2 = Clock::now();
  r.seconds_scenario = std::chrono::duration<double>(t1 - t0).count();
  r.seconds_methods = std::chrono::duration<double>(t2 - t1).count();
  return r;
}

}  // namespace slvnav::engine
