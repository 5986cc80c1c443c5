#pragma once
// Inter-arrival statistics of received Telemetry (spray-telemetry --stats). Pure: times are given.
#include <cstdint>

namespace spray::daemon {

class ArrivalStats {
 public:
  void on_arrival(int64_t t_ns) noexcept;

  uint64_t count() const noexcept { return count_; }
  // (count - 1) / (last - first); 0 with fewer than two arrivals.
  double mean_rate_hz() const noexcept;
  // Largest time between consecutive arrivals, ms; 0 with fewer than two arrivals.
  double max_gap_ms() const noexcept { return static_cast<double>(max_gap_ns_) * 1e-6; }
  // When the largest gap ended, seconds after the first arrival (diagnostics).
  double max_gap_at_s() const noexcept {
    return static_cast<double>(max_gap_end_ns_ - first_ns_) * 1e-9;
  }

 private:
  uint64_t count_ = 0;
  int64_t first_ns_ = 0, last_ns_ = 0, max_gap_ns_ = 0, max_gap_end_ns_ = 0;
};

}  // namespace spray::daemon
