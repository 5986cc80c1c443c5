#pragma once
// Fixed-capacity history of (time, value) samples with time-interpolated look-up: the plants'
// transport delays (Rig A: x(t−h), 002 eq. 1; Rig B: dead time t_r, 000 Table 2).
// Hand-written: no packaged ring buffer offers look-up by interpolated time.
// Capacity is fixed at construction; push() and value_at() never allocate or throw.
#include <cstddef>
#include <vector>

namespace spray::sim {

class TimedHistory {
 public:
  // span_s: the longest look-back needed; min_dt_s: closest sample spacing kept (pushes closer
  // than that to the newest sample are dropped, so the span is always covered).
  // Throws std::invalid_argument on a non-positive span or spacing.
  TimedHistory(double span_s, double min_dt_s, double t0_s, double v0);

  // Forget the past: the signal has been v0 forever, up to t0_s.
  void reset(double t0_s, double v0) noexcept;
  // Append a sample; times must not go backwards (a backward sample is ignored).
  void push(double t_s, double v) noexcept;
  // Linear interpolation; before the oldest sample: the oldest value; after the newest: the newest.
  double value_at(double t_s) const noexcept;

  std::size_t capacity() const noexcept { return buf_.size(); }
  std::size_t size() const noexcept { return size_; }

 private:
  struct Sample {
    double t_s;
    double v;
  };
  const Sample& nth(std::size_t i) const noexcept;  // 0 = oldest

  std::vector<Sample> buf_;
  std::size_t head_ = 0;  // index of the oldest sample
  std::size_t size_ = 0;
  double min_dt_s_;
};

}  // namespace spray::sim
