#pragma once
// Delayed-state observer of the Rig A valve angle (002 eq. 3):
//   x̂'(t) = K_m f_d(u) + E (x(t−h) − x̂(t−ĥ))
// x(t−h) comes from the measured pressure through the inverse valve map (the measurement *is*
// the delayed state); x̂(t−ĥ) from the estimate's own history. Forward Euler at the loop period
// (the ZOH transform of an integrator with held input, 002 §6). No allocation after construction.
#include "spray/control/delay_line.hpp"

namespace spray::control {

// 002 eq. 2: f_d(u) = u − c0·sign(u) if |u| ≥ c1, else 0.
double dead_zone_v(double u_v, double c0_v, double c1_v) noexcept;

struct DelayedStateObserverParams {
  double k_m_deg_per_vs = 1.71;  // K_m, 002 Table 1
  double c0_v = 2.72;            // 002 Table 1
  double c1_v = 3.0;             // rigs.md assumption (paper: c0 ≤ c1)
  double e_per_s = 7.0;          // observer gain E, 002 §6
  // Delay estimate ĥ. Fixed (h_hat_s) as in the paper, or following the motor direction:
  // positive u (x rising, pressure rising: called "opening" in rigs.md) uses h_hat_open_s,
  // negative u uses h_hat_close_s — as the plant's delay does (rigs.md).
  double h_hat_s = 0.15;
  bool follow_direction = false;
  double h_hat_open_s = 0.1;
  double h_hat_close_s = 0.2;
  double h_max_s = 0.2;     // sizes the history buffer; every ĥ must be ≤ h_max_s
  // The real delay is known only within ±this fraction of ĥ (a rig is not its model). While the
  // valve moves, x(t−h) is then anywhere in x̂ over [t − ĥ(1+δ), t − ĥ(1−δ)]; the correction
  // acts only on the part of the mismatch outside that span. At rest the span is a point and the
  // correction is 002's. Without it, a plant delay 25 % longer than ĥ reads as "x̂ ran ahead"
  // right after every move and the E-term pushes the valve past the set point. 0 = 002 eq. 3.
  double delay_uncertainty_frac = 0.0;
  // While the valve moves, the span is widened by up to this many degrees on either side (never
  // more than its own width, so that at rest the correction is 002's): at the span's end, the
  // pump ripple on the raw pressure (±1° at ×1.5 pulsation) would otherwise be corrected on one
  // side only, and push x̂ back toward where the move started. 0 = off.
  double ripple_margin_deg = 0.0;
  double dt_s = 1e-3;       // nominal loop period: sample period of the history
};

class DelayedStateObserver {
 public:
  // Throws std::invalid_argument naming the offending parameter.
  explicit DelayedStateObserver(const DelayedStateObserverParams& p);

  // Start from x̂ = x0 with a flat history (bumpless start from the measured angle).
  void reset(double x0_deg) noexcept;

  // One period: u_applied_v is the command applied during the period just ended, x_meas_deg the
  // angle recovered from the pressure just measured (= x(t−h)). A non-finite x_meas_deg skips the
  // correction (open-loop prediction); a non-finite u is taken as 0 (motor stopped).
  void update(double u_applied_v, double x_meas_deg, double dt_s) noexcept;

  // The observer integrates K_m·scale (ValveGainEstimator: the rig's gain measured online).
  void set_gain_scale(double scale) noexcept { gain_scale_ = scale > 0.0 ? scale : 1.0; }
  double gain_scale() const noexcept { return gain_scale_; }

  double x_hat_deg() const noexcept { return x_hat_deg_; }
  // x̂(t − ĥ) with the ĥ now in force.
  double delayed_estimate_deg() const noexcept { return history_.at(h_hat_now_s()); }
  // E·(x(t−h) − x̂(t−ĥ)): the observer's correction term, also used by law 2 (002 eq. 19).
  double correction(double x_meas_deg) const noexcept;
  double h_hat_now_s() const noexcept;
  int direction() const noexcept { return direction_; }  // +1 opening, −1 closing, 0 not yet moved
  const DelayedStateObserverParams& params() const noexcept { return p_; }

 private:
  DelayedStateObserverParams p_;
  DelayLine history_;
  double x_hat_deg_ = 0.0;
  double gain_scale_ = 1.0;
  int direction_ = 0;
};

}  // namespace spray::control
