#include "spray/control/split_pi.hpp"

#include <cmath>
#include <stdexcept>

namespace spray::control {

void validate(const SplitPiParams& p) {
  validate(p.opening);
  validate(p.closing);
  if (p.opening.kp == 0.0 || p.closing.kp == 0.0 || (p.opening.kp > 0.0) != (p.closing.kp > 0.0))
    throw std::invalid_argument("split_pi.opening.kp and split_pi.closing.kp must be non-zero and of the same sign");
  if (!std::isfinite(p.ramp_time_s) || p.ramp_time_s < 0.0)
    throw std::invalid_argument("split_pi.ramp_time_s must be finite and >= 0");
  if (!std::isfinite(p.switch_deadband_bar) || p.switch_deadband_bar < 0.0)
    throw std::invalid_argument("split_pi.switch_deadband_bar must be finite and >= 0");
}

SplitPi::SplitPi(const SplitPiParams& params)
    : params_((validate(params), params)), opening_(params.opening), closing_(params.closing),
      plant_sign_(params.opening.kp > 0.0 ? 1.0 : -1.0) {}

double SplitPi::step(double r, double y, double dt, double u_track) noexcept {
  if (!std::isfinite(r) || !std::isfinite(y) || !std::isfinite(dt) || dt <= 0.0) return u_;
  const double e = r - y;
  if (std::fabs(e) > params_.switch_deadband_bar) {
    const int wanted = plant_sign_ * e > 0.0 ? kOpening : kClosing;
    if (wanted != direction_) {
      if (ramping_) {
        lambda_ = 1.0 - lambda_;  // reverse the ramp in progress: the blend stays continuous
      } else {
        pid_mut(wanted).reset(u_);  // bumpless: incoming controller starts at the present output
        ramping_ = params_.ramp_time_s > 0.0;
        lambda_ = ramping_ ? 0.0 : 1.0;
      }
      direction_ = wanted;
    }
  }
  if (!ramping_) {
    u_ = pid_mut(direction_).step(r, y, dt, u_track);
    return u_;
  }
  // During the ramp both run and both track the blended command actually sent.
  const double track = std::isfinite(u_track) ? u_track : u_;
  const double u_new = pid_mut(direction_).step(r, y, dt, track);
  const double u_old = pid_mut(-direction_).step(r, y, dt, track);
  lambda_ += dt / params_.ramp_time_s;
  if (lambda_ >= 1.0) {
    lambda_ = 1.0;
    ramping_ = false;
  }
  u_ = u_old + lambda_ * (u_new - u_old);
  return u_;
}

void SplitPi::reset(double u0) noexcept { reset(u0, direction_); }

void SplitPi::reset(double u0, int direction) noexcept {
  direction_ = direction >= 0 ? kOpening : kClosing;
  ramping_ = false;
  lambda_ = 1.0;
  pid_mut(direction_).reset(u0);
  u_ = pid(direction_).output();
}

bool SplitPi::retune(int direction, double kp, double ti_s, double td_s) noexcept {
  if (kp == 0.0 || (kp > 0.0) != (plant_sign_ > 0.0)) return false;  // the sign decides the direction
  return pid_mut(direction).retune(kp, ti_s, td_s);
}

}  // namespace spray::control
