// The io thread's pacing, against a simulated loop that queues one telemetry sample per period
// with wake-up jitter: one wake-up per sample (not a poll), every sample drained soon after it
// was queued, a late sample retried briefly, a silent loop waited for by the period.
#include "spray/daemon/drain_pacer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

namespace spray::daemon {
namespace {

constexpr int64_t kMs = 1'000'000;

struct Drained {
  int wakes = 0;
  int64_t worst_wait_ns = 0;  // queued → drained, after the first
  std::size_t drained = 0;
};

// Samples queued at queued_ns[i] with loop time stamp_ns[i]; the io thread wakes where the pacer
// says and drains whatever has been queued by then.
Drained run(DrainPacer& pacer, const std::vector<int64_t>& stamp_ns,
            const std::vector<int64_t>& queued_ns, int64_t end_ns) {
  Drained d;
  int64_t now = 0;
  std::size_t next = 0;
  while (now < end_ns) {
    ++d.wakes;
    int64_t newest = -1;
    while (next < queued_ns.size() && queued_ns[next] <= now) {
      // The first sample gives the phase: it may wait up to a period, the others must not.
      if (next > 0) d.worst_wait_ns = std::max(d.worst_wait_ns, now - queued_ns[next]);
      newest = stamp_ns[next++];
    }
    const int64_t wake = pacer.next_wake_ns(now, newest);
    EXPECT_GT(wake, now);
    now = wake;
  }
  d.drained = next;
  return d;
}

TEST(DrainPacer, WakesOncePerSampleJustAfterTheLoopQueuedIt) {
  DrainPacer pacer({10 * kMs, 1 * kMs, 50 * kMs, 3});
  std::mt19937 rng(7);
  std::uniform_int_distribution<int64_t> jitter(20'000, 400'000);  // the loop's wake-up latency
  std::vector<int64_t> stamp, queued;
  for (int k = 1; k <= 1000; ++k) {
    stamp.push_back(k * 10 * kMs + jitter(rng));
    queued.push_back(stamp.back() + 15'000);  // the cycle's work before the push
  }
  const Drained d = run(pacer, stamp, queued, 1000 * 10 * kMs + 5 * kMs);
  EXPECT_EQ(d.drained, stamp.size());
  EXPECT_LE(d.wakes, 1000 + 5);            // a 2 ms poll would wake 5000 times
  EXPECT_LE(d.worst_wait_ns, 2 * kMs);     // never a period late: the gaps stay one period
}

TEST(DrainPacer, RetriesALateSampleBrieflyThenFallsBackToThePeriod) {
  DrainPacer pacer({10 * kMs, 1 * kMs, 50 * kMs, 3});
  // A sample at 10 ms: the next is expected at 20 ms, so the pacer wakes at 21 ms.
  EXPECT_EQ(pacer.next_wake_ns(10 * kMs + 10'000, 10 * kMs), 21 * kMs);
  // Not there: short waits, `retries` times,
  EXPECT_EQ(pacer.next_wake_ns(21 * kMs, -1), 22 * kMs);
  EXPECT_EQ(pacer.next_wake_ns(22 * kMs, -1), 23 * kMs);
  EXPECT_EQ(pacer.next_wake_ns(23 * kMs, -1), 24 * kMs);
  // then by the period: a stalled loop does not make a poller of the io thread.
  EXPECT_EQ(pacer.next_wake_ns(24 * kMs, -1), 34 * kMs);
  EXPECT_EQ(pacer.next_wake_ns(34 * kMs, -1), 44 * kMs);
  // The loop is back: aligned to its samples again.
  EXPECT_EQ(pacer.next_wake_ns(44 * kMs, 43 * kMs + 100'000), 54 * kMs + 100'000);
}

TEST(DrainPacer, ASilentOrForeignClockLoopIsWaitedForByThePeriodCappedAtMaxSleep) {
  DrainPacer slow({1000 * kMs, 1 * kMs, 50 * kMs, 3});  // telemetry at 1 Hz
  EXPECT_EQ(slow.next_wake_ns(5 * kMs, -1), 55 * kMs);
  // A sample 1 s ago: the next is due in 1 s; status and events still go out every 50 ms.
  EXPECT_EQ(slow.next_wake_ns(2000 * kMs, 1999 * kMs), 2050 * kMs);
  DrainPacer p({10 * kMs, 1 * kMs, 50 * kMs, 3});
  // Simulated loop time (starts at 0) against a monotonic clock at hours: by the period.
  EXPECT_EQ(p.next_wake_ns(3'600'000 * kMs, 20 * kMs), 3'600'010 * kMs);
}

TEST(DrainPacer, ABacklogIsFollowedByAShortWaitNotAPeriod) {
  DrainPacer p({10 * kMs, 1 * kMs, 50 * kMs, 3});
  // The thread was held up: it drained up to a sample from 30 ms ago; the next is overdue.
  EXPECT_EQ(p.next_wake_ns(100 * kMs, 70 * kMs), 101 * kMs);
}

}  // namespace
}  // namespace spray::daemon
