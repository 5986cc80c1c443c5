#pragma once
// Fuzzy gain-scheduled PID of paper 001 §3.1 ("fuzzy-pid"), four stages:
//   1. E = G_E e, EC = G_EC Δe/T (eqs. 2–3), at the tuner period T;
//   2. dKc, dTi, dTd from the fuzzy surface (fuzzy_surface.hpp, rules of Table 2);
//   3. ΔKc = G_KC dKc, ΔTi = G_TI dTi, ΔTd = G_TD dTd (eqs. 10–12);
//   4. each applied Δ changes only when |ΔX(kT) − ΔX_applied| exceeds 0.1 G_X, and the
//      integrator is kept across updates (stored as an output contribution, so a Kc or Ti change
//      does not make the output jump).
// Timing: the tuner runs every tuner_period_s (001: 50 ms), the PID every cycle (pid_period_s = 0)
// or at its own period, holding its output in between; both count the loop's dt_s, never a clock.
// Scaling: 001's universes are in flow units. For pressure, G_E = 10 /bar puts the active part of
// E (the sets change within |E| ≤ 10) on ±1 bar of error and the universe (±41) on ±4.1 bar, so
// every step of the standard scenario (≤ 3 bar) stays inside it; G_EC = 10 s/bar puts EC's active
// part (±11) on ±1.1 bar/s and its universe (±150) on ±15 bar/s, above Rig A's fastest ≈ 9 bar/s.
// PID form: u = Kc (e + (1/Ti)∫e dt + Td dy_f/dt) with derivative on the (filtered, Td/N)
// measurement to avoid set-point kick, conditional integration as anti-windup.
#include <memory>
#include <string_view>

#include "spray/control/fuzzy_surface.hpp"
#include "spray/control/pressure_controller.hpp"

namespace spray::control {

struct FuzzyPidParams {
  OutputKind output_kind = OutputKind::MotorVoltage;
  double u_min = -12.0, u_max = 12.0;  // output limits in the output unit (V or %)
  // false: e = p_set − p (Rig A: more voltage, more pressure). true: e = p − p_set (Rig B: more
  // aperture of the return valve, less pressure).
  bool reverse_acting = false;
  // PID baseline of 001 §3.2 in the paper's units (Ti, Td given in minutes there): Kc is per bar
  // here, so Rig A/B configs rescale kc0 and g_kc together. On a minimal Rig A model (integrator,
  // dead zone, 0.1/0.2 s delay) these paper values limit-cycle (±1 bar); kc0 = 6, g_kc = 3.5
  // settled a 2 → 4 bar step.
  double kc0 = 24.0;
  double ti0_s = 0.044 * 60.0;
  double td0_s = 0.0067 * 60.0;
  double ti_min_s = 0.05;  // clamp of Ti = Ti0 + ΔTi (must stay positive)
  double td_min_s = 0.0;   // clamp of Td = Td0 + ΔTd
  double derivative_filter_n = 10.0;  // derivative low-pass time constant Td/N
  // Integration also stops while ControlInput::u_applied_prev differs from the last command by
  // more than this (output unit) in the direction the error pushes — a supervisor stop or a
  // downstream limiter. Larger than the actuator's resolution (Rig B: 1 %).
  double applied_mismatch_tolerance = 1.0;
  // Stage 1 (001 eqs. 2–3), see the scaling note above.
  double g_e_per_bar = 10.0;
  double g_ec_s_per_bar = 10.0;
  // Stage 3 (001 eqs. 10–12): G_KC = 14, G_TI = 3.5e−2 min, G_TD = 8e−3 min.
  double g_kc = 14.0;
  double g_ti_s = 3.5e-2 * 60.0;
  double g_td_s = 8e-3 * 60.0;
  // Stage 4 thresholds k0 = f·G_KC, i0 = f·G_TI, d0 = f·G_TD (001: f = 0.1).
  double update_threshold_fraction = 0.1;
  double tuner_period_s = 0.05;  // 001: T = 50 ms
  double pid_period_s = 0.0;     // 0 = every loop cycle
  FuzzySurfaceConfig surface{};
};

class FuzzyPid final : public PressureController {
 public:
  // Configuration time: validates (std::invalid_argument naming the parameter) and builds the
  // surface with fuzzylite (about a second at the default grid).
  explicit FuzzyPid(const FuzzyPidParams& p);
  // Same, sharing an already built surface (p.surface is then ignored).
  FuzzyPid(const FuzzyPidParams& p, std::shared_ptr<const FuzzySurface> surface);

  ControlOutput step(const ControlInput& in) override;
  // Integrator := u0 (the command now held), gains back to the baseline, no derivative or EC
  // kick on the first step.
  void reset(double u0) override;
  std::string_view name() const override { return "fuzzy-pid"; }
  OutputKind output_kind() const override { return p_.output_kind; }

  double kc() const noexcept { return kc0_plus(d_kc_applied_); }
  double ti_s() const noexcept;
  double td_s() const noexcept;
  double integrator() const noexcept { return integ_; }
  const FuzzySurface& surface() const noexcept { return *surface_; }

 private:
  double kc0_plus(double d) const noexcept { return p_.kc0 + d; }
  void run_tuner(double e, double dt_s) noexcept;
  double run_pid(double e, double pv, double dt_s, double u_applied_prev) noexcept;

  FuzzyPidParams p_;
  std::shared_ptr<const FuzzySurface> surface_;
  // Stage 4 state: the Δ values now applied.
  double d_kc_applied_ = 0.0, d_ti_applied_ = 0.0, d_td_applied_ = 0.0;
  double tuner_elapsed_s_ = 0.0, e_prev_tuner_ = 0.0;
  double pid_elapsed_s_ = 0.0, pv_prev_ = 0.0, d_term_ = 0.0, integ_ = 0.0, u_ = 0.0;
  bool first_ = true;
};

}  // namespace spray::control
