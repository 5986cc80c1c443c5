#pragma once
// Is the valve moving when it is driven? Rig A's valve node takes commands and reports its own
// output, not the valve angle (config/rig-a.dbc ValveStatus), so a jammed ball valve, a broken
// coupling or a stalled motor shows only in the pressure: it does not follow the command.
//
// The commands say how far the valve must at least have travelled: ẋ = K_m·f_d(u), 002 eq. 1–2,
// with K_m taken lower and the dead zone c0, c1 wider by the model margin (the identified values
// are only known so well). The measured pressure through the map's inverse (002 §4, at the open
// nozzle count with the rigs.md balance, as SlidingModeLaw recovers x(t−h)) says how far it did.
// The pressure shows a command between d_min and d later (the plant's delay, shortest and
// longest with its uncertainty, plus the filters' lag). So the commands of a sliding window
// (t − d − W, t − d] have moved the measured angle by x(e) − x(e − W) for some e in
// [t − (d − d_min), t], whatever the delay within that span. The valve does not respond when
// their guaranteed travel exceeds min_travel_deg and even the largest of those measured travels
// in the driven direction is below min_response_frac of it. How long that must last is the
// supervisor's deadline (valve_not_responding).
//
// Where the map cannot tell the angle nothing is counted: below min_bar the valve may be anywhere
// past its zero-pressure angle (down to its mechanical stop, 60° on Rig A, where the pressure
// stays 0), above max_bar the check valve holds the pressure (7 bar on Rig A) and near the map's
// end angle it flattens. A valve at its stop with the pressure not changing is therefore never a
// stuck valve; the windows restart whenever the pressure leaves the band, is not good, or the open
// nozzle count changes (then also for hold_off_s: section valves that ramp move the pressure by
// themselves).
//
// Pure: no CAN, clock or threads; the history is sized at construction, step() does not allocate.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "spray/control/valve_map.hpp"

namespace spray::control {

struct ValveResponseMonitorParams {
  double k_m_deg_per_vs = 1.71;    // identified K_m, 002 Table 1
  double c0_v = 2.72;              // dead zone, 002 eq. 2
  double c1_v = 3.0;
  double model_margin_frac = 0.2;  // K_m × (1 − m), c0 and c1 × (1 + m)
  double response_delay_s = 0.3;   // d
  double response_delay_min_s = 0.075;  // d_min (≤ d)
  double window_s = 1.0;           // W
  double min_travel_deg = 2.0;
  double min_response_frac = 0.25;
  double min_bar = 0.3;
  double max_bar = 6.8;
  double hold_off_s = 0.3;
  ValveMapParams map{};
  SectionBalanceParams sections{};
};

enum class ValveResponse : uint8_t {
  Ok,             // it follows, or it was not driven far enough to tell
  NotResponding,  // driven, and the pressure does not follow
  NotJudged,      // driven, but the pressure is not good, outside the band, or holding off
};

struct ValveResponseStatus {
  ValveResponse response = ValveResponse::NotJudged;
  double commanded_deg = 0.0;  // guaranteed travel of the window's commands (signed)
  double measured_deg = 0.0;   // the largest measured x(e) − x(e − W) in that direction (signed)
};

class ValveResponseMonitor {
 public:
  // Throws std::invalid_argument naming the parameter (dt ≤ 0, K_m ≤ 0, c1 < c0, fractions
  // outside [0, 1), window or delay not > 0, min_bar ≥ max_bar, and bad map or balance).
  ValveResponseMonitor(const ValveResponseMonitorParams& params, double dt_s);

  // One cycle. volts: what the node drove the motor with over the last dt (0 when disabled);
  // p_bar: the measured pressure the laws see (NaN when it is not good); open_nozzles: as the
  // sections were commanded. Never throws, never allocates.
  const ValveResponseStatus& step(double volts, double p_bar, double open_nozzles) noexcept;
  void reset() noexcept;  // forget the history (e.g. at start-up)

  const ValveResponseStatus& status() const noexcept { return status_; }
  const ValveResponseMonitorParams& params() const noexcept { return p_; }
  // The least travel `volts` held for dt_s must have produced (signed, °).
  double guaranteed_travel_deg(double volts, double dt_s) const noexcept;

 private:
  void restart() noexcept;
  std::size_t index_back(std::size_t k_back) const noexcept;

  ValveResponseMonitorParams p_;
  ValveMap map_;
  SectionBalance balance_;
  double dt_s_;
  std::size_t window_n_, delay_n_, spread_n_, hold_off_n_;
  // Ring of the last window_n_ + delay_n_ + 1 samples: cumulative guaranteed travel, and the
  // measured angle, both since the last restart.
  std::vector<double> cum_deg_, x_deg_;
  std::size_t newest_ = 0, count_ = 0;
  double cum_ = 0.0;
  double last_nozzles_ = -1.0;
  bool have_nozzles_ = false;
  std::size_t holding_ = 0;
  ValveResponseStatus status_{};
};

}  // namespace spray::control
