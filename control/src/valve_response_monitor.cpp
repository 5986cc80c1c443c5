#include "spray/control/valve_response_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace spray::control {
namespace {

const ValveResponseMonitorParams& validated(const ValveResponseMonitorParams& p, double dt_s) {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("valve_response_monitor.") + what);
  };
  require(std::isfinite(dt_s) && dt_s > 0.0, "dt_s must be > 0");
  require(std::isfinite(p.k_m_deg_per_vs) && p.k_m_deg_per_vs > 0.0, "k_m_deg_per_vs must be > 0");
  require(std::isfinite(p.c0_v) && p.c0_v >= 0.0, "c0_v must be >= 0");
  require(std::isfinite(p.c1_v) && p.c1_v >= p.c0_v, "c1_v must be >= c0_v");
  require(std::isfinite(p.model_margin_frac) && p.model_margin_frac >= 0.0 &&
              p.model_margin_frac < 1.0,
          "model_margin_frac must be in [0, 1)");
  require(std::isfinite(p.response_delay_s) && p.response_delay_s >= 0.0 &&
              p.response_delay_s <= 10.0,
          "response_delay_s must be in [0, 10]");
  require(std::isfinite(p.response_delay_min_s) && p.response_delay_min_s >= 0.0 &&
              p.response_delay_min_s <= p.response_delay_s,
          "response_delay_min_s must be in [0, response_delay_s]");
  require(std::isfinite(p.window_s) && p.window_s > 0.0 && p.window_s <= 60.0,
          "window_s must be in (0, 60]");
  require(p.window_s >= dt_s, "window_s must be at least one cycle");
  require(std::isfinite(p.min_travel_deg) && p.min_travel_deg > 0.0, "min_travel_deg must be > 0");
  require(std::isfinite(p.min_response_frac) && p.min_response_frac >= 0.0 &&
              p.min_response_frac < 1.0,
          "min_response_frac must be in [0, 1)");
  require(std::isfinite(p.min_bar) && p.min_bar >= 0.0, "min_bar must be >= 0");
  require(std::isfinite(p.max_bar) && p.max_bar > p.min_bar, "max_bar must be above min_bar");
  require(std::isfinite(p.hold_off_s) && p.hold_off_s >= 0.0 && p.hold_off_s <= 60.0,
          "hold_off_s must be in [0, 60]");
  return p;
}

std::size_t cycles(double s, double dt_s) noexcept {
  return static_cast<std::size_t>(std::llround(s / dt_s));
}

}  // namespace

ValveResponseMonitor::ValveResponseMonitor(const ValveResponseMonitorParams& params, double dt_s)
    : p_(validated(params, dt_s)),
      map_(params.map),
      balance_(params.sections),
      dt_s_(dt_s),
      window_n_(std::max<std::size_t>(cycles(params.window_s, dt_s), 1)),
      delay_n_(cycles(params.response_delay_s, dt_s)),
      spread_n_(std::min(cycles(params.response_delay_s - params.response_delay_min_s, dt_s), delay_n_)),
      hold_off_n_(cycles(params.hold_off_s, dt_s)),
      cum_deg_(window_n_ + delay_n_ + 1, 0.0),
      x_deg_(window_n_ + delay_n_ + 1, 0.0) {}

void ValveResponseMonitor::reset() noexcept {
  restart();
  have_nozzles_ = false;
  last_nozzles_ = -1.0;
  holding_ = 0;
  status_ = {};
}

void ValveResponseMonitor::restart() noexcept {
  count_ = 0;
  cum_ = 0.0;
}

std::size_t ValveResponseMonitor::index_back(std::size_t k_back) const noexcept {
  const std::size_t n = cum_deg_.size();
  return (newest_ + n - k_back) % n;
}

double ValveResponseMonitor::guaranteed_travel_deg(double volts, double dt_s) const noexcept {
  // 002 eq. 2 with the dead zone widened and K_m lowered by the margin.
  const double m = p_.model_margin_frac;
  const double c0 = p_.c0_v * (1.0 + m), c1 = p_.c1_v * (1.0 + m);
  if (!std::isfinite(volts) || std::fabs(volts) < c1) return 0.0;
  return p_.k_m_deg_per_vs * (1.0 - m) * (volts - std::copysign(c0, volts)) * dt_s;
}

const ValveResponseStatus& ValveResponseMonitor::step(double volts, double p_bar,
                                                       double open_nozzles) noexcept {
  status_ = {};
  const double g = guaranteed_travel_deg(volts, dt_s_);
  // What cannot be judged while the valve is driven is unknown; while it is not driven there is
  // nothing to judge (and nothing against clearing a fault).
  const ValveResponse unknown = g != 0.0 ? ValveResponse::NotJudged : ValveResponse::Ok;
  if (!have_nozzles_ || open_nozzles != last_nozzles_) {
    // A section change moves the pressure by itself; so does a section valve that ramps.
    if (have_nozzles_) holding_ = hold_off_n_;
    have_nozzles_ = true;
    last_nozzles_ = open_nozzles;
    restart();
  }
  if (holding_ > 0) {
    --holding_;
    restart();
    status_.response = unknown;
    return status_;
  }
  // The band in which the map gives the angle: above the zero-pressure angle, below the check
  // valve and short of the map's end angle (5 % below its pressure there).
  const double p_end = balance_.pressure_bar(map_.p_max_bar(), open_nozzles);
  const double p_hi = std::isfinite(p_end) ? std::min(p_.max_bar, 0.95 * p_end) : p_.max_bar;
  if (!std::isfinite(p_bar) || !(p_bar > p_.min_bar) || !(p_bar < p_hi)) {
    restart();
    status_.response = unknown;
    return status_;
  }
  const double x = map_.angle_deg(balance_.nominal_pressure_bar(p_bar, open_nozzles));
  if (!std::isfinite(x)) {
    restart();
    status_.response = unknown;
    return status_;
  }

  cum_ += g;
  newest_ = (newest_ + 1) % cum_deg_.size();
  cum_deg_[newest_] = cum_;
  x_deg_[newest_] = x;
  count_ = std::min(count_ + 1, cum_deg_.size());

  status_.response = ValveResponse::Ok;
  if (count_ <= delay_n_ + 1) return status_;  // nothing old enough to have reached the sensor
  // Commands of (t − d − W, t − d]: cumulative sums at both ends (the oldest kept sample when the
  // history since the restart is shorter).
  const std::size_t oldest_back = count_ - 1;
  const std::size_t start_back = std::min(delay_n_ + window_n_, oldest_back);
  const double commanded = cum_deg_[index_back(delay_n_)] - cum_deg_[index_back(start_back)];
  status_.commanded_deg = commanded;
  if (std::fabs(commanded) < p_.min_travel_deg) return status_;
  // Measured: x(e) − x(e − W) for e from t back to t − (d − d_min), the largest in the driven
  // direction (windows clipped at the restart).
  const double sign = std::copysign(1.0, commanded);
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j <= spread_n_ && j <= oldest_back; ++j) {
    const double m = x_deg_[index_back(j)] - x_deg_[index_back(std::min(j + window_n_, oldest_back))];
    best = std::max(best, sign * m);
  }
  status_.measured_deg = sign * best;
  if (best < p_.min_response_frac * std::fabs(commanded))
    status_.response = ValveResponse::NotResponding;
  return status_;
}

}  // namespace spray::control
