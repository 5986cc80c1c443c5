#include "spray/control/actuator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::control {

MotorVoltageActuator::MotorVoltageActuator(const MotorVoltageShaperParams& shaper,
                                           const ValveMotion& motion)
    : shaper_(shaper), motion_(motion), u_max_v_(shaper.u_max_v) {
  if (!std::isfinite(motion.k_m_deg_per_vs) || motion.k_m_deg_per_vs <= 0.0)
    throw std::invalid_argument("actuator.k_m_deg_per_vs must be > 0");
  if (!std::isfinite(motion.c0_v) || motion.c0_v < 0.0)
    throw std::invalid_argument("actuator.c0_v must be >= 0");
  if (!std::isfinite(motion.feedforward_voltage_v) || motion.feedforward_voltage_v <= motion.c0_v ||
      motion.feedforward_voltage_v > u_max_v_)
    throw std::invalid_argument("actuator.feedforward_voltage_v must be above c0_v and at most u_max_v");
}

double MotorVoltageActuator::feedforward_rate() const noexcept {
  return motion_.k_m_deg_per_vs * (motion_.feedforward_voltage_v - motion_.c0_v);
}

void MotorVoltageActuator::integrate(double volts, double dt_s) noexcept {
  // 002 eq. 1–2 with the identified K_m and c0: the estimate a feed-forward move is planned on.
  if (std::fabs(volts) > motion_.c0_v)
    x_ += motion_.k_m_deg_per_vs * (volts - std::copysign(motion_.c0_v, volts)) * dt_s;
}

ActuatorCommand MotorVoltageActuator::drive(const ActuatorDemand& d, double dt_s) noexcept {
  ActuatorCommand c{};
  switch (d.mode) {
    case ActuatorMode::Control:
      c.voltage_v = shaper_.shape(d.u, dt_s);
      c.enable = true;
      break;
    case ActuatorMode::Feedforward: {
      const double remaining = d.position_target - x_;
      if (std::isfinite(remaining) && dt_s > 0.0 && std::fabs(remaining) > 1e-9) {
        const double full_step = feedforward_rate() * dt_s;
        // The last cycle of a move drives just enough past the dead zone to land on the target.
        const double mag = std::fabs(remaining) >= full_step
                               ? motion_.feedforward_voltage_v
                               : motion_.c0_v + std::fabs(remaining) / (motion_.k_m_deg_per_vs * dt_s);
        c.voltage_v = std::copysign(std::min(mag, u_max_v_), remaining);
      }
      shaper_.reset(c.voltage_v);  // the slew limit continues from what was really sent
      c.enable = true;
      break;
    }
    case ActuatorMode::Relief:
      c.voltage_v = std::isfinite(d.relief_voltage_v)
                        ? std::clamp(d.relief_voltage_v, -u_max_v_, u_max_v_) : 0.0;
      shaper_.reset(c.voltage_v);
      c.enable = true;
      break;
    case ActuatorMode::Rest:
      c.enable = true;
      shaper_.reset(0.0);
      break;
    case ActuatorMode::Hold:
      shaper_.reset(0.0);
      break;
  }
  integrate(c.voltage_v, dt_s);
  applied_ = c.voltage_v;
  return c;
}

TimeProportioningActuator::TimeProportioningActuator(const TimeProportioningParams& params)
    : tp_(params), slew_pct_per_s_(params.slew_rate_pct_per_s),
      applied_(params.initial_aperture_pct) {}

ActuatorCommand TimeProportioningActuator::drive(const ActuatorDemand& d, double dt_s) noexcept {
  ActuatorCommand c{};
  switch (d.mode) {
    case ActuatorMode::Control:
    case ActuatorMode::Feedforward: {
      const auto out = tp_.shape(d.mode == ActuatorMode::Control ? d.u : d.position_target, dt_s);
      c.voltage_v = out.voltage_v;
      c.enable = true;
      applied_ = out.applied_pct;  // not the bare estimate: see TimeProportioningOutput
      break;
    }
    case ActuatorMode::Relief: {
      // The relief voltage's sign gives the direction: +V opens the valve all the way.
      const auto out = tp_.shape(d.relief_voltage_v > 0 ? 100.0 : 0.0, dt_s);
      c.voltage_v = out.voltage_v;
      c.enable = true;
      applied_ = out.aperture_estimate_pct;
      break;
    }
    case ActuatorMode::Rest:
    case ActuatorMode::Hold:
      applied_ = tp_.aperture_estimate_pct();
      tp_.reset(applied_);
      c.enable = d.mode == ActuatorMode::Rest;
      break;
  }
  return c;
}

}  // namespace spray::control
