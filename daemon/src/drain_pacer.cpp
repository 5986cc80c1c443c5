#include "spray/daemon/drain_pacer.hpp"

#include <algorithm>

namespace spray::daemon {

DrainPacer::DrainPacer(const DrainPacerParams& params) noexcept : p_(params) {
  p_.period_ns = std::max<int64_t>(p_.period_ns, 1);
  p_.margin_ns = std::clamp<int64_t>(p_.margin_ns, 0, p_.period_ns);
  p_.max_sleep_ns = std::max<int64_t>(p_.max_sleep_ns, 1);
  p_.retries = std::max(p_.retries, 0);
}

int64_t DrainPacer::next_wake_ns(int64_t now_ns, int64_t newest_sample_ns) noexcept {
  const int64_t fallback = now_ns + std::min(p_.period_ns, p_.max_sleep_ns);
  if (newest_sample_ns >= 0) {
    expected_ns_ = newest_sample_ns + p_.period_ns;
    misses_ = 0;
  }
  // Unknown, or far from now (a sample from another clock, a loop that stopped): by the period.
  if (expected_ns_ < 0 || expected_ns_ > now_ns + 4 * p_.period_ns ||
      expected_ns_ < now_ns - 4 * p_.period_ns) {
    expected_ns_ = -1;
    return fallback;
  }
  int64_t wake = expected_ns_ + p_.margin_ns;
  if (wake <= now_ns) {
    // Overdue: the loop woke late this period. A few short waits, then by the period again
    // (a stalled loop must not turn this thread into a poller).
    if (newest_sample_ns < 0 && ++misses_ > p_.retries) {
      expected_ns_ = -1;
      return fallback;
    }
    wake = now_ns + std::max<int64_t>(p_.margin_ns, 1);
  }
  return std::min(wake, now_ns + p_.max_sleep_ns);
}

}  // namespace spray::daemon
