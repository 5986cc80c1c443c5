#include "spray/control/classic_controllers.hpp"

#include <algorithm>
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

SplitPiParams scheduled_split_params(const GainScheduledControllerParams& p, const GainSchedule& s, bool trim) {
  const auto& o = s.bands(kOpening).front().gains;
  const auto& c = s.bands(kClosing).front().gains;
  for (int dir : {kOpening, kClosing}) {
    for (const GainBand& b : s.bands(dir)) {
      if ((b.gains.kp > 0.0) != (o.kp > 0.0))
        throw std::invalid_argument("gain_scheduled.schedule: all kp must share one sign (the plant's)");
    }
  }
  // With a feedforward the PI outputs the trim u − u_ff, which may span ±(u_max − u_min).
  const double span = p.u_max - p.u_min;
  auto pid = [&](const PidGains& g) {
    return PidParams{.kp = g.kp, .ti_s = g.ti_s, .td_s = g.td_s, .derivative_filter_n = 10.0, .setpoint_weight = 1.0,
                     .u_min = trim ? -span : p.u_min, .u_max = trim ? span : p.u_max, .anti_windup = p.anti_windup,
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
    : kind_(p.output_kind), track_(p.track_applied_command), schedule_(p.schedule), ff_(p.feedforward),
      split_(scheduled_split_params(p, schedule_, ff_.enabled())), u_min_(p.u_min), u_max_(p.u_max),
      switch_deadband_bar_(p.switch_deadband_bar) {}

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
  if (ff_.enabled()) return step_feedforward(in);
  split_.step(in.p_set_bar, in.p_bar, in.dt_s, track_of(track_, in));
  return split_output(split_);
}

// u = u_ff(p_set) + trim, the trim from the split PI on e = p_set − p (Table 3 gains unchanged).
ControlOutput GainScheduledController::step_feedforward(const ControlInput& in) noexcept {
  const bool valid = std::isfinite(in.p_set_bar) && std::isfinite(in.p_bar) && std::isfinite(in.dt_s) && in.dt_s > 0.0;
  if (!valid && std::isfinite(u_)) {  // hold, as SplitPi does
    ControlOutput out = split_output(split_);
    out.u = u_;
    return out;
  }
  const double ff = ff_.aperture_pct(in.p_set_bar);
  if (pending_reset_) {  // bumpless (re)start: the trim takes whatever u_ff does not give
    split_.reset(reset_u0_ - ff);
    pending_reset_ = false;
    u_ = kNaN;
  }
  double track = Pid::kNoTrack;
  bool travelling = false;
  if (track_ && std::isfinite(u_) && std::isfinite(ff_u_) && std::isfinite(in.u_applied_prev)) {
    // The shaper reports the request itself as applied once the valve holds; anything else means
    // the valve is still slew-limited on its way. That shortfall is the feedforward's bulk move,
    // not the PI's: the integrator holds (no windup, no back-calculation dragging the command
    // back to the valve), so the valve runs at full rate to the map's aperture.
    travelling = std::fabs(in.u_applied_prev - u_) > 1e-6;
    track = in.u_applied_prev - ff_u_;  // the trim actually realised (after downstream limits)
  }
  // A set-point step that reverses the correction: SplitPi's bumpless switch would start the
  // incoming PI at the present output, i.e. fold its proportional kick into its integrator, which
  // would then hold against the feedforward for the whole travel. Instead the incoming PI takes
  // over the correction (the integral) and applies its proportional kick at once.
  const int wanted = split_.active().kp() * (in.p_set_bar - in.p_bar) > 0.0 ? kOpening : kClosing;
  if (std::isfinite(p_set_prev_) && std::fabs(in.p_set_bar - p_set_prev_) > switch_deadband_bar_ &&
      std::fabs(in.p_set_bar - in.p_bar) > switch_deadband_bar_ && (wanted != split_.direction() || split_.ramping())) {
    const Pid& a = split_.active();
    const double correction = split_.output() - a.terms().p - a.terms().d;
    split_.reset(correction + split_.pid(wanted).kp() * (in.p_set_bar - in.p_bar), wanted);
  }
  p_set_prev_ = in.p_set_bar;
  split_.hold_integral(travelling);
  split_.step(in.p_set_bar, in.p_bar, in.dt_s, track);
  ff_u_ = ff;
  u_ = std::clamp(ff + split_.output(), u_min_, u_max_);
  ControlOutput out = split_output(split_);
  out.u = u_;
  return out;
}

void GainScheduledController::reset(double u0) {
  if (!ff_.enabled()) {
    split_.reset(u0);
    return;
  }
  // u_ff needs the set point, which the next step brings.
  pending_reset_ = true;
  reset_u0_ = std::isfinite(u0) ? std::clamp(u0, u_min_, u_max_) : u_min_;
  ff_u_ = kNaN;
  u_ = kNaN;
  p_set_prev_ = kNaN;
}

}  // namespace spray::control
