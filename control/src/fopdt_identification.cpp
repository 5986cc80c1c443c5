#include "spray/control/fopdt_identification.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

namespace spray::control {
namespace {

double mean(std::span<const double> v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

// Forward–backward exact first-order low-pass (filtfilt); hand-written: no packaged C++ filtfilt.
std::vector<double> zero_phase_lowpass(std::span<const double> t, std::span<const double> y, double tau_s,
                                       double y_start, double y_end) {
  std::vector<double> f(y.begin(), y.end());
  if (tau_s <= 0.0) return f;
  double s = y_start;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double dt = i == 0 ? 0.0 : t[i] - t[i - 1];
    s += (1.0 - std::exp(-dt / tau_s)) * (f[i] - s);
    f[i] = s;
  }
  s = y_end;
  for (std::size_t i = f.size(); i-- > 0;) {
    const double dt = i + 1 == f.size() ? 0.0 : t[i + 1] - t[i];
    s += (1.0 - std::exp(-dt / tau_s)) * (f[i] - s);
    f[i] = s;
  }
  return f;
}

// First time at/after index `from` where the normalised response z reaches `level` (linear interpolation).
double crossing_time(std::span<const double> t, const std::vector<double>& z, std::size_t from, double level,
                     const char* what) {
  for (std::size_t j = std::max<std::size_t>(from, 1); j < z.size(); ++j) {
    if (z[j] >= level) {
      const double dz = z[j] - z[j - 1];
      const double frac = dz > 0.0 ? std::clamp((level - z[j - 1]) / dz, 0.0, 1.0) : 1.0;
      return t[j - 1] + frac * (t[j] - t[j - 1]);
    }
  }
  throw std::invalid_argument(std::string("fopdt: the response never reaches ") + what +
                              " of its final change (record too short or not settled)");
}

}  // namespace

FopdtIdentification identify_fopdt(std::span<const double> t, std::span<const double> u, std::span<const double> y,
                                   const FopdtIdentificationParams& params) {
  const std::size_t n = t.size();
  if (n < 10) throw std::invalid_argument("fopdt: need at least 10 samples");
  if (u.size() != n || y.size() != n) throw std::invalid_argument("fopdt: t, u and y must have the same length");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(u[i]) || !std::isfinite(y[i]))
      throw std::invalid_argument("fopdt: non-finite sample at index " + std::to_string(i));
    if (i > 0 && !(t[i] > t[i - 1]))
      throw std::invalid_argument("fopdt: t must be strictly increasing (index " + std::to_string(i) + ")");
  }
  if (!std::isfinite(params.prefilter_time_constant_s) || params.prefilter_time_constant_s < 0.0)
    throw std::invalid_argument("fopdt.prefilter_time_constant_s must be finite and >= 0");
  if (!std::isfinite(params.tangent_half_window_s) || params.tangent_half_window_s < 0.0)
    throw std::invalid_argument("fopdt.tangent_half_window_s must be finite and >= 0");
  if (!(params.final_window_fraction > 0.0 && params.final_window_fraction < 0.5))
    throw std::invalid_argument("fopdt.final_window_fraction must be in (0, 0.5)");

  FopdtIdentification r;
  const auto tail = static_cast<std::size_t>(std::max(1.0, std::floor(params.final_window_fraction * static_cast<double>(n))));
  r.u_initial = u[0];
  r.u_final = mean(u.last(tail));
  const double du = r.u_final - r.u_initial;
  if (std::fabs(du) < 1e-12) throw std::invalid_argument("fopdt: the input u has no step");
  std::size_t i_step = 0;
  while (i_step < n && std::fabs(u[i_step] - r.u_initial) < 0.5 * std::fabs(du)) ++i_step;
  if (i_step == 0 || i_step + tail >= n) throw std::invalid_argument("fopdt: the step must lie inside the record, before its tail");
  r.t_step_s = t[i_step];
  r.y_initial = mean(y.first(i_step));
  r.y_final = mean(y.last(tail));
  const double dy = r.y_final - r.y_initial;
  if (std::fabs(dy) < 1e-12) throw std::invalid_argument("fopdt: the output y does not respond to the step");
  r.model.k = dy / du;

  const std::vector<double> yf =
      zero_phase_lowpass(t, y, params.prefilter_time_constant_s, r.y_initial, r.y_final);
  std::vector<double> z(n);
  for (std::size_t i = 0; i < n; ++i) z[i] = (yf[i] - r.y_initial) / dy;  // normalised: 0 → 1

  r.t63_s = crossing_time(t, z, i_step, 0.632, "63 %");
  r.t28_s = crossing_time(t, z, i_step, 0.283, "28 %");
  if (params.method == FopdtMethod::TwoPoint28And63) {
    r.model.tau_s = 1.5 * (r.t63_s - r.t28_s);
    r.model.delay_s = std::max(0.0, r.t63_s - r.t_step_s - r.model.tau_s);
    return r;
  }
  // Steepest tangent, searched on the rising part (z < 63 %) only: later slopes are smaller in
  // a first-order response and only noise could make them look steeper. The slope is a secant
  // over ±h, not a one-sample difference: what is left of the pump ripple after the pre-filter
  // still has a derivative comparable to the response's own.
  const double h = std::max(params.tangent_half_window_s > 0.0
                                 ? params.tangent_half_window_s
                                 : std::min(2.0 * params.prefilter_time_constant_s, 0.05 * (r.t63_s - r.t_step_s)),
                             t[i_step] - t[i_step - 1]);  // at least one sample each side
  const std::size_t i63 = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), r.t63_s) - t.begin());
  double best_slope = 0.0, best_t = r.t_step_s, best_z = 0.0;
  std::size_t lo = i_step, hi = i_step;
  for (std::size_t i = i_step; i <= i63 && i < n; ++i) {
    while (lo < i && t[i] - t[lo] > h) ++lo;
    while (hi + 1 < n && t[hi + 1] - t[i] <= h) ++hi;
    if (hi <= lo) continue;
    const double slope = (z[hi] - z[lo]) / (t[hi] - t[lo]);
    if (slope > best_slope) {
      best_slope = slope;
      best_t = t[i];
      best_z = z[i];
    }
  }
  if (!(best_slope > 0.0)) throw std::invalid_argument("fopdt: no rising part found after the step");
  const double t_leave = best_t - best_z / best_slope;  // tangent meets the initial value
  r.model.delay_s = std::max(0.0, t_leave - r.t_step_s);
  r.model.tau_s = r.t63_s - r.t_step_s - r.model.delay_s;  // 000: from the start of the response to 63 %
  return r;
}

double fopdt_step_response(const FopdtModel& m, double t_since_step_s, double du, double y0) noexcept {
  const double ts = t_since_step_s - m.delay_s;
  return ts <= 0.0 ? y0 : y0 + m.k * du * (1.0 - std::exp(-ts / m.tau_s));
}

}  // namespace spray::control
