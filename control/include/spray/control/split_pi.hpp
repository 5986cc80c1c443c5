#pragma once
// Two PIs, one for valve opening and one for closing (000 "Independent PI controllers for
// opening and closing"), chosen by the sign of the required correction. A switch is bumpless:
// the incoming controller starts from the present output, and authority passes from the old
// controller's output to the new one's along a ramp of ramp_time_s (000: "using a ramp profile").
// step() is noexcept and allocation-free.
#include "spray/control/pid.hpp"

namespace spray::control {

// Direction of the correction, in the sense of the output u: +1 = u increases (Rig B: the
// aperture opens), −1 = u decreases (closes). Matches ControlDiagnostics::direction.
inline constexpr int kOpening = +1;
inline constexpr int kClosing = -1;

struct SplitPiParams {
  // Both gains must be non-zero and of the same sign (the sign of the plant's gain).
  PidParams opening{.kp = -3.5, .ti_s = 1.2, .u_min = 0.0, .u_max = 100.0};  // 000 Table 3, 14–7 bar
  PidParams closing{.kp = -3.3, .ti_s = 1.0, .u_min = 0.0, .u_max = 100.0};
  double ramp_time_s = 0.5;          // bumpless-transfer ramp; 0 = switch at once (still bumpless)
  double switch_deadband_bar = 0.05; // |e| below this keeps the present controller (no chatter)
};

void validate(const SplitPiParams& p);  // throws std::invalid_argument naming the parameter

class SplitPi {
 public:
  explicit SplitPi(const SplitPiParams& params);

  // Non-finite input or dt ≤ 0: previous output. u_track as Pid::step.
  double step(double setpoint, double measurement, double dt_s, double u_track = Pid::kNoTrack) noexcept;
  // Bumpless restart of the active controller at u0; cancels any ramp.
  void reset(double u0) noexcept;
  void reset(double u0, int direction) noexcept;
  // Gain change of one direction's controller (bumpless, see Pid::retune).
  bool retune(int direction, double kp, double ti_s, double td_s) noexcept;
  // Hold both integrators (see Pid::hold_integral).
  void hold_integral(bool on) noexcept {
    opening_.hold_integral(on);
    closing_.hold_integral(on);
  }

  int direction() const noexcept { return direction_; }
  bool ramping() const noexcept { return ramping_; }
  double ramp_fraction() const noexcept { return ramping_ ? lambda_ : 1.0; }  // authority of the active one
  double output() const noexcept { return u_; }
  const Pid& active() const noexcept { return pid(direction_); }
  const Pid& pid(int direction) const noexcept { return direction >= 0 ? opening_ : closing_; }

 private:
  Pid& pid_mut(int direction) noexcept { return direction >= 0 ? opening_ : closing_; }

  SplitPiParams params_;
  Pid opening_;
  Pid closing_;
  double plant_sign_ = 1.0;  // sign of Kp: correction direction = sign(Kp·e)
  int direction_ = kOpening;
  bool ramping_ = false;
  double lambda_ = 1.0;
  double u_ = 0.0;
};

}  // namespace spray::control
