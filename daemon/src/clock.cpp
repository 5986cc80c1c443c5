#include "spray/daemon/clock.hpp"

#include <cerrno>
#include <ctime>

namespace spray::daemon {

namespace {
constexpr int64_t kNsPerS = 1'000'000'000;
}

int64_t MonotonicClock::now_ns() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

int64_t MonotonicClock::sleep_until(int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(deadline_ns % kNsPerS);
  // Absolute deadline: an EINTR restart sleeps to the same instant, so no drift accumulates.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  return now_ns();
}

}  // namespace spray::daemon
