#include "spray/telemetry_tool/arrival_stats.hpp"

namespace spray::daemon {

void ArrivalStats::on_arrival(int64_t t_ns) noexcept {
  if (count_ == 0) {
    first_ns_ = max_gap_end_ns_ = t_ns;
  } else if (t_ns - last_ns_ > max_gap_ns_) {
    max_gap_ns_ = t_ns - last_ns_;
    max_gap_end_ns_ = t_ns;
  }
  last_ns_ = t_ns;
  ++count_;
}

double ArrivalStats::mean_rate_hz() const noexcept {
  if (count_ < 2 || last_ns_ <= first_ns_) return 0.0;
  return static_cast<double>(count_ - 1) * 1e9 / static_cast<double>(last_ns_ - first_ns_);
}

}  // namespace spray::daemon
