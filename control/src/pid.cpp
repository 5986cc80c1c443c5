#include "spray/control/pid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::control {

void validate(const PidParams& p) {
  if (!std::isfinite(p.kp)) throw std::invalid_argument("pid.kp must be finite");
  if (std::isnan(p.ti_s) || p.ti_s <= 0.0) throw std::invalid_argument("pid.ti_s must be > 0 (inf = no integral)");
  if (!std::isfinite(p.td_s) || p.td_s < 0.0) throw std::invalid_argument("pid.td_s must be finite and >= 0");
  if (!std::isfinite(p.derivative_filter_n) || p.derivative_filter_n <= 0.0)
    throw std::invalid_argument("pid.derivative_filter_n must be finite and > 0");
  if (!std::isfinite(p.setpoint_weight) || p.setpoint_weight < 0.0 || p.setpoint_weight > 1.0)
    throw std::invalid_argument("pid.setpoint_weight must be in [0, 1]");
  if (!std::isfinite(p.u_min) || !std::isfinite(p.u_max) || !(p.u_min < p.u_max))
    throw std::invalid_argument("pid.u_min/u_max must be finite with u_min < u_max");
  if (!std::isfinite(p.tracking_time_s) || p.tracking_time_s < 0.0)
    throw std::invalid_argument("pid.tracking_time_s must be finite and >= 0 (0 = automatic)");
}

Pid::Pid(const PidParams& params) : params_(params) { validate(params_); }

bool Pid::integral_enabled() const noexcept { return std::isfinite(params_.ti_s); }

double Pid::tracking_time() const noexcept {
  if (params_.tracking_time_s > 0.0) return params_.tracking_time_s;
  return params_.td_s > 0.0 ? std::sqrt(params_.ti_s * params_.td_s) : params_.ti_s;
}

double Pid::p_term(double r, double y) const noexcept { return params_.kp * (params_.setpoint_weight * r - y); }

double Pid::clamp_u(double v) const noexcept { return std::clamp(v, params_.u_min, params_.u_max); }

double Pid::step(double r, double y, double dt, double u_track) noexcept {
  if (!std::isfinite(r) || !std::isfinite(y) || !std::isfinite(dt) || dt <= 0.0) return terms_.u;

  // Back-calculation for the previous output: pull the integrator toward what was applied.
  if (have_prev_ && !pending_reset_ && !hold_integral_ && integral_enabled() &&
      params_.anti_windup == AntiWindup::BackCalculation) {
    const double applied = std::isfinite(u_track) ? u_track : terms_.u;
    integral_ += std::min(dt / tracking_time(), 1.0) * (applied - terms_.unsaturated);
  }

  // Derivative of the measurement through Tf·ẋ + x = ẏ, Tf = Td/N (backward Euler: stable for any dt).
  if (have_prev_) {
    const double tf = params_.td_s / params_.derivative_filter_n;
    dy_filtered_ = (tf * dy_filtered_ + (y - y_prev_)) / (tf + dt);
  } else {
    dy_filtered_ = 0.0;
  }
  const double p = p_term(r, y);
  const double d = -params_.kp * params_.td_s * dy_filtered_;
  if (pending_reset_) {
    integral_ = reset_u0_ - p - d;  // bumpless: this step outputs u0
    pending_reset_ = false;
  }
  const double v = p + integral_ + d;
  const double u = clamp_u(v);
  terms_ = PidTerms{p, integral_, d, v, u, u != v};

  if (integral_enabled() && !hold_integral_) {
    const double increment = params_.kp * dt / params_.ti_s * (r - y);  // 000 eq. (2), integral term
    const bool pushes_out = (v > params_.u_max && increment > 0.0) || (v < params_.u_min && increment < 0.0);
    if (params_.anti_windup != AntiWindup::ConditionalIntegration || !pushes_out) integral_ += increment;
  }
  r_prev_ = r;
  y_prev_ = y;
  have_prev_ = true;
  return u;
}

void Pid::reset(double u0) noexcept {
  reset_u0_ = std::isfinite(u0) ? clamp_u(u0) : clamp_u(0.0);
  pending_reset_ = true;
  have_prev_ = false;
  terms_ = PidTerms{0.0, reset_u0_, 0.0, reset_u0_, reset_u0_, false};
}

bool Pid::retune(double kp, double ti_s, double td_s) noexcept {
  if (!std::isfinite(kp) || std::isnan(ti_s) || ti_s <= 0.0 || !std::isfinite(td_s) || td_s < 0.0) return false;
  if (have_prev_ && !pending_reset_) {
    const double before = p_term(r_prev_, y_prev_) - params_.kp * params_.td_s * dy_filtered_;
    params_.kp = kp;
    params_.td_s = td_s;
    const double after = p_term(r_prev_, y_prev_) - params_.kp * params_.td_s * dy_filtered_;
    integral_ += before - after;  // output continuous at the retune instant
  }
  params_.kp = kp;
  params_.ti_s = ti_s;
  params_.td_s = td_s;
  return true;
}

bool Pid::set_limits(double u_min, double u_max) noexcept {
  if (!std::isfinite(u_min) || !std::isfinite(u_max) || !(u_min < u_max)) return false;
  params_.u_min = u_min;
  params_.u_max = u_max;
  return true;
}

}  // namespace spray::control
