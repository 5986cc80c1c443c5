#include "spray/control/actuator_shaping.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::control {

MotorVoltageShaper::MotorVoltageShaper(const MotorVoltageShaperParams& p) : params_(p) {
  if (!std::isfinite(p.u_max_v) || p.u_max_v <= 0.0) throw std::invalid_argument("motor_shaper.u_max_v must be > 0");
  if (!std::isfinite(p.dead_zone_compensation_v) || p.dead_zone_compensation_v < 0.0 ||
      p.dead_zone_compensation_v >= p.u_max_v)
    throw std::invalid_argument("motor_shaper.dead_zone_compensation_v must be in [0, u_max_v)");
  if (!std::isfinite(p.compensation_epsilon_v) || p.compensation_epsilon_v < 0.0)
    throw std::invalid_argument("motor_shaper.compensation_epsilon_v must be finite and >= 0");
  if (!std::isfinite(p.slew_limit_v_per_s) || p.slew_limit_v_per_s < 0.0)
    throw std::invalid_argument("motor_shaper.slew_limit_v_per_s must be finite and >= 0 (0 = off)");
}

double MotorVoltageShaper::shape(double u, double dt) noexcept {
  if (!std::isfinite(u) || !std::isfinite(dt) || dt < 0.0) {
    last_v_ = 0.0;
    return last_v_;
  }
  if (std::fabs(u) > params_.compensation_epsilon_v) {
    u += std::copysign(params_.dead_zone_compensation_v, u);  // inverse of 002 eq. (2)
  } else {
    u = 0.0;
  }
  u = std::clamp(u, -params_.u_max_v, params_.u_max_v);
  if (params_.slew_limit_v_per_s > 0.0) {
    const double step = params_.slew_limit_v_per_s * dt;
    u = std::clamp(u, last_v_ - step, last_v_ + step);
  }
  last_v_ = u;
  return u;
}

void MotorVoltageShaper::reset(double u) noexcept {
  last_v_ = std::isfinite(u) ? std::clamp(u, -params_.u_max_v, params_.u_max_v) : 0.0;
}

TimeProportioningShaper::TimeProportioningShaper(const TimeProportioningParams& p) : params_(p) {
  if (!std::isfinite(p.drive_voltage_v) || p.drive_voltage_v <= 0.0)
    throw std::invalid_argument("time_proportioning.drive_voltage_v must be > 0");
  if (!std::isfinite(p.slew_rate_pct_per_s) || p.slew_rate_pct_per_s <= 0.0)
    throw std::invalid_argument("time_proportioning.slew_rate_pct_per_s must be > 0");
  if (!std::isfinite(p.min_pulse_s) || p.min_pulse_s <= 0.0)
    throw std::invalid_argument("time_proportioning.min_pulse_s must be > 0");
  if (!std::isfinite(p.resolution_pct) || p.resolution_pct <= 0.0 || p.resolution_pct >= 100.0)
    throw std::invalid_argument("time_proportioning.resolution_pct must be in (0, 100)");
  if (!std::isfinite(p.initial_aperture_pct) || p.initial_aperture_pct < 0.0 || p.initial_aperture_pct > 100.0)
    throw std::invalid_argument("time_proportioning.initial_aperture_pct must be in [0, 100]");
  aperture_pct_ = p.initial_aperture_pct;
}

void TimeProportioningShaper::reset(double aperture_pct) noexcept {
  aperture_pct_ = std::isfinite(aperture_pct) ? std::clamp(aperture_pct, 0.0, 100.0) : aperture_pct_;
  direction_ = 0;
  quantum_elapsed_s_ = 0.0;
}

TimeProportioningOutput TimeProportioningShaper::shape(double desired, double dt) noexcept {
  if (!std::isfinite(dt) || dt < 0.0) dt = 0.0;
  const double target = std::isfinite(desired) ? std::clamp(desired, 0.0, 100.0) : aperture_pct_;
  constexpr double kEps = 1e-9;
  // A quantum ends after min_pulse_s; only then may the drive stop or reverse, so that no pulse
  // is shorter than the minimum and every pulse is a whole number of quanta.
  if (direction_ != 0 && quantum_elapsed_s_ >= params_.min_pulse_s - kEps) {
    direction_ = 0;
    quantum_elapsed_s_ = 0.0;
  }
  if (direction_ == 0) {
    const double remaining = target - aperture_pct_;
    if (std::fabs(remaining) >= params_.resolution_pct - kEps) direction_ = remaining > 0.0 ? 1 : -1;
  }
  if (direction_ != 0) {
    aperture_pct_ = std::clamp(aperture_pct_ + direction_ * params_.slew_rate_pct_per_s * dt, 0.0, 100.0);
    quantum_elapsed_s_ += dt;
  }
  // Holding means the request is within one resolution of the estimate: it counts as met.
  const double applied = direction_ != 0 ? aperture_pct_ : target;
  return {direction_ * params_.drive_voltage_v, aperture_pct_, direction_, applied};
}

}  // namespace spray::control
