#include "spray/control/delay_line.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::control {

DelayLine::DelayLine(double sample_period_s, double h_max_s)
    : dt_s_(sample_period_s), h_max_s_(h_max_s) {
  if (!(sample_period_s > 0.0) || !std::isfinite(sample_period_s))
    throw std::invalid_argument("delay_line.sample_period_s must be finite and > 0");
  if (!(h_max_s >= 0.0) || !std::isfinite(h_max_s))
    throw std::invalid_argument("delay_line.h_max_s must be finite and >= 0");
  const double n = std::ceil(h_max_s / sample_period_s);
  if (n > 1e7) throw std::invalid_argument("delay_line: h_max_s / sample_period_s exceeds 1e7 samples");
  // +2: the interpolation at h_max reads one sample past floor(h_max/dt).
  buf_.assign(static_cast<std::size_t>(n) + 2, 0.0);
}

void DelayLine::reset(double x0) noexcept {
  std::fill(buf_.begin(), buf_.end(), x0);
  newest_ = 0;
}

void DelayLine::push(double x) noexcept {
  newest_ = (newest_ + 1 == buf_.size()) ? 0 : newest_ + 1;
  buf_[newest_] = x;
}

double DelayLine::sample(std::size_t k_back) const noexcept {
  const std::size_t n = buf_.size();
  return buf_[(newest_ + n - k_back) % n];
}

double DelayLine::at(double h_s) const noexcept {
  if (!(h_s > 0.0)) return buf_[newest_];  // also NaN → newest
  const double k = std::min(h_s, h_max_s_) / dt_s_;
  const double k0 = std::floor(k);
  const double frac = k - k0;
  const auto i0 = static_cast<std::size_t>(k0);
  const double a = sample(i0);
  if (frac <= 0.0) return a;
  return a + frac * (sample(i0 + 1) - a);
}

DelayLine::Range DelayLine::range(double h_from, double h_to) const noexcept {
  h_from = std::clamp(std::isfinite(h_from) ? h_from : 0.0, 0.0, h_max_s_);
  h_to = std::clamp(std::isfinite(h_to) ? h_to : 0.0, 0.0, h_max_s_);
  if (h_to < h_from) std::swap(h_from, h_to);
  Range r{at(h_from), at(h_from)};
  const auto widen = [&](double v) {
    r.lo = std::min(r.lo, v);
    r.hi = std::max(r.hi, v);
  };
  widen(at(h_to));
  const auto k_end = static_cast<std::size_t>(std::floor(h_to / dt_s_));
  const auto k_begin = static_cast<std::size_t>(std::ceil(h_from / dt_s_));
  if (k_begin > k_end) return r;
  // The same samples in the same order as sample(k) for k = k_begin..k_end, stepping the ring
  // index back by one instead of a modulo per sample (this runs every cycle over 50-100 samples).
  const std::size_t n = buf_.size();
  std::size_t i = (newest_ + n - k_begin % n) % n;
  for (std::size_t k = k_begin; k <= k_end; ++k) {
    widen(buf_[i]);
    i = i == 0 ? n - 1 : i - 1;
  }
  return r;
}

}  // namespace spray::control
