// RowQueue (engine/src/row_queue.hpp), the hand-over of a method's rows to other workers: whatever helpers take
// part, the sink sees every row once, in the order it was produced; the queue never holds more than its bound;
// a sink's failure reaches the producer, drops the rows after it, and abandon() waits for a helper's batch.
#include "row_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>
#include <vector>

namespace slvnav::engine {
namespace {

// Records each row's time stamp, points as t and updates as -t, and fails at one of them when asked.
class RecordingSink final : public RowSink {
 public:
  explicit RecordingSink(long fail_at = -1) : fail_at_(fail_at) {}
  void point(const TrajectoryPoint& p) override { record(p.t); }
  void update(const UpdateRecord& u) override { record(-u.t); }
  std::vector<long> seen;
  std::atomic<int> inside{0};  // consumers inside the sink at once: must stay <= 1
  std::atomic<int> most_inside{0};

 private:
  void record(long t) {
    const int now = ++inside;
    if (now > most_inside) most_inside = now;
    if (static_cast<long>(seen.size()) == fail_at_) {
      --inside;
      throw std::runtime_error("cannot write 'x.csv' (disk full?)");
    }
    seen.push_back(t);
    for (volatile int spin = 0; spin < 200; ++spin) {
    }  // a little work per row, as writing one does: two consumers at once would overlap here
    --inside;
  }
  long fail_at_;
};

// Rows first..last: every third one an update.
void produce(RowQueue& q, long first, long last) {
  for (long t = first; t <= last; ++t) {
    if (t % 3 == 0) {
      UpdateRecord u;
      u.t = t;
      u.reason = "a reason longer than the small-string buffer, to be copied";
      q.update(u);
    } else {
      TrajectoryPoint p;
      p.t = t;
      q.point(p);
    }
  }
}

std::vector<long> expected(long n) {
  std::vector<long> v;
  for (long t = 1; t <= n; ++t) v.push_back(t % 3 == 0 ? -t : t);
  return v;
}

TEST(RowQueue, EveryRowReachesTheSinkOnceInOrderWhoeverConsumes) {
  // The bound's worth of batches wait before the helpers start, so that they find many at once; then the producer
  // goes on beside them (and consumes itself whenever they fall behind the bound).
  const long bound = static_cast<long>(RowQueue::kBatchRows * RowQueue::kMaxWaiting);
  const long n = 5 * bound;
  for (int helpers : {0, 1, 3}) {
    RecordingSink sink;
    std::condition_variable ready;
    RowQueue q(sink, ready);
    std::atomic<bool> done{false};
    std::atomic<long> helped{0};
    produce(q, 1, bound);
    std::vector<std::thread> pool;
    for (int h = 0; h < helpers; ++h)
      pool.emplace_back([&] {
        while (!done)
          if (q.help()) ++helped;
      });
    produce(q, bound + 1, n);
    q.finish();
    done = true;
    for (std::thread& t : pool) t.join();
    EXPECT_EQ(sink.seen, expected(n)) << helpers << " helper(s)";
    EXPECT_EQ(sink.most_inside.load(), 1) << helpers << " helper(s)";
    EXPECT_FALSE(q.help());  // nothing left
    if (helpers == 0) {
      EXPECT_EQ(helped.load(), 0);
    }
  }
}

TEST(RowQueue, WithoutHelpersTheProducerConsumesBeyondTheBound) {
  RecordingSink sink;
  std::condition_variable ready;
  RowQueue q(sink, ready);
  const long bound = static_cast<long>(RowQueue::kBatchRows * RowQueue::kMaxWaiting);
  produce(q, 1, bound);  // fills the bound: nothing consumed yet
  EXPECT_TRUE(sink.seen.empty());
  // Two batches more: the producer's hand-overs consume the oldest ones.
  produce(q, bound + 1, bound + 2 * static_cast<long>(RowQueue::kBatchRows));
  EXPECT_FALSE(sink.seen.empty());
  EXPECT_EQ(sink.seen.front(), 1);
  q.finish();
  EXPECT_EQ(sink.seen.size(), static_cast<std::size_t>(bound + 2 * static_cast<long>(RowQueue::kBatchRows)));
}

TEST(RowQueue, ASinkFailureReachesTheProducerAndDropsTheRowsAfterIt) {
  for (int helpers : {0, 1}) {
    const long fail_at = 1000;  // inside the eighth batch
    RecordingSink sink(fail_at);
    std::condition_variable ready;
    RowQueue q(sink, ready);
    std::atomic<bool> done{false};
    std::vector<std::thread> pool;
    for (int h = 0; h < helpers; ++h)
      pool.emplace_back([&] {
        while (!done) q.help();
      });
    std::string message;
    try {
      produce(q, 1, 20000);  // may throw at a hand-over once a helper met the failure
      q.finish();
    } catch (const std::runtime_error& e) {
      message = e.what();
      q.abandon();
    }
    done = true;
    for (std::thread& t : pool) t.join();
    EXPECT_EQ(message, "cannot write 'x.csv' (disk full?)") << helpers << " helper(s)";
    EXPECT_EQ(sink.seen, std::vector<long>(expected(fail_at))) << helpers << " helper(s)";
  }
}

TEST(RowQueue, AbandonWaitsForABatchInProgressAndDropsTheRest) {
  // A sink that takes its time: abandon() returns only after the helper's batch is through, and no row follows.
  class SlowSink final : public RowSink {
   public:
    void point(const TrajectoryPoint&) override {
      started = true;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      ++rows;
    }
    void update(const UpdateRecord&) override { point({}); }
    std::atomic<bool> started{false};
    std::atomic<long> rows{0};
  } sink;
  std::condition_variable ready;
  RowQueue q(sink, ready);
  produce(q, 1, 4 * static_cast<long>(RowQueue::kBatchRows));  // four batches waiting
  std::thread helper([&] { q.help(); });
  while (!sink.started) std::this_thread::yield();
  q.abandon();
  const long after_abandon = sink.rows;
  helper.join();
  EXPECT_EQ(after_abandon, static_cast<long>(RowQueue::kBatchRows));  // the helper's batch, whole
  EXPECT_EQ(sink.rows.load(), static_cast<long>(RowQueue::kBatchRows));
  EXPECT_FALSE(q.help());
}

}  // namespace
}  // namespace slvnav::engine
