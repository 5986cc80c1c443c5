#include "spray/sim/timed_history.hpp"

#include <cmath>
#include <stdexcept>

namespace spray::sim {

TimedHistory::TimedHistory(double span_s, double min_dt_s, double t0_s, double v0)
    : min_dt_s_(min_dt_s) {
  if (!(span_s > 0.0) || !std::isfinite(span_s)) {
    throw std::invalid_argument("TimedHistory: span_s must be positive and finite");
  }
  if (!(min_dt_s > 0.0) || !std::isfinite(min_dt_s)) {
    throw std::invalid_argument("TimedHistory: min_dt_s must be positive and finite");
  }
  // +2: one sample older than the span, one for the newest.
  buf_.resize(static_cast<std::size_t>(std::ceil(span_s / min_dt_s)) + 2);
  reset(t0_s, v0);
}

void TimedHistory::reset(double t0_s, double v0) noexcept {
  head_ = 0;
  size_ = 1;
  buf_[0] = {t0_s, v0};
}

const TimedHistory::Sample& TimedHistory::nth(std::size_t i) const noexcept {
  return buf_[(head_ + i) % buf_.size()];
}

void TimedHistory::push(double t_s, double v) noexcept {
  const Sample& newest = nth(size_ - 1);
  if (!(t_s >= newest.t_s + min_dt_s_ * (1.0 - 1e-9))) {
    return;  // too close to (or before) the newest sample
  }
  if (size_ < buf_.size()) {
    buf_[(head_ + size_) % buf_.size()] = {t_s, v};
    ++size_;
  } else {
    buf_[head_] = {t_s, v};
    head_ = (head_ + 1) % buf_.size();
  }
}

double TimedHistory::value_at(double t_s) const noexcept {
  const Sample& oldest = nth(0);
  const Sample& newest = nth(size_ - 1);
  if (!(t_s > oldest.t_s)) return oldest.v;
  if (t_s >= newest.t_s) return newest.v;
  // Binary search for the first sample later than t_s (index in [1, size_-1]).
  std::size_t lo = 1, hi = size_ - 1;
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (nth(mid).t_s > t_s) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  const Sample& b = nth(lo);
  const Sample& a = nth(lo - 1);
  const double w = (t_s - a.t_s) / (b.t_s - a.t_s);
  return a.v + w * (b.v - a.v);
}

}  // namespace spray::sim
