#include "spray/daemon/cycle_scheduler.hpp"

#include <stdexcept>
#include <string>

namespace spray::daemon {

CycleScheduler::CycleScheduler(Clock& clock, int64_t period_ns, OverrunPolicy policy)
    : clock_(clock), period_ns_(period_ns), policy_(policy) {
  if (period_ns <= 0) {
    throw std::invalid_argument("loop period must be > 0 ns, got " + std::to_string(period_ns));
  }
}

void CycleScheduler::start(int64_t first_deadline_ns) noexcept {
  next_deadline_ns_ = first_deadline_ns;
  started_ = true;
  in_cycle_ = false;
}

CycleTick CycleScheduler::wait_next() noexcept {
  if (!started_) start(clock_.now_ns() + period_ns_);
  deadline_ns_ = next_deadline_ns_;
  woke_ns_ = clock_.sleep_until(deadline_ns_);
  wake_latency_.record(woke_ns_ - deadline_ns_);
  // Default grid step; end_cycle() moves it further when the work overran.
  next_deadline_ns_ = deadline_ns_ + period_ns_;
  in_cycle_ = true;
  CycleTick tick{cycles_, deadline_ns_, woke_ns_, pending_skipped_};
  pending_skipped_ = 0;
  ++cycles_;
  return tick;
}

void CycleScheduler::end_cycle(int64_t work_done_ns) noexcept {
  if (!in_cycle_) return;  // end_cycle without wait_next: nothing to account
  in_cycle_ = false;
  work_time_.record(work_done_ns - woke_ns_);
  if (work_done_ns <= next_deadline_ns_) {
    streak_ = 0;
    return;
  }
  ++overruns_;
  ++streak_;
  if (streak_ > max_streak_) max_streak_ = streak_;
  if (policy_.skip_missed) {
    // Next future multiple of the period on the original grid (ceil division, no loop).
    const int64_t late_ns = work_done_ns - next_deadline_ns_;
    const int64_t missed = (late_ns + period_ns_ - 1) / period_ns_;
    next_deadline_ns_ += missed * period_ns_;
    skipped_ += static_cast<uint64_t>(missed);
    pending_skipped_ += static_cast<uint64_t>(missed);
  }
}

void CycleScheduler::reset_statistics() noexcept {
  cycles_ = overruns_ = skipped_ = pending_skipped_ = 0;
  streak_ = max_streak_ = 0;
  wake_latency_.reset();
  work_time_.reset();
}

}  // namespace spray::daemon
