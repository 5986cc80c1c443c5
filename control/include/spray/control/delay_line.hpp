#pragma once
// Fixed-capacity history of a uniformly sampled signal: read x(t − h) for any 0 ≤ h ≤ h_max by
// linear interpolation. Storage is sized once at construction; push()/at() never allocate.
// Hand-written because the read is an interpolated look-back, not a queue (no library fits).
#include <cstddef>
#include <vector>

namespace spray::control {

class DelayLine {
 public:
  // Throws std::invalid_argument if sample_period_s ≤ 0, h_max_s < 0, or either is not finite.
  DelayLine(double sample_period_s, double h_max_s);

  // Forget the history: every past sample reads as x0.
  void reset(double x0) noexcept;
  // Append the newest sample (time t).
  void push(double x) noexcept;
  // x(t − h_s); h_s is clamped to [0, h_max_s]; at(0) is the newest sample.
  double at(double h_s) const noexcept;
  // Smallest and largest value over the look-back window [h_from, h_to] (clamped to
  // [0, h_max_s]), the window's ends interpolated as at() does.
  struct Range {
    double lo, hi;
  };
  Range range(double h_from_s, double h_to_s) const noexcept;

  double sample_period_s() const noexcept { return dt_s_; }
  double h_max_s() const noexcept { return h_max_s_; }
  std::size_t capacity() const noexcept { return buf_.size(); }

 private:
  double sample(std::size_t k_back) const noexcept;  // k_back samples before the newest

  double dt_s_;
  double h_max_s_;
  std::vector<double> buf_;  // sized at construction, never resized
  std::size_t newest_ = 0;
};

}  // namespace spray::control
