#pragma once
// Injectable clock: the same loop runs on CLOCK_MONOTONIC at 1 kHz or in simulated time, as fast
// as the CPU allows. All times are nanoseconds on one monotonic axis.
#include <cstdint>

namespace spray::daemon {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual int64_t now_ns() const = 0;
  // Sleep until the absolute deadline. Returns the time actually woken (>= deadline normally).
  virtual int64_t sleep_until(int64_t deadline_ns) = 0;
  virtual bool simulated() const = 0;
};

// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME): never drifts, never busy-waits.
class MonotonicClock final : public Clock {
 public:
  int64_t now_ns() const override;
  int64_t sleep_until(int64_t deadline_ns) override;
  bool simulated() const override { return false; }
};

// Simulated time: sleeping jumps straight to the deadline, so wake-up latency is exactly 0.
class SimulatedClock final : public Clock {
 public:
  explicit SimulatedClock(int64_t start_ns = 0) : now_(start_ns) {}
  int64_t now_ns() const override { return now_; }
  int64_t sleep_until(int64_t deadline_ns) override {
    if (deadline_ns > now_) now_ = deadline_ns;
    return now_;
  }
  bool simulated() const override { return true; }
  void advance(int64_t dt_ns) { now_ += dt_ns; }

 private:
  int64_t now_;
};

}  // namespace spray::daemon
