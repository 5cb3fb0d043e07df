#pragma once
// Internal to the engine (run_comparison, engine/src/comparison.cpp; tests/engine/test_row_queue.cpp).
#include <slvnav/engine/runner.hpp>

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <variant>
#include <vector>

namespace slvnav::engine {

/// Ours, for two or more threads (README "Two cores"): a method's rows pass through this queue on their way to
/// their sink (the method's ScoringSink), so that a worker left without jobs scores and writes the rows of a method
/// still running on another one, instead of idling while that method's own worker does all of its work.
/// Who calls what: the method's worker is the producer (point(), update(), then finish(), or abandon() when the
/// method failed); any other worker may call help() at any time while the queue is alive.
/// The producer hands its rows over in batches (one lock a batch, not a row); the batches are consumed in order,
/// one at a time by one consumer at a time, so every file and every score is the same bytes as with the sink
/// called directly. Bounded: with more than kMaxWaiting batches waiting, the producer consumes them itself. A row
/// that fails (a file that cannot be written) stops the consuming; the failure reaches the producer at its next
/// hand-over or at finish(), so the method fails as it would have, later by at most the rows queued.
class RowQueue final : public RowSink {
 public:
  static constexpr std::size_t kBatchRows = 128;
  static constexpr std::size_t kMaxWaiting = 8;  // 1024 rows of 512 bytes: 0.5 MiB

  /// `ready` is notified at every hand-over (helpers wait on it).
  RowQueue(RowSink& sink, std::condition_variable& ready) : sink_(sink), ready_(ready) {
    open_.reserve(kBatchRows);
  }
  void point(const TrajectoryPoint& p) override {
    open_.emplace_back(p);
    if (open_.size() == kBatchRows) hand_over();
  }
  void update(const UpdateRecord& u) override {
    open_.emplace_back(u);
    if (open_.size() == kBatchRows) hand_over();
  }
  /// The method's worker, when the method has run: every row consumed (by whoever) or the failure rethrown.
  void finish() {
    hand_over();
    while (consume_one(true)) {
    }
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (failure_) std::rethrow_exception(failure_);
  }
  /// The method's worker, when the method failed: waits for a helper's batch in progress and drops the rest, so
  /// that the sink can go.
  void abandon() {
    std::lock_guard<std::mutex> turn(consumer_mutex_);
    std::lock_guard<std::mutex> lock(queue_mutex_);
    waiting_.clear();
  }
  /// Another worker: consumes one waiting batch unless another consumer is at it; false when it did nothing.
  bool help() { return consume_one(false); }

 private:
  using Row = std::variant<TrajectoryPoint, UpdateRecord>;

  void hand_over() {
    bool over = false;
    if (!open_.empty()) {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      if (failure_) std::rethrow_exception(failure_);
      waiting_.push_back(std::move(open_));
      over = waiting_.size() > kMaxWaiting;
      open_.clear();
      if (!spare_.empty()) {
        open_ = std::move(spare_.back());  // a consumed batch's memory, cleared
        spare_.pop_back();
      }
    }
    open_.reserve(kBatchRows);
    ready_.notify_one();
    while (over && consume_one(true)) {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      over = waiting_.size() > kMaxWaiting;
    }
  }

  // Consumes the oldest waiting batch. `wait`: for the consumer's turn; otherwise gives up when another consumer
  // holds it. The consumer lock is held from taking the batch to its last row, so batches are consumed in order.
  bool consume_one(bool wait) {
    std::unique_lock<std::mutex> turn(consumer_mutex_, std::defer_lock);
    if (wait) {
      turn.lock();
    } else if (!turn.try_lock()) {
      return false;
    }
    std::vector<Row> batch;
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      if (waiting_.empty()) return false;
      batch = std::move(waiting_.front());
      waiting_.pop_front();
      if (failure_) return true;  // dropped: the method fails
    }
    std::exception_ptr failure;
    try {
      for (const Row& row : batch) {
        if (const TrajectoryPoint* p = std::get_if<TrajectoryPoint>(&row))
          sink_.point(*p);
        else
          sink_.update(std::get<UpdateRecord>(row));
      }
    } catch (...) {
      failure = std::current_exception();
    }
    batch.clear();
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (failure) failure_ = failure;
    spare_.push_back(std::move(batch));
    return true;
  }

  RowSink& sink_;
  std::condition_variable& ready_;
  std::vector<Row> open_;  // the method's worker's own
  std::mutex consumer_mutex_;
  std::mutex queue_mutex_;  // guards the members below
  std::deque<std::vector<Row>> waiting_;
  std::vector<std::vector<Row>> spare_;
  std::exception_ptr failure_;
};

}  // namespace slvnav::engine
