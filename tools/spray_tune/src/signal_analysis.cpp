#include "spray/tune/signal_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace spray::tune {

std::vector<double> zero_phase_filter(std::span<const double> x, const control::PressureFilterParams& params) {
  std::vector<double> y(x.begin(), x.end());
  if (y.empty()) return y;
  control::PressureFilterChain forward(params);
  forward.reset(y.front());
  for (double& v : y) v = forward.step(v);
  control::PressureFilterChain backward(params);
  backward.reset(y.back());
  for (auto it = y.rbegin(); it != y.rend(); ++it) *it = backward.step(*it);
  return y;
}

RestStats rest_stats(std::span<const double> t, std::span<const double> y, double t0, double t1) {
  if (t.size() != y.size()) throw std::invalid_argument("rest_stats: t and y differ in length");
  RestStats r;
  double sum = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] < t1 && std::isfinite(y[i])) {
      sum += y[i];
      ++r.n;
    }
  if (r.n < 10)
    throw std::invalid_argument("rest_stats: fewer than 10 samples at rest in [" + std::to_string(t0) + ", " +
                                std::to_string(t1) + ") s");
  r.mean = sum / static_cast<double>(r.n);
  double ss = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= t0 && t[i] < t1 && std::isfinite(y[i])) ss += (y[i] - r.mean) * (y[i] - r.mean);
  r.sigma = std::sqrt(ss / static_cast<double>(r.n));
  return r;
}

std::optional<LineFit> fit_line(std::span<const double> t, std::span<const double> y, std::size_t i0,
                                std::size_t i1) {
  i1 = std::min({i1, t.size(), y.size()});
  if (i1 <= i0 || i1 - i0 < 2) return std::nullopt;
  // Centred on the first sample: the times are large (seconds since start), the spans short.
  const double tc = t[i0];
  double st = 0, sy = 0, stt = 0, sty = 0;
  const double n = static_cast<double>(i1 - i0);
  for (std::size_t i = i0; i < i1; ++i) {
    const double ti = t[i] - tc;
    st += ti;
    sy += y[i];
    stt += ti * ti;
    sty += ti * y[i];
  }
  const double den = n * stt - st * st;
  if (!(std::fabs(den) > 0.0)) return std::nullopt;
  LineFit f;
  f.slope = (n * sty - st * sy) / den;
  const double b_centred = (sy - f.slope * st) / n;
  f.intercept = b_centred - f.slope * tc;
  f.n = i1 - i0;
  double ss = 0.0;
  for (std::size_t i = i0; i < i1; ++i) ss += (y[i] - f.at(t[i])) * (y[i] - f.at(t[i]));
  f.rms = std::sqrt(ss / n);
  return f;
}

std::optional<Onset> find_onset(std::span<const double> t, std::span<const double> y, double t_cmd_s,
                                int direction, const OnsetParams& p) {
  if (t.size() != y.size()) throw std::invalid_argument("find_onset: t and y differ in length");
  if (direction != 1 && direction != -1) throw std::invalid_argument("find_onset: direction must be +1 or -1");
  const RestStats rest = rest_stats(t, y, t_cmd_s - p.rest_s, t_cmd_s);
  Onset o;
  o.baseline = rest.mean;
  o.sigma = rest.sigma;
  o.threshold = std::max(p.min_threshold, p.sigma_factor * rest.sigma);
  const auto dep = [&](std::size_t i) { return direction * (y[i] - o.baseline); };
  std::size_t i_cmd = 0;
  while (i_cmd < t.size() && t[i_cmd] < t_cmd_s) ++i_cmd;
  std::size_t i_end = i_cmd;
  while (i_end < t.size() && t[i_end] < p.t_fit_end_s) ++i_end;

  // Detection, backwards from the largest departure: the last sample at or under the threshold
  // before it, plus one. A noise excursion earlier in a long record (a slow ramp's seconds in
  // the dead zone) is not the departure that led to the maximum.
  std::size_t i_max = i_cmd;
  auto detect = [&]() -> std::size_t {
    i_max = i_cmd;
    for (std::size_t i = i_cmd; i < i_end; ++i)
      if (dep(i) > dep(i_max)) i_max = i;
    if (i_max >= i_end || dep(i_max) <= o.threshold) return i_end;
    std::size_t i = i_max;
    while (i > i_cmd && dep(i - 1) > o.threshold) --i;
    return i;
  };
  std::size_t i_det = detect();
  if (i_det >= i_end) return std::nullopt;
  if (p.baseline_before_departure) {
    // The rest just before the departure (a ramp's dead-zone seconds), not before the command.
    const double t1 = t[i_det] - p.baseline_gap_s;
    if (t1 - p.rest_s > t_cmd_s) {
      const RestStats near = rest_stats(t, y, t1 - p.rest_s, t1);
      o.baseline = near.mean;
      o.sigma = near.sigma;
      o.threshold = std::max(p.min_threshold, p.sigma_factor * near.sigma);
      i_det = detect();
      if (i_det >= i_end) return std::nullopt;
    }
  }
  o.t_detect_s = t[i_det];
  const double largest = dep(i_max);
  const double lo = std::max(p.fit_lo_fraction > 0.0 ? p.fit_lo_fraction * largest : p.fit_lo, o.threshold);
  double hi = p.fit_hi_fraction > 0.0 ? p.fit_hi_fraction * largest : p.fit_hi;
  if (hi <= 0.0) hi = largest;
  if (hi <= lo) return std::nullopt;
  std::size_t i_lo = i_det;
  while (i_lo < i_end && dep(i_lo) < lo) ++i_lo;
  std::size_t i_hi = i_lo;
  while (i_hi < i_end && dep(i_hi) < hi) ++i_hi;
  if (i_hi < i_end) ++i_hi;  // include the sample that reached hi
  const auto fit = fit_line(t, y, i_lo, i_hi);
  if (!fit || fit->n < 5 || !(direction * fit->slope > 0.0)) return std::nullopt;
  o.slope_per_s = fit->slope;
  o.fit_points = fit->n;
  o.t_onset_s = (o.baseline - fit->intercept) / fit->slope;
  return o;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace spray::tune
