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
  require(std::isfinite(p.correction_lowpass_hz) && p.correction_lowpass_hz >= 0.0,
          "correction_lowpass_hz must be >= 0");
  require(std::isfinite(p.setpoint_rate_lowpass_hz) && p.setpoint_rate_lowpass_hz >= 0.0,
          "setpoint_rate_lowpass_hz must be >= 0");
  require(std::isfinite(p.ramp_boundary_layer_deg) && p.ramp_boundary_layer_deg >= 0.0,
          "ramp_boundary_layer_deg must be >= 0");
  require(std::isfinite(p.rest_min_rate_deg_s) && p.rest_min_rate_deg_s >= 0.0,
          "rest_min_rate_deg_s must be >= 0");
  require(std::isfinite(p.rest_release_min_bar) && p.rest_release_min_bar >= 0.0,
          "rest_release_min_bar must be >= 0");
  require(std::isfinite(p.rest_enter_pct) && p.rest_enter_pct >= 0.0 && p.rest_enter_pct < 50.0,
          "rest_enter_pct must be in [0, 50)");
  require(std::isfinite(p.rest_release_pct) && p.rest_release_pct >= p.rest_enter_pct &&
              p.rest_release_pct < 50.0,
          "rest_release_pct must be in [rest_enter_pct, 50)");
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
    : variant_(variant), p_(validated(p)), map_(p.map), balance_(p.sections), observer_(p.observer),
      gain_(p.gain, p.observer.k_m_deg_per_vs) {}

void SlidingModeLaw::reset(double /*u0*/) {
  init_pending_ = true;
  gain_.restart();
  resting_ = false;
  cautious_move_ = false;
  drive_sign_ = 0;
  correction_init_ = false;
  x_d_init_ = false;
  x_d_rate_ = 0.0;
}

ControlOutput SlidingModeLaw::step(const ControlInput& in) {
  ControlOutput out;
  const double p_meas = p_.observer_uses_raw_pressure ? in.p_raw_bar : in.p_bar;
  // x(t−h) through the map at the present nozzle count (rigs.md balance); NaN if the
  // measurement is.
  const double x_meas = map_.angle_deg(balance_.nominal_pressure_bar(p_meas, in.open_nozzles));
  const double x_filt = map_.angle_deg(balance_.nominal_pressure_bar(in.p_bar, in.open_nozzles));
  const double x_d =  // 002 §4, at the present nozzle count
      map_.angle_deg(balance_.nominal_pressure_bar(std::max(in.p_set_bar, 0.0), in.open_nozzles));

  // A jump of x̂_d is not a ramp: the law's own terms handle it, and a rate estimate that decays
  // after it would push the valve past the new set point. A jump as long as a measurable move is
  // a set-point step, approached cautiously until the rig's gain is measured (on a speed ramp
  // x̂_d steps by up to ≈ 0.6° on each 100 ms speed frame: not a step).
  constexpr double kStepDeg = 0.1;
  const double jump = x_d_init_ && std::isfinite(x_d) ? std::fabs(x_d - x_d_prev_) : 0.0;
  const bool x_d_jumped = jump > kStepDeg;
  if (jump > p_.gain.min_travel_deg) cautious_move_ = true;
  // Rate of the set point's angle, low-passed (it steps on every speed frame).
  if (p_.setpoint_rate_lowpass_hz > 0.0 && std::isfinite(x_d) && in.dt_s > 0.0) {
    if (x_d_jumped) {
      x_d_rate_ = 0.0;
    } else if (x_d_init_) {
      const double k = 1.0 - std::exp(-2.0 * M_PI * p_.setpoint_rate_lowpass_hz * in.dt_s);
      x_d_rate_ += k * ((x_d - x_d_prev_) / in.dt_s - x_d_rate_);
    }
  }
  if (std::isfinite(x_d)) {
    x_d_prev_ = x_d;
    x_d_init_ = true;
  }
  if (init_pending_) {
    // From the filtered pressure: one raw sample carries the pump's ±0.4 bar ripple (±0.6° of
    // x̂), which the law would then spend half a second correcting. The law (re)starts with the
    // valve at rest, so the filter's lag costs nothing here.
    observer_.reset(std::isfinite(x_filt) ? x_filt
                                          : (std::isfinite(x_meas) ? x_meas : map_.x_zero_deg()));
    init_pending_ = false;
  } else {
    // Until the rig's gain is measured a step is approached cautiously; a ramp is not (the valve
    // follows it, and a cautious x̂ would run ahead of it all along).
    observer_.set_gain_scale(cautious_move_ ? gain_.observer_scale() : gain_.gain_scale());
    observer_.update(in.u_applied_prev, x_meas, in.dt_s);
    // The filtered pressure: a move's ends are read at rest, where its lag does not matter.
    gain_.update(dead_zone_v(in.u_applied_prev, p_.observer.c0_v, p_.observer.c1_v), x_filt,
                 in.open_nozzles, in.dt_s);
  }
  const double x_hat = observer_.x_hat_deg();
  const double s = x_hat - x_d;                                     // 002 eq. 5
  out.diag.observer_x_deg = x_hat;
  out.diag.observer_xd_deg = x_d;
  out.diag.measured_x_deg = x_meas;
  out.diag.sliding_surface = s;
  out.diag.direction = observer_.direction();

  const bool set_point_moving = std::fabs(x_d_rate_) > p_.rest_min_rate_deg_s;

  if (p_.rest_release_pct > 0.0 && std::isfinite(s) && in.p_set_bar > 0.0) {
    // The band in degrees at this set point and nozzle count: the map's angle for p_set less pct.
    const auto band_deg = [&](double pct, double min_bar = 0.0) {
      const double dp = std::max(in.p_set_bar * pct / 100.0, min_bar);
      return x_d - map_.angle_deg(balance_.nominal_pressure_bar(std::max(in.p_set_bar - dp, 0.0),
                                                                in.open_nozzles));
    };
    const int sign_s = s > 0.0 ? 1 : (s < 0.0 ? -1 : 0);
    if (resting_) {
      if (set_point_moving || std::fabs(s) > band_deg(p_.rest_release_pct, p_.rest_release_min_bar)) {
        resting_ = false;
        drive_sign_ = sign_s;
      }
    } else if (!set_point_moving &&
               ((drive_sign_ != 0 && sign_s != drive_sign_) || std::fabs(s) <= band_deg(p_.rest_enter_pct))) {
      resting_ = true;  // on the surface
    } else if (drive_sign_ == 0) {
      drive_sign_ = sign_s;
    }
    if (resting_) {
      cautious_move_ = false;
      out.u = 0.0;
      return out;
    }
  }

  const double phi = set_point_moving && p_.ramp_boundary_layer_deg > 0.0 ? p_.ramp_boundary_layer_deg
                                                                          : p_.boundary_layer_deg;
  double v = p_.u_d_v * switching(s, phi) + p_.a_per_s * s;  // 002 eq. 4
  if (variant_ == Variant::kLaw2) {
    double corr = observer_.correction(x_meas);  // 002 eq. 19
    if (p_.correction_lowpass_hz > 0.0 && std::isfinite(corr)) {
      const double k = 1.0 - std::exp(-2.0 * M_PI * p_.correction_lowpass_hz * in.dt_s);
      correction_filt_ = correction_init_ ? correction_filt_ + k * (corr - correction_filt_) : corr;
      correction_init_ = true;
      corr = correction_filt_;
    }
    v += corr;
  }
  v -= x_d_rate_;  // tracking: the plant is to move as x̂_d does (0 unless enabled)
  double u = -v / (p_.observer.k_m_deg_per_vs * gain_.gain_scale());
  if (p_.dead_zone_compensation && u != 0.0) u += std::copysign(p_.observer.c0_v, u);
  else if (set_point_moving && p_.ramp_dead_zone_feedforward)
    u += std::copysign(p_.observer.c0_v, x_d_rate_);  // f_d⁻¹ of the tracking term (002 eq. 2)
  // Not on a ramp: there the tracking term keeps the valve creeping on its own, in and out of
  // the dead zone's edge, and cutting it turns a creep into pulses.
  if (p_.zero_inside_dead_zone && !set_point_moving && std::fabs(u) < p_.observer.c1_v) u = 0.0;
  u = std::clamp(u, -p_.u_max_v, p_.u_max_v);
  out.u = std::isfinite(u) ? u : 0.0;  // safe result for a non-finite set point: motor stopped
  return out;
}

}  // namespace spray::control
