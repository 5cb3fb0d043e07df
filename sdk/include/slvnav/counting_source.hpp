// A measurement source that reports its counters once per run (header-only; no ABI of its own).
//
// Most sources count per sample (frames rejected and why, holds, ...) into plain integers, so that the per-sample
// path never allocates, and report them when the run ends. The run ends at finish() (after the last input) or, when
// a run is aborted before that, at stop() (plugin.hpp: the engine calls stop() after every start()). This base does
// the "once, at whichever comes first" part: the source calls count_into(context.reporter) in start(), and
// report_counters() is called exactly once per run, on the engine's thread that runs the node.
#pragma once

#include <slvnav/plugin.hpp>

#include <utility>

namespace slvnav {

class CountingSource : public MeasurementSource {
 public:
  /// A counting source emits nothing at the end of its input; one that does is not a CountingSource.
  Status finish(Emitter& out) final {
    (void)out;
    Status status = end_of_input();
    report_once();
    return status;
  }
  void stop() final {
    report_once();
    stopped();
  }

 protected:
  /// Called from start(): where this run's counters go (nullptr: nowhere).
  void count_into(Reporter* reporter) { counts_to_ = reporter; }

  /// Reports the counters accumulated since start() with reporter.count(...) (and, if wanted, one summary warning).
  virtual void report_counters(Reporter& reporter) = 0;

  /// Called by finish() before the counters are reported: what completes the run without emitting a sample
  /// (cross_light_renderer commits its write_folder recording here). An error fails the run.
  virtual Status end_of_input() { return Status::ok(); }
  /// Called by stop(), at the end of every run, finished or aborted (drop what an aborted run left unfinished).
  virtual void stopped() {}

 private:
  void report_once() {
    if (Reporter* r = std::exchange(counts_to_, nullptr)) report_counters(*r);
  }

  Reporter* counts_to_ = nullptr;
};

}  // namespace slvnav
