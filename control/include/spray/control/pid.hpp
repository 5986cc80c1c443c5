#pragma once
// PID in the parallel ISA form u = Kp·(e + 1/Ti ∫e dt + Td de/dt) (000 eq. 2), with
//  - explicit output limits and a named anti-windup strategy,
//  - the derivative on the filtered measurement (no set-point kick), filter time constant Td/N,
//  - optional set-point weighting b on the proportional term: P = Kp·(b·r − y),
//  - the integrator stored as its contribution to the output (not as Σe), so retune() changes
//    gains without a bump and without resetting it (001 Stage 4 relies on this),
//  - reset(u0): bumpless (re)start, the next output equals u0.
// Gains may be negative (Rig B: opening the valve lowers the pressure, Kp in %/bar < 0, 000 Table 3).
// step() is noexcept and allocation-free; bad run-time input returns the previous output.
#include <limits>

namespace spray::control {

enum class AntiWindup {
  None,                    // plain integrator (winds up under saturation)
  ConditionalIntegration,  // stop integrating while saturated and the error pushes further out
  BackCalculation          // integrator tracks the limited output with time constant Tt
};

// A PID tuning, as tables and tuning rules give it.
struct PidGains {
  double kp = 1.0;    // [output unit / bar]
  double ti_s = 1.0;  // +infinity = no integral action
  double td_s = 0.0;
};

struct PidParams {
  double kp = 1.0;                    // proportional gain [output unit / bar]; may be negative
  double ti_s = 1.0;                  // integral time; +infinity = no integral action
  double td_s = 0.0;                  // derivative time; 0 = no derivative action
  double derivative_filter_n = 10.0;  // N: derivative low-pass time constant Td/N
  double setpoint_weight = 1.0;       // b ∈ [0, 1] in P = Kp·(b·r − y); the integral uses e = r − y
  double u_min = -12.0;               // output limits [output unit]
  double u_max = 12.0;
  AntiWindup anti_windup = AntiWindup::BackCalculation;
  double tracking_time_s = 0.0;       // Tt; 0 = Åström–Hägglund default √(Ti·Td), or Ti when Td = 0
};

// Throws std::invalid_argument naming the parameter.
void validate(const PidParams& p);

// The terms of the last step, in output units.
struct PidTerms {
  double p = 0.0, i = 0.0, d = 0.0;
  double unsaturated = 0.0;  // p + i + d
  double u = 0.0;            // clamped to [u_min, u_max]
  bool saturated = false;
};

class Pid {
 public:
  static constexpr double kNoTrack = std::numeric_limits<double>::quiet_NaN();

  explicit Pid(const PidParams& params);  // throws std::invalid_argument (see validate)

  // One cycle. u_track: the command actually applied after the previous step (after downstream
  // limits), used by BackCalculation; NaN = assume our own limited output was applied.
  // Non-finite r, y, or dt ≤ 0: returns the previous output, state unchanged.
  double step(double setpoint, double measurement, double dt_s, double u_track = kNoTrack) noexcept;

  // Bumpless (re)start: the integrator is set on the next step so that its output equals u0
  // (clamped to the limits); derivative filter restarts from the next measurement.
  void reset(double u0) noexcept;

  // Change gains keeping the output continuous: the integrator absorbs the change of the P and D
  // terms at the last (r, y). Changing Ti alone leaves the integrator untouched.
  // Returns false (and changes nothing) for non-finite kp, ti ≤ 0 or td < 0.
  bool retune(double kp, double ti_s, double td_s) noexcept;
  // Returns false (and changes nothing) unless u_min < u_max, both finite.
  bool set_limits(double u_min, double u_max) noexcept;
  // While on, the integrator holds (no integration, no back-calculation): a feedforward that
  // owns a transient keeps the PI's correction (GainScheduledController).
  void hold_integral(bool on) noexcept { hold_integral_ = on; }

  double kp() const noexcept { return params_.kp; }
  double ti_s() const noexcept { return params_.ti_s; }
  double td_s() const noexcept { return params_.td_s; }
  double integral() const noexcept { return integral_; }
  double output() const noexcept { return terms_.u; }
  const PidTerms& terms() const noexcept { return terms_; }
  const PidParams& params() const noexcept { return params_; }

 private:
  bool integral_enabled() const noexcept;
  double tracking_time() const noexcept;
  double p_term(double r, double y) const noexcept;
  double clamp_u(double v) const noexcept;

  PidParams params_;
  double integral_ = 0.0;        // integral contribution to the output
  double dy_filtered_ = 0.0;     // filtered dy/dt [bar/s]
  double r_prev_ = 0.0, y_prev_ = 0.0;
  bool have_prev_ = false;       // a step has run since construction/reset
  bool pending_reset_ = false;   // next step sets the integrator for output = reset_u0_
  bool hold_integral_ = false;
  double reset_u0_ = 0.0;
  PidTerms terms_{};
};

}  // namespace spray::control
