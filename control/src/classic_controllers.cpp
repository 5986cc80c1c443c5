#include "spray/control/classic_controllers.hpp"

#include <cmath>
#include <stdexcept>

namespace spray::control {
namespace {

double track_of(bool track, const ControlInput& in) { return track ? in.u_applied_prev : Pid::kNoTrack; }

ControlOutput pid_output(const Pid& pid, double u, double e) {
  ControlOutput out;
  out.u = u;
  out.diag.kp = pid.kp();
  out.diag.ti_s = pid.ti_s();
  out.diag.td_s = pid.td_s();
  const double correction = pid.kp() * e;  // sign of the required change of u
  out.diag.direction = correction > 0.0 ? kOpening : correction < 0.0 ? kClosing : 0;
  return out;
}

ControlOutput split_output(const SplitPi& split) {
  ControlOutput out;
  out.u = split.output();
  const Pid& a = split.active();
  out.diag.kp = a.kp();
  out.diag.ti_s = a.ti_s();
  out.diag.td_s = a.td_s();
  out.diag.direction = split.direction();
  return out;
}

PidParams pi_params(const PiControllerParams& p) {
  return PidParams{.kp = p.kp, .ti_s = p.ti_s, .td_s = 0.0, .derivative_filter_n = 10.0,
                   .setpoint_weight = p.setpoint_weight, .u_min = p.u_min, .u_max = p.u_max,
                   .anti_windup = p.anti_windup, .tracking_time_s = p.tracking_time_s};
}

PidParams pid_params(const PidControllerParams& p) {
  return PidParams{.kp = p.kp, .ti_s = p.ti_s, .td_s = p.td_s, .derivative_filter_n = p.derivative_filter_n,
                   .setpoint_weight = p.setpoint_weight, .u_min = p.u_min, .u_max = p.u_max,
                   .anti_windup = p.anti_windup, .tracking_time_s = p.tracking_time_s};
}

SplitPiParams scheduled_split_params(const GainScheduledControllerParams& p, const GainSchedule& s) {
  const auto& o = s.bands(kOpening).front().gains;
  const auto& c = s.bands(kClosing).front().gains;
  for (int dir : {kOpening, kClosing}) {
    for (const GainBand& b : s.bands(dir)) {
      if ((b.gains.kp > 0.0) != (o.kp > 0.0))
        throw std::invalid_argument("gain_scheduled.schedule: all kp must share one sign (the plant's)");
    }
  }
  auto pid = [&](const PidGains& g) {
    return PidParams{.kp = g.kp, .ti_s = g.ti_s, .td_s = g.td_s, .derivative_filter_n = 10.0, .setpoint_weight = 1.0,
                     .u_min = p.u_min, .u_max = p.u_max, .anti_windup = p.anti_windup,
                     .tracking_time_s = p.tracking_time_s};
  };
  return SplitPiParams{pid(o), pid(c), p.ramp_time_s, p.switch_deadband_bar};
}

}  // namespace

PiController::PiController(const PiControllerParams& p)
    : kind_(p.output_kind), track_(p.track_applied_command), pid_(pi_params(p)) {
  if (!std::isfinite(p.ti_s)) throw std::invalid_argument("pi.ti_s must be finite (a PI needs integral action)");
}

ControlOutput PiController::step(const ControlInput& in) {
  const double u = pid_.step(in.p_set_bar, in.p_bar, in.dt_s, track_of(track_, in));
  return pid_output(pid_, u, in.p_set_bar - in.p_bar);
}

void PiController::reset(double u0) { pid_.reset(u0); }

PidController::PidController(const PidControllerParams& p)
    : kind_(p.output_kind), track_(p.track_applied_command), pid_(pid_params(p)) {}

ControlOutput PidController::step(const ControlInput& in) {
  const double u = pid_.step(in.p_set_bar, in.p_bar, in.dt_s, track_of(track_, in));
  return pid_output(pid_, u, in.p_set_bar - in.p_bar);
}

void PidController::reset(double u0) { pid_.reset(u0); }

SplitPiController::SplitPiController(const SplitPiControllerParams& p)
    : kind_(p.output_kind), track_(p.track_applied_command), split_(p.split) {}

ControlOutput SplitPiController::step(const ControlInput& in) {
  split_.step(in.p_set_bar, in.p_bar, in.dt_s, track_of(track_, in));
  return split_output(split_);
}

void SplitPiController::reset(double u0) { split_.reset(u0); }

GainScheduledController::GainScheduledController(const GainScheduledControllerParams& p)
    : kind_(p.output_kind), track_(p.track_applied_command), schedule_(p.schedule),
      split_(scheduled_split_params(p, schedule_)) {}

void GainScheduledController::schedule_gains(double p_set) noexcept {
  if (!std::isfinite(p_set)) return;
  for (int dir : {kOpening, kClosing}) {
    const PidGains g = schedule_.gains(p_set, dir);
    const Pid& pid = split_.pid(dir);
    if (g.kp != pid.kp() || g.ti_s != pid.ti_s() || g.td_s != pid.td_s()) {
      split_.retune(dir, g.kp, g.ti_s, g.td_s);  // bumpless: the integrator absorbs the change
    }
  }
}

ControlOutput GainScheduledController::step(const ControlInput& in) {
  schedule_gains(in.p_set_bar);
  split_.step(in.p_set_bar, in.p_bar, in.dt_s, track_of(track_, in));
  return split_output(split_);
}

void GainScheduledController::reset(double u0) { split_.reset(u0); }

}  // namespace spray::control
