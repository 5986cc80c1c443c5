#pragma once
// The loop's timing and overrun policy in one place (ros2_control_node style): sleep to an
// absolute deadline, measure wake-up latency, count overruns and the overrun streak, and skip
// missed deadlines instead of running them back-to-back. No allocation, no locks, no throws after
// construction; works unchanged on SimulatedClock (latency 0, no overruns).
#include <cstdint>

#include "spray/daemon/clock.hpp"
#include "spray/daemon/latency_histogram.hpp"

namespace spray::daemon {

struct OverrunPolicy {
  // Consecutive overruns after which streak_tripped() asks the supervisor for the safe state.
  // 0 disables the trip.
  uint32_t safe_after_streak = 10;
  // true: after an overrun the next deadline is the next future multiple of the period (missed
  // ones are counted in skipped()). false: catch up by running missed cycles back-to-back.
  bool skip_missed = true;
};

struct CycleTick {
  uint64_t index = 0;        // 0-based cycle number (counts executed cycles only)
  int64_t deadline_ns = 0;   // the deadline this cycle was scheduled for
  int64_t woke_ns = 0;       // when sleep_until returned
  uint64_t skipped = 0;      // deadlines skipped just before this cycle
  int64_t latency_ns() const noexcept { return woke_ns - deadline_ns; }
};

class CycleScheduler {
 public:
  // Throws std::invalid_argument when period_ns <= 0.
  CycleScheduler(Clock& clock, int64_t period_ns, OverrunPolicy policy = {});

  // Anchor the deadline grid: the first wait_next() sleeps until first_deadline_ns. Without it
  // the first deadline is now + period.
  void start(int64_t first_deadline_ns) noexcept;

  // Sleep until the next deadline, record the wake-up latency, return the tick.
  CycleTick wait_next() noexcept;

  // Work for the current tick finished at work_done_ns. Past the next deadline = overrun.
  void end_cycle(int64_t work_done_ns) noexcept;
  void end_cycle() noexcept { end_cycle(clock_.now_ns()); }

  uint64_t cycles() const noexcept { return cycles_; }
  uint64_t overruns() const noexcept { return overruns_; }
  uint32_t overrun_streak() const noexcept { return streak_; }
  uint32_t max_overrun_streak() const noexcept { return max_streak_; }
  uint64_t skipped() const noexcept { return skipped_; }
  bool streak_tripped() const noexcept {
    return policy_.safe_after_streak != 0 && streak_ >= policy_.safe_after_streak;
  }

  int64_t period_ns() const noexcept { return period_ns_; }
  int64_t next_deadline_ns() const noexcept { return next_deadline_ns_; }
  const OverrunPolicy& policy() const noexcept { return policy_; }
  const LatencyHistogram& wake_latency() const noexcept { return wake_latency_; }
  const LatencyHistogram& work_time() const noexcept { return work_time_; }  // done − woke
  void reset_statistics() noexcept;  // counters and histograms; keeps the deadline grid

 private:
  Clock& clock_;
  int64_t period_ns_;
  OverrunPolicy policy_;
  bool started_ = false;
  bool in_cycle_ = false;
  int64_t deadline_ns_ = 0;       // current tick's deadline
  int64_t woke_ns_ = 0;
  int64_t next_deadline_ns_ = 0;
  uint64_t pending_skipped_ = 0;  // skipped since the last tick, reported in the next tick
  uint64_t cycles_ = 0, overruns_ = 0, skipped_ = 0;
  uint32_t streak_ = 0, max_streak_ = 0;
  LatencyHistogram wake_latency_;
  LatencyHistogram work_time_;
};

}  // namespace spray::daemon
