#include "spray/daemon/cycle_scheduler.hpp"
#include "spray/alloc/heap_allocation_counter.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

using spray::daemon::Clock;
using spray::daemon::CycleScheduler;
using spray::alloc::HeapAllocationCounter;
using spray::daemon::MonotonicClock;
using spray::daemon::OverrunPolicy;
using spray::daemon::SimulatedClock;

namespace {
constexpr int64_t kPeriod = 1'000'000;  // 1 kHz

// Wakes a fixed time after every deadline, like a real kernel timer with constant latency.
class LateClock final : public Clock {
 public:
  explicit LateClock(int64_t late_ns) : late_(late_ns) {}
  int64_t now_ns() const override { return now_; }
  int64_t sleep_until(int64_t deadline_ns) override {
    now_ = std::max(now_, deadline_ns + late_);
    return now_;
  }
  bool simulated() const override { return true; }
  void advance(int64_t dt) { now_ += dt; }

 private:
  int64_t late_;
  int64_t now_ = 0;
};
}  // namespace

TEST(CycleScheduler, RejectsNonPositivePeriod) {
  SimulatedClock clock;
  EXPECT_THROW(CycleScheduler(clock, 0), std::invalid_argument);
  EXPECT_THROW(CycleScheduler(clock, -5), std::invalid_argument);
}

TEST(CycleScheduler, SimulatedClockRunsOnTheGridWithZeroLatency) {
  SimulatedClock clock(5'000);
  CycleScheduler s(clock, kPeriod);
  for (uint64_t i = 0; i < 1000; ++i) {
    const auto tick = s.wait_next();
    EXPECT_EQ(tick.index, i);
    EXPECT_EQ(tick.deadline_ns, 5'000 + static_cast<int64_t>(i + 1) * kPeriod);
    EXPECT_EQ(tick.latency_ns(), 0);
    EXPECT_EQ(tick.skipped, 0u);
    s.end_cycle();
  }
  EXPECT_EQ(s.cycles(), 1000u);
  EXPECT_EQ(s.overruns(), 0u);
  EXPECT_EQ(s.skipped(), 0u);
  EXPECT_EQ(s.wake_latency().count(), 1000u);
  EXPECT_EQ(s.wake_latency().max_ns(), 0);
  EXPECT_EQ(clock.now_ns(), 5'000 + 1000 * kPeriod);
}

TEST(CycleScheduler, StartAnchorsTheFirstDeadline) {
  SimulatedClock clock;
  CycleScheduler s(clock, kPeriod);
  s.start(42 * kPeriod);
  EXPECT_EQ(s.wait_next().deadline_ns, 42 * kPeriod);
  s.end_cycle();
  EXPECT_EQ(s.wait_next().deadline_ns, 43 * kPeriod);
}

TEST(CycleScheduler, RecordsWakeUpLatency) {
  LateClock clock(7'000);
  CycleScheduler s(clock, kPeriod);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(s.wait_next().latency_ns(), 7'000);
    s.end_cycle();
  }
  EXPECT_EQ(s.wake_latency().percentile_ns(0.5), 7'000);
  EXPECT_EQ(s.wake_latency().max_ns(), 7'000);
  EXPECT_EQ(s.overruns(), 0u);
}

TEST(CycleScheduler, OverrunSkipsMissedDeadlines) {
  SimulatedClock clock;
  CycleScheduler s(clock, kPeriod);
  s.start(kPeriod);
  const auto t0 = s.wait_next();
  clock.advance(kPeriod * 5 / 2);  // work takes 2.5 periods
  s.end_cycle();
  EXPECT_EQ(s.overruns(), 1u);
  EXPECT_EQ(s.overrun_streak(), 1u);
  EXPECT_EQ(s.skipped(), 2u);  // deadlines t0+P and t0+2P are skipped
  const auto t1 = s.wait_next();
  EXPECT_EQ(t1.deadline_ns, t0.deadline_ns + 3 * kPeriod);
  EXPECT_EQ(t1.skipped, 2u);
  EXPECT_EQ(t1.index, 1u);
  s.end_cycle();
  EXPECT_EQ(s.overrun_streak(), 0u);
  EXPECT_EQ(s.overruns(), 1u);
  EXPECT_EQ(s.wait_next().skipped, 0u);
}

TEST(CycleScheduler, FinishingExactlyAtTheNextDeadlineIsNotAnOverrun) {
  SimulatedClock clock;
  CycleScheduler s(clock, kPeriod);
  s.wait_next();
  clock.advance(kPeriod);
  s.end_cycle();
  EXPECT_EQ(s.overruns(), 0u);
  EXPECT_EQ(s.skipped(), 0u);
}

TEST(CycleScheduler, WithoutSkippingMissedCyclesRunBackToBack) {
  SimulatedClock clock;
  CycleScheduler s(clock, kPeriod, OverrunPolicy{0, false});
  s.start(kPeriod);
  s.wait_next();
  clock.advance(kPeriod * 5 / 2);
  s.end_cycle();
  EXPECT_EQ(s.overruns(), 1u);
  EXPECT_EQ(s.skipped(), 0u);
  const auto t1 = s.wait_next();
  EXPECT_EQ(t1.deadline_ns, 2 * kPeriod);
  EXPECT_EQ(t1.latency_ns(), kPeriod * 3 / 2);  // woke late: the deadline had passed
  EXPECT_FALSE(s.streak_tripped());             // 0 disables the trip
}

TEST(CycleScheduler, StreakTripsAtThePolicyLimitAndResets) {
  SimulatedClock clock;
  CycleScheduler s(clock, kPeriod, OverrunPolicy{3, true});
  for (int i = 0; i < 3; ++i) {
    EXPECT_FALSE(s.streak_tripped());
    s.wait_next();
    clock.advance(kPeriod + 1);
    s.end_cycle();
  }
  EXPECT_EQ(s.overrun_streak(), 3u);
  EXPECT_TRUE(s.streak_tripped());
  s.wait_next();
  s.end_cycle();  // on time
  EXPECT_FALSE(s.streak_tripped());
  EXPECT_EQ(s.overrun_streak(), 0u);
  EXPECT_EQ(s.max_overrun_streak(), 3u);
  EXPECT_EQ(s.overruns(), 3u);
}

TEST(CycleScheduler, EndCycleWithoutTickIsIgnored) {
  SimulatedClock clock;
  CycleScheduler s(clock, kPeriod);
  s.end_cycle(10 * kPeriod);
  EXPECT_EQ(s.overruns(), 0u);
  EXPECT_EQ(s.work_time().count(), 0u);
}

TEST(CycleScheduler, ResetStatisticsKeepsTheGrid) {
  SimulatedClock clock;
  CycleScheduler s(clock, kPeriod);
  s.start(kPeriod);
  s.wait_next();
  clock.advance(2 * kPeriod);
  s.end_cycle();
  const int64_t next = s.next_deadline_ns();
  s.reset_statistics();
  EXPECT_EQ(s.overruns(), 0u);
  EXPECT_EQ(s.cycles(), 0u);
  EXPECT_EQ(s.wake_latency().count(), 0u);
  EXPECT_EQ(s.wait_next().deadline_ns, next);
}

TEST(CycleScheduler, MonotonicClockWakesAtOrAfterEachDeadline) {
  MonotonicClock clock;
  CycleScheduler s(clock, kPeriod);
  int64_t previous = 0;
  for (int i = 0; i < 20; ++i) {
    const auto tick = s.wait_next();
    EXPECT_GE(tick.woke_ns, tick.deadline_ns);
    EXPECT_GT(tick.deadline_ns, previous);
    EXPECT_EQ((tick.deadline_ns - s.next_deadline_ns() + kPeriod) % kPeriod, 0);
    previous = tick.deadline_ns;
    s.end_cycle();
  }
  EXPECT_EQ(s.cycles(), 20u);
  EXPECT_EQ(s.wake_latency().count(), 20u);
  EXPECT_EQ(s.wake_latency().clamped(), 0u);
}

TEST(CycleScheduler, CyclesWithoutHeapAllocation) {
  if (!HeapAllocationCounter::hooks_linked()) GTEST_SKIP() << "spray_alloc_counter not linked";
  SimulatedClock clock;
  CycleScheduler s(clock, kPeriod, OverrunPolicy{3, true});
  HeapAllocationCounter::track_this_thread();
  const uint64_t before = HeapAllocationCounter::this_thread_allocations();
  for (int i = 0; i < 10'000; ++i) {
    s.wait_next();
    if (i % 100 == 0) clock.advance(3 * kPeriod);  // overruns and skips too
    s.end_cycle();
    (void)s.wake_latency().percentile_ns(0.99);
  }
  const uint64_t after = HeapAllocationCounter::this_thread_allocations();
  HeapAllocationCounter::untrack_this_thread();
  EXPECT_EQ(after - before, 0u);
  EXPECT_EQ(s.overruns(), 100u);
}
