#pragma once
// Ground speed used for the set point (000, end of Results). Two modes:
// - LowPass: first-order low-pass on the wheel speed, optionally replaced by the commanded
//   (reference) speed while the tracking error stays in a band, so soil irregularities do not make
//   the pressure set point oscillate. Exact for a held input, so it may be updated on each 100 ms
//   speed frame (dt = frame interval) or every 1 ms cycle with the last frame held.
// - Kalman: constant-acceleration Kalman filter, state (v, a), white-jerk process noise. Predicted
//   every call, corrected only on a fresh frame. A ramp is tracked with zero steady-state lag (the
//   model contains it), and the soil noise is averaged over the filter's ~1 s memory.
// Both add a preview lead·â so that the pressure loop (valve delay + travel) is on the rate of the
// speed the vehicle will have by the time the pressure gets there.
#include <limits>

namespace spray::control {

enum class SpeedFilterMode { LowPass, Kalman };

struct SpeedFilterParams {
  double time_constant_s = 0.5;       // low-pass time constant; 0 = no filtering
  bool use_reference_in_band = false; // use the reference speed while |v_ref − v_filt| ≤ band
  double reference_band_mps = 0.15;   // tracking-error band for the reference substitution
  // Preview: speed_mps = filtered + lead_s·â. LowPass: â is the low-passed slope of the filtered
  // speed; Kalman: â is the filter's acceleration state.
  double lead_s = 0.0;                // 0 = no preview (the estimate is the filtered speed)
  double accel_time_constant_s = 0.3; // LowPass: low-pass on the slope â; 0 = unfiltered slope
  SpeedFilterMode mode = SpeedFilterMode::LowPass;
  // Kalman mode.
  double jerk_psd = 0.03;            // q, m²/s⁵: white-jerk spectral density (how fast a may change)
  double measurement_noise_mps = 0.05;  // σ of a frame: soil noise ±0.1 m/s uniform → 0.1/√3·…≈0.05
  double initial_accel_sigma_mps2 = 1.0;  // σ of a at the first frame
  // Lead while â < 0 (slowing down: the pressure falls, which on Rig A is the slow valve
  // direction); NaN = lead_s. Used in both modes.
  double lead_decel_s = std::numeric_limits<double>::quiet_NaN();
  // |â| below this is treated as noise and not previewed (soft dead zone: â − sign(â)·band), so
  // the lead acts on ramps (0.4–0.9 m/s²) and not on soil-noise slopes. Used in both modes.
  double accel_deadband_mps2 = 0.0;
  // Play (backlash) on the speed handed to the set point: it moves only once the estimate is
  // more than play_mps away, and then follows it at that distance. Wheel slip on soil is
  // measurement noise, not a speed change (the vehicle's true speed is steady): without the play
  // the set point follows the filter's residual ±1–3 % and the valve never rests. On a ramp the
  // play costs a lag of play/slope (≈ 30 ms at 0.9 m/s² for 0.03 m/s). 0 = off.
  double play_mps = 0.0;
  // Kalman mode, two models: while the vehicle holds its speed the set point uses a slow
  // random-walk filter of the speed (process noise steady_q, m²/s³), which averages the wheel
  // slip over seconds; a CUSUM on that filter's innovations (in units of measurement_noise_mps,
  // drift k, threshold h) detects a ramp, and from then on the constant-acceleration filter and
  // its preview are used, until |â| has stayed below accel_deadband_mps2 for steady_after_s.
  // Why: one filter cannot both average the slip and follow a ramp without lag (field pass:
  // tools/reports/field_pass_limits.py). steady_q = 0: one filter, as before.
  double steady_q = 0.0;
  double cusum_drift_sigma = 0.5;
  double cusum_threshold_sigma = 4.0;
  double steady_after_s = 0.5;
  // Two-model mode: the dead zone on â for the preview while a ramp is under way; NaN =
  // accel_deadband_mps2. The CUSUM has already told the ramp from the slip there, and the soft
  // dead zone shortens the lead to lead·(|â| − band)/|â|: half of it on a 0.4 m/s² ramp.
  double ramp_accel_deadband_mps2 = std::numeric_limits<double>::quiet_NaN();
  // Rate limit on the speed handed to the set point, m/s² (0 = none). Each 100 ms frame's
  // correction and each switch between the two models otherwise step it, by up to a few
  // hundredths of a m/s, within one 1 ms cycle: a step of the set point, which the pressure law
  // takes for an operator's step (sliding mode: x̂_d jumps by > 0.1°, its tracking term restarts
  // from 0) in the middle of a ramp. Far above the vehicle's 0.4–0.9 m/s²: the steps become
  // ramps of a few ms and the estimate is otherwise unchanged.
  double output_slew_mps2 = 0.0;
};

struct SpeedEstimate {
  double speed_mps = 0.0;      // speed to compute the set point from
  double filtered_mps = 0.0;   // low-passed (LowPass) or estimated (Kalman) wheel speed
  bool using_reference = false;
  bool measurement_valid = true;  // false: the last input was not finite and was ignored
  double accel_mps2 = 0.0;        // slope estimate (used by the lead)
  bool ramp = false;              // two-model mode: a ramp is under way (the CA filter is used)
};

class SpeedFilter {
 public:
  // Throws std::invalid_argument naming the parameter (negative or non-finite values).
  explicit SpeedFilter(const SpeedFilterParams& params);

  // measured_mps: wheel speed (negative taken as 0; non-finite ignored, estimate held).
  // reference_mps: commanded speed, NaN when none. dt_s: time since the previous update.
  // fresh: measured_mps is a new frame (Kalman corrects only then; LowPass ignores it).
  // preview_accel_mps2: finite = the preview leads by this acceleration instead of the filter's
  // own â (an upstream estimator's, e.g. the speed fusion's, which sees a ramp sooner).
  SpeedEstimate update(double measured_mps, double dt_s,
                       double reference_mps = std::numeric_limits<double>::quiet_NaN(),
                       bool fresh = true,
                       double preview_accel_mps2 = std::numeric_limits<double>::quiet_NaN()) noexcept;
  void reset(double speed_mps) noexcept;
  const SpeedEstimate& last() const noexcept { return last_; }

 private:
  void kalman_step(double v, double dt_s, bool fresh) noexcept;
  double preview(double filtered, double accel) const noexcept;
  double two_model(double v, double dt_s, bool fresh, double ramp_estimate) noexcept;

  SpeedFilterParams params_;
  bool initialised_ = false;
  SpeedEstimate last_{};
  double p00_ = 0.0, p01_ = 0.0, p11_ = 0.0;  // Kalman covariance of (v, a)
  double held_mps_ = 0.0;  // output of the play operator
  double v_steady_ = 0.0, p_steady_ = 0.0;  // random-walk filter of the two-model mode
  double cusum_pos_ = 0.0, cusum_neg_ = 0.0, calm_s_ = 0.0;
};

}  // namespace spray::control
