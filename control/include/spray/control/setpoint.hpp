#pragma once
// Target rate + ground speed → boom pressure set point (000 eq. 1 with the orifice law), clamped
// to the nozzle's useful pressure window. Configured once, evaluated every cycle (no allocation).
#include <string>

#include "spray/control/nozzle_flow.hpp"

namespace spray::control {

enum class SetpointStatus {
  Ok,           // the rate is held: raw pressure inside the window
  BelowWindow,  // raw pressure < p_min: set point clamped up, more than the target is applied
  AboveWindow,  // raw pressure > p_max: set point clamped down, less than the target is applied
  NoSpeed,      // speed below min_speed_mps (or not finite): no rate defined, set point = p_min
  InvalidRate   // target rate negative or not finite: set point = p_min
};

struct SetpointParams {
  std::string nozzle_size = "03";  // ISO 10625 size code
  double spacing_m = 0.5;          // nozzle spacing along the boom
  double p_min_bar = 1.0;          // flat-fan useful window (rigs.md: about 1–6 bar)
  double p_max_bar = 6.0;
  double min_speed_mps = 0.1;      // below this the machine is considered stopped
};

struct SetpointResult {
  double nozzle_flow_lpm = 0.0;  // per-nozzle flow the target rate needs at this speed
  double p_raw_bar = 0.0;        // pressure that gives that flow (unclamped)
  double p_set_bar = 0.0;        // set point handed to the pressure law (clamped to the window)
  SetpointStatus status = SetpointStatus::NoSpeed;
  bool rate_held() const noexcept { return status == SetpointStatus::Ok; }
};

class SetpointCalculator {
 public:
  // Throws std::invalid_argument naming the parameter (unknown nozzle size, spacing ≤ 0,
  // p_min ≤ 0, p_max ≤ p_min, min_speed < 0).
  explicit SetpointCalculator(const SetpointParams& params);

  SetpointResult compute(double target_rate_lpha, double speed_mps) const noexcept;
  // Rate actually applied at pressure p and speed v (inverse of compute); 0 when v ≤ 0.
  double applied_rate_lpha(double p_bar, double speed_mps) const noexcept;
  // Ground speeds at which target_rate can be held inside the nozzle window: what the operator
  // is told when the set point is clamped. NaN both for a rate that is not positive.
  struct SpeedWindow {
    double min_mps, max_mps;
  };
  SpeedWindow speed_window_mps(double target_rate_lpha) const noexcept;

  const NozzleModel& nozzle() const noexcept { return nozzle_; }
  const SetpointParams& params() const noexcept { return params_; }

 private:
  SetpointParams params_;
  NozzleModel nozzle_;
};

}  // namespace spray::control
