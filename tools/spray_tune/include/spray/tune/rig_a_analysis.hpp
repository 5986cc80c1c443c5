#pragma once
// Rig A (002: integrating DC-motor valve, dead zone, direction-dependent delay): what the
// experiments' records say about the valve, and the sliding-mode / PI parameters that follow.
// Pure functions on records (unit-tested on synthetic ones); they throw std::invalid_argument
// when a record does not show what the experiment was meant to show.
//
// The valve angle is not measured on Rig A. Everything is read through the angle the law itself
// recovers from the pressure, x = map⁻¹(p) (002 eq. 1 inverted as in §4, with the map of the
// config's [controller.smc2]). Assumption: the map's shape is right (002 Table 1 / the valve's
// data). K_m is then identified in the map's own angle, so the observer's K_m·f_d(u) and its
// E·(x(t−h) − x̂) agree even if the map's scale were off: the law only ever sees that angle.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "spray/control/pid.hpp"
#include "spray/control/pressure_filters.hpp"
#include "spray/control/sliding_mode.hpp"
#include "spray/control/valve_map.hpp"
#include "spray/tune/record.hpp"

namespace spray::tune {

struct RigAAnalysisParams {
  control::PressureFilterParams filters{};  // the daemon's [filters], run zero-phase
  control::ValveMapParams map{};            // [controller.smc2] map_alpha/beta/gamma
  control::SectionBalanceParams sections{}; // [controller.smc2] pump_flow_lpm, nominal_nozzles
  int open_nozzles = -1;                    // during the experiments; -1: the nominal map
  double rest_s = 0.5;                      // baseline before each command
  double sigma_factor = 6.0;                // onset threshold: 6 σ of the filtered rest ...
  double min_threshold_deg = 0.01;          // ... at least 0.01° (≈ 0.007 bar at 3 bar)
};

// x(t − h) as the law recovers it from each (zero-phase filtered) pressure sample.
std::vector<double> recovered_angle_deg(const Record& rec, const RigAAnalysisParams& p);

// (a) Dead zone: a slow ramp from 0 V; the breakaway voltage is the command at the moment the
// valve began to move, i.e. at the pressure's onset minus the delay of that direction.
struct BreakawayResult {
  int direction = 0;
  double ramp_v_per_s = 0.0;
  double u_breakaway_v = 0.0;   // |u| when the valve started: c1 of 002 eq. 2
  double u_at_detect_v = 0.0;   // |u| when the threshold was crossed (for comparison)
  double t_onset_s = 0.0;       // pressure onset (record time)
  double delay_used_s = 0.0;    // subtracted from the onset
  double threshold_deg = 0.0;
};
BreakawayResult analyze_breakaway(const Segment& ramp, double delay_s, const RigAAnalysisParams& p);

// (b)/(c) A pulse of constant voltage from rest, back to rest: the delay (command to the onset
// of the angle's ramp) and the valve speed during it (002 eq. 1: ẋ = K_m f_d(u)). The record
// must end at rest, rest_s long.
struct PulseResult {
  int direction = 0;
  double u_v = 0.0;               // |u| of the pulse
  double duration_s = 0.0;
  double delay_s = 0.0;
  double velocity_deg_per_s = 0.0;      // |ẋ| = displacement between the rests / duration
  double velocity_fit_deg_per_s = 0.0;  // slope of the angle's ramp (for comparison)
  double dp_dt_bar_per_s = 0.0;         // |Δp| / duration: K_m·S(p)·f_d(u) on average
  double p_start_bar = 0.0;
  double p_end_bar = 0.0;
  double detect_lag_s = 0.0;        // how much later a bare threshold would have said it
};
PulseResult analyze_pulse(const Segment& pulse, const RigAAnalysisParams& p);

// 002 eq. 1–2 beyond the dead zone: |ẋ| = K_m·(|u| − c0). A line through the pulses'
// (|u|, |ẋ|) of one direction: K_m is its slope, c0 where it crosses zero.
struct ValveGainFit {
  int direction = 0;
  double k_m_deg_per_vs = 0.0;
  double c0_v = 0.0;
  std::size_t points = 0;
  double rms_deg_per_s = 0.0;
};
ValveGainFit fit_valve_gain(std::span<const PulseResult> pulses, int direction);

// Local slope of the map at p (dp/dx, bar/°): what K_m·f_d(u) becomes in pressure.
double map_slope_bar_per_deg(const control::ValveMap& map, double p_bar);

// The reaction curve (000 Fig. 4) of an integrating process: a small voltage step gives a
// pressure ramp, not a new steady state. Table 1 only needs k/τ, the steepest slope per unit of
// input (Ziegler–Nichols' original reaction rate R), and the apparent dead time L where the
// tangent leaves the initial value; ziegler_nichols_open_loop is called with k = R·1 s, τ = 1 s.
// identify_fopdt does not apply: it needs a settled final value.
// The input counted is the drive beyond the dead zone (|u| − c0): the gains assume the
// dead zone is compensated (actuator.dead_zone_compensation_v = c0).
struct IntegratingReactionCurve {
  int direction = 0;
  double u_v = 0.0;
  double c0_v = 0.0;
  double slope_bar_per_s = 0.0;   // steepest tangent
  double r_bar_per_vs = 0.0;      // per volt beyond the dead zone
  double apparent_delay_s = 0.0;  // L
  double p_start_bar = 0.0;
  control::PidGains pi{}, pid{};  // 000 Table 1, V/bar
};
IntegratingReactionCurve analyze_step_integrating(const Segment& step, double c0_v, const RigAAnalysisParams& p);

// What the experiments (or, where one did not run, the config) say about the valve.
struct Figure {
  double value = 0.0;
  std::string how;  // one line: how it was measured, or "from the config: ..."
};
struct RigAIdentification {
  Figure c0_v, c1_v, k_m_deg_per_vs, h_up_s, h_down_s;
};

struct Smc2DesignParams {
  double e_fraction = 0.5;    // E = fraction·π/(2 h_max): 0.5 = gain margin 2, 45° phase margin
                              // of the reduced dynamics ẋ = −E x(t−h) (002 Theorem 1)
  double h_max_margin = 0.1;  // h_max = (1 + margin)·max(ĥ_up, ĥ_down): the bound uses the true h
  double ud_margin_v = 0.5;   // u_d = K_m·(c1 + margin): u_d/K_m > c1 (002 §4), m1 > 0 (eq. 17-18)
};

struct Smc2Design {
  double k_m = 0.0, c0 = 0.0, c1 = 0.0;
  double h_up = 0.0, h_down = 0.0, h_max = 0.0;
  double e_bound = 0.0;  // π/(2 h_max), 002 Theorem 1
  double e = 0.0;
  double u_d = 0.0;
  double m1 = 0.0;       // u_d − K_m c1 (002 eq. 17)
  control::SlidingModeParams params{};  // `base` with the above applied
  control::SlidingModeDesignCheck check{};
  std::vector<std::string> notes;  // adjustments made (c0 > c1 measured, u_d clipped, ...)
};
// `base` is the config's smc2 (a, boundary layer, map, ... are kept). Throws when the
// identification is not physical (K_m ≤ 0, delays ≤ 0).
Smc2Design design_smc2(const RigAIdentification& id, const Smc2DesignParams& dp, const control::SlidingModeParams& base);

}  // namespace spray::tune
