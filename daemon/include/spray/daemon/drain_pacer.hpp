#pragma once
// When the io thread next wakes to drain the loop's queues, in real time. The loop queues one
// telemetry sample per telemetry period; a thread that polls the queues every few milliseconds
// wakes 5-10 times per sample, and on a VM each wake-up costs as much CPU as the loop's whole
// cycle. The pacer wakes once per sample instead, just after the loop should have queued it:
// the newest sample's loop time + one period + a margin for the loop's own wake-up jitter.
// A sample that is late gets a few short retries, then the pacer falls back to the period.
// Pure: times in, time out (CLOCK_MONOTONIC ns, the loop's clock in real time).
#include <cstdint>

namespace spray::daemon {

struct DrainPacerParams {
  int64_t period_ns = 10'000'000;   // the loop's telemetry period
  int64_t margin_ns = 1'000'000;    // after the expected sample: covers the loop's wake-up jitter
  int64_t max_sleep_ns = 50'000'000;  // status, events and the console wait no longer than this
  int retries = 3;                  // short waits (margin) for a late sample before the period
};

class DrainPacer {
 public:
  explicit DrainPacer(const DrainPacerParams& params) noexcept;

  // After a drain at now_ns. newest_sample_ns: the loop time of the newest telemetry sample
  // drained this time, or -1 when there was none. Returns when to wake next (> now_ns).
  int64_t next_wake_ns(int64_t now_ns, int64_t newest_sample_ns) noexcept;

  const DrainPacerParams& params() const noexcept { return p_; }

 private:
  DrainPacerParams p_;
  int64_t expected_ns_ = -1;  // when the next sample should be queued; -1: not known
  int misses_ = 0;
};

}  // namespace spray::daemon
