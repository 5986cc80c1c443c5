#pragma once
// Ground speed used for the set point (000, end of Results): first-order low-pass on the wheel
// speed, optionally replaced by the commanded (reference) speed while the tracking error stays in
// a band, so soil irregularities do not make the pressure set point oscillate.
// Sample-time aware: the discretisation is exact for a held input, so it may be updated on each
// 100 ms speed frame (dt = frame interval) or every 1 ms cycle with the last frame held.
#include <limits>

namespace spray::control {

struct SpeedFilterParams {
  double time_constant_s = 0.5;       // low-pass time constant; 0 = no filtering
  bool use_reference_in_band = false; // use the reference speed while |v_ref − v_filt| ≤ band
  double reference_band_mps = 0.15;   // tracking-error band for the reference substitution
  // Preview: speed_mps = filtered + lead_s·â, â the low-passed slope of the filtered speed.
  // On a ramp the low-pass lags by τ and the pressure loop by the valve's delay; a lead of
  // about their sum keeps the rate on target while the vehicle speeds up or slows down.
  double lead_s = 0.0;                // 0 = no preview (the estimate is the filtered speed)
  double accel_time_constant_s = 0.3; // low-pass on the slope â; 0 = unfiltered slope
};

struct SpeedEstimate {
  double speed_mps = 0.0;      // speed to compute the set point from
  double filtered_mps = 0.0;   // low-passed wheel speed
  bool using_reference = false;
  bool measurement_valid = true;  // false: the last input was not finite and was ignored
  double accel_mps2 = 0.0;        // low-passed slope of filtered_mps (used by the lead)
};

class SpeedFilter {
 public:
  // Throws std::invalid_argument naming the parameter (time constant < 0, band < 0).
  explicit SpeedFilter(const SpeedFilterParams& params);

  // measured_mps: wheel speed (negative taken as 0; non-finite ignored, estimate held).
  // reference_mps: commanded speed, NaN when none. dt_s: time since the previous update.
  SpeedEstimate update(double measured_mps, double dt_s,
                       double reference_mps = std::numeric_limits<double>::quiet_NaN()) noexcept;
  void reset(double speed_mps) noexcept;
  const SpeedEstimate& last() const noexcept { return last_; }

 private:
  SpeedFilterParams params_;
  bool initialised_ = false;
  SpeedEstimate last_{};
};

}  // namespace spray::control
