#include "spray/control/sliding_mode.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "spray/control/stability.hpp"

namespace spray::control {
namespace {

const SlidingModeParams& validated(const SlidingModeParams& p) {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("sliding_mode.") + what);
  };
  require(std::isfinite(p.a_per_s) && p.a_per_s >= 0.0, "a_per_s must be >= 0");
  require(std::isfinite(p.u_d_v) && p.u_d_v >= 0.0, "u_d_v must be >= 0");
  require(std::isfinite(p.u_max_v) && p.u_max_v > 0.0, "u_max_v must be > 0");
  require(std::isfinite(p.boundary_layer_deg) && p.boundary_layer_deg >= 0.0,
          "boundary_layer_deg must be >= 0");
  return p;
}

double switching(double s, double phi) noexcept {
  if (phi > 0.0) return std::clamp(s / phi, -1.0, 1.0);  // boundary layer: sat(s/φ)
  return (s > 0.0) ? 1.0 : (s < 0.0 ? -1.0 : 0.0);       // 002: sign(s)
}

}  // namespace

std::vector<std::string> SlidingModeDesignCheck::warnings() const {
  std::vector<std::string> w;
  std::ostringstream m;
  if (!overcomes_dead_zone) {
    m << "u_d/K_m = " << switching_amplitude_v
      << " V does not exceed c1: the switching term cannot overcome the dead zone (002 §4); "
         "expect a steady offset band";
    w.push_back(m.str());
    m.str("");
  }
  if (!theorem2_gain) w.emplace_back("u_d <= K_m*c0: 002 Theorem 2 (law 1) not satisfied");
  if (!m1_positive) {
    m << "m1 = u_d - K_m*c1 = " << m1 << " <= 0: 002 eq. 17/18 (law 2) not satisfied";
    w.push_back(m.str());
  }
  if (theorem1) w.push_back(*theorem1);
  return w;
}

SlidingModeDesignCheck check_sliding_mode_design(const SlidingModeParams& p) {
  const auto& o = p.observer;
  if (!(o.k_m_deg_per_vs > 0.0))
    throw std::invalid_argument("sliding_mode.observer.k_m_deg_per_vs must be > 0");
  SlidingModeDesignCheck c;
  c.switching_amplitude_v = p.u_d_v / o.k_m_deg_per_vs;
  c.overcomes_dead_zone = c.switching_amplitude_v > o.c1_v;
  c.theorem2_gain = p.u_d_v > o.k_m_deg_per_vs * o.c0_v;
  c.m1 = p.u_d_v - o.k_m_deg_per_vs * o.c1_v;  // 002 eq. 17
  c.m1_positive = c.m1 > 0.0;
  c.theorem1 = check_observer_gain(o.e_per_s, o.h_max_s);
  return c;
}

SlidingModeLaw::SlidingModeLaw(Variant variant, const SlidingModeParams& p)
    : variant_(variant), p_(validated(p)), map_(p.map), balance_(p.sections), observer_(p.observer) {}

void SlidingModeLaw::reset(double /*u0*/) { init_pending_ = true; }

ControlOutput SlidingModeLaw::step(const ControlInput& in) {
  ControlOutput out;
  const double p_meas = p_.observer_uses_raw_pressure ? in.p_raw_bar : in.p_bar;
  // x(t−h) through the map at the present nozzle count (rigs.md balance); NaN if the
  // measurement is.
  const double x_meas = map_.angle_deg(balance_.nominal_pressure_bar(p_meas, in.open_nozzles));
  if (init_pending_) {
    observer_.reset(std::isfinite(x_meas) ? x_meas : map_.x_zero_deg());
    init_pending_ = false;
  } else {
    observer_.update(in.u_applied_prev, x_meas, in.dt_s);
  }
  const double x_hat = observer_.x_hat_deg();
  const double x_d =  // 002 §4, at the present nozzle count
      map_.angle_deg(balance_.nominal_pressure_bar(std::max(in.p_set_bar, 0.0), in.open_nozzles));
  const double s = x_hat - x_d;                                     // 002 eq. 5

  double v = p_.u_d_v * switching(s, p_.boundary_layer_deg) + p_.a_per_s * s;  // 002 eq. 4
  if (variant_ == Variant::kLaw2) v += observer_.correction(x_meas);            // 002 eq. 19
  double u = -v / p_.observer.k_m_deg_per_vs;
  if (p_.dead_zone_compensation && u != 0.0) u += std::copysign(p_.observer.c0_v, u);
  u = std::clamp(u, -p_.u_max_v, p_.u_max_v);
  out.u = std::isfinite(u) ? u : 0.0;  // safe result for a non-finite set point: motor stopped

  out.diag.observer_x_deg = x_hat;
  out.diag.observer_xd_deg = x_d;
  out.diag.measured_x_deg = x_meas;
  out.diag.sliding_surface = s;
  out.diag.direction = observer_.direction();
  return out;
}

}  // namespace spray::control
