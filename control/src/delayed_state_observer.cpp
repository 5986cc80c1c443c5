#include "spray/control/delayed_state_observer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::control {

double dead_zone_v(double u_v, double c0_v, double c1_v) noexcept {
  if (std::fabs(u_v) < c1_v) return 0.0;  // 002 eq. 2
  return u_v - std::copysign(c0_v, u_v);
}

namespace {
void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("observer.") + what);
}
DelayedStateObserverParams validated(const DelayedStateObserverParams& p) {
  require(std::isfinite(p.k_m_deg_per_vs) && p.k_m_deg_per_vs > 0.0, "k_m_deg_per_vs must be > 0");
  require(std::isfinite(p.c0_v) && p.c0_v >= 0.0, "c0_v must be >= 0");
  require(std::isfinite(p.c1_v) && p.c1_v >= p.c0_v, "c1_v must be >= c0_v (002 eq. 2)");
  require(std::isfinite(p.e_per_s) && p.e_per_s >= 0.0, "e_per_s must be >= 0");
  require(std::isfinite(p.h_max_s) && p.h_max_s >= 0.0, "h_max_s must be >= 0");
  require(std::isfinite(p.dt_s) && p.dt_s > 0.0, "dt_s must be > 0");
  const auto in_range = [&](double h) { return std::isfinite(h) && h >= 0.0 && h <= p.h_max_s; };
  require(in_range(p.h_hat_s), "h_hat_s must lie in [0, h_max_s]");
  require(in_range(p.h_hat_open_s), "h_hat_open_s must lie in [0, h_max_s]");
  require(in_range(p.h_hat_close_s), "h_hat_close_s must lie in [0, h_max_s]");
  require(std::isfinite(p.ripple_margin_deg) && p.ripple_margin_deg >= 0.0,
          "ripple_margin_deg must be >= 0");
  require(std::isfinite(p.delay_uncertainty_frac) && p.delay_uncertainty_frac >= 0.0 &&
              p.delay_uncertainty_frac < 1.0,
          "delay_uncertainty_frac must lie in [0, 1)");
  return p;
}
}  // namespace

DelayedStateObserver::DelayedStateObserver(const DelayedStateObserverParams& p)
    : p_(validated(p)), history_(p.dt_s, p.h_max_s * (1.0 + p.delay_uncertainty_frac)) {
  history_.reset(0.0);
}

void DelayedStateObserver::reset(double x0_deg) noexcept {
  x_hat_deg_ = std::isfinite(x0_deg) ? x0_deg : 0.0;
  history_.reset(x_hat_deg_);
  direction_ = 0;
}

double DelayedStateObserver::h_hat_now_s() const noexcept {
  if (!p_.follow_direction) return p_.h_hat_s;
  if (direction_ > 0) return p_.h_hat_open_s;
  if (direction_ < 0) return p_.h_hat_close_s;
  return p_.h_hat_s;  // not moved yet since reset
}

double DelayedStateObserver::correction(double x_meas_deg) const noexcept {
  if (!std::isfinite(x_meas_deg)) return 0.0;
  if (p_.delay_uncertainty_frac <= 0.0) return p_.e_per_s * (x_meas_deg - delayed_estimate_deg());
  const double h = h_hat_now_s();
  const DelayLine::Range span =
      history_.range(h * (1.0 - p_.delay_uncertainty_frac), h * (1.0 + p_.delay_uncertainty_frac));
  const double m = std::min(p_.ripple_margin_deg, span.hi - span.lo);
  return p_.e_per_s * (x_meas_deg - std::clamp(x_meas_deg, span.lo - m, span.hi + m));
}

void DelayedStateObserver::update(double u_applied_v, double x_meas_deg, double dt_s) noexcept {
  if (!std::isfinite(u_applied_v)) u_applied_v = 0.0;
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) dt_s = p_.dt_s;
  const double f = dead_zone_v(u_applied_v, p_.c0_v, p_.c1_v);
  // The correction uses x̂(t−ĥ) with the ĥ of the direction the plant was moving in.
  const double corr = correction(x_meas_deg);
  x_hat_deg_ += dt_s * (p_.k_m_deg_per_vs * gain_scale_ * f + corr);  // 002 eq. 3, forward Euler
  // Direction follows actual motor rotation (f_d ≠ 0): inside the dead zone nothing turns, so the
  // plant's delay does not switch either.
  if (f > 0.0) direction_ = 1;
  else if (f < 0.0) direction_ = -1;
  history_.push(x_hat_deg_);
}

}  // namespace spray::control
