#pragma once
// Section-change compensation, shared by every law. With a constant-flow pump, closing sections
// at a fixed return-valve position sends the closed nozzles' flow through the rest (rigs.md
// "Section valves and the pressure jump"): +21 % at 3 bar for one section of four, the check
// valve at 5.9 bar. A reactive law sees the jump only after it happened and then waits out the
// valve's 0.1–0.2 s delay. The daemon commands the section valves itself, so it knows each change
// before the plant does. On a change it
//   1. plans with the valve's map at both nozzle counts (ValvePositionModel): the position x_to
//      that holds p_set with the new nozzles and, for instant section valves, the split x_mid at
//      which the deviation just before and just after the switch are equal (the rigs.md floor),
//      kept so that neither side exceeds the ceiling (near the top of the window the split leans
//      away from the over-pressure limits);
//   2. drives the valve toward x_to at once and holds the section command back by a bounded lead:
//      the identified delay of that direction plus the travel to x_mid. Section valves that take
//      section_switch_s to open or close are followed instead: the valve tracks the position
//      that holds p_set at the ramping nozzle count, one delay ahead;
//   3. ends once the move has reached the sensor, so the loop hands back to the law bumplessly.
// Pure: no clock (times are passed in), no allocation after construction.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>

#include "spray/control/static_map_feedforward.hpp"
#include "spray/control/valve_map.hpp"

namespace spray::control {

// Valve position (Rig A: angle °, Rig B: aperture %) ↔ boom pressure with n nozzles open.
class ValvePositionModel {
 public:
  virtual ~ValvePositionModel() = default;
  virtual double position_for(double p_bar, double open_nozzles) const noexcept = 0;
  virtual double pressure_at(double position, double open_nozzles) const noexcept = 0;
};

// Rig A: 002's map (eq. 1) at the nominal nozzle count, moved to n nozzles by the rigs.md balance.
class AngleMapModel final : public ValvePositionModel {
 public:
  AngleMapModel(const ValveMapParams& map, const SectionBalanceParams& balance);  // throws
  double position_for(double p_bar, double open_nozzles) const noexcept override;
  double pressure_at(double x_deg, double open_nozzles) const noexcept override;

 private:
  ValveMap map_;
  SectionBalance balance_;
};

// Rig B: the identified static aperture map (000 Table 2), with the same balance.
class ApertureMapModel final : public ValvePositionModel {
 public:
  ApertureMapModel(StaticMapFeedforwardParams map, const SectionBalanceParams& balance);  // throws
  double position_for(double p_bar, double open_nozzles) const noexcept override;
  double pressure_at(double aperture_pct, double open_nozzles) const noexcept override;

 private:
  StaticMapFeedforward map_;
  SectionBalance balance_;
};

struct SectionCompensationParams {
  bool enabled = true;
  double max_lead_s = 0.4;         // longest the section command may be held back for the valve
  double ceiling_bar = 6.4;        // no planned pressure above this (below the supervisor's soft limit)
  double section_switch_s = 0.0;   // the boom's section valves: command to fully open/closed
  double delay_raise_s = 0.1;      // identified delay, valve moving to raise the pressure
  double delay_lower_s = 0.2;      //   ... to lower it
  double handback_s = 0.03;        // after the move reached the sensor, before the law resumes
  // The return valve at its plausible worst (a rig that is not its model): its delay up to this
  // share longer or shorter than delay_raise_s / delay_lower_s, its full-voltage speed this share
  // faster or slower than K_m (u − c0). 0: plan on the identified valve alone.
  double delay_margin_frac = 0.0;
  double speed_margin_frac = 0.0;
  double filter_lag_s = 0.0;       // the measured pressure's filters: lag behind a ramp
  // Ramp-following: re-time the return valve's schedule to the section ramp the measured pressure
  // shows, where that is later (closing) or earlier (opening) than the plan's safe end.
  bool retime_from_pressure = false;
  // Instant plans: the return valve's delay learnt from each change (learn_delay_from_onset()).
  // filter_ramp_response: the filters' output behind a unit ramp (1 /s) from rest, one loop
  // sample (filter_dt_s) apart; the daemon steps its own filter chain to fill it.
  bool learn_delay = false;
  static constexpr int kRampResponseSlots = 256;
  std::array<double, kRampResponseSlots> filter_ramp_response{};
  double filter_dt_s = 0.001;
  double feedback_period_s = 0.02;  // SectionFeedback: a valve at its end shows within this
};

// What a plan decided; kept for telemetry and tests.
struct SectionChangePlan {
  double t_request_s = 0.0;
  double n_from = 0.0, n_to = 0.0;
  double p_set_bar = 0.0;
  double x_from = 0.0, x_mid = 0.0, x_to = 0.0;
  double lead_s = 0.0;          // section command after the request
  double retimed_s = 0.0;       // ramp-following: schedule moved by the pressure (+ later)
  double handback_at_s = 0.0;   // the law resumes
  // Pressure the model predicts at the switch on either side (instant section valves).
  double p_before_switch_bar = 0.0, p_after_switch_bar = 0.0;
};

// One section valve of a change, as a plan assumes it: nozzles it adds (+, opening) or removes
// (−, closing), linearly over switch_s from dead_s after its command.
struct SectionRamp {
  double nozzles = 0.0;
  double dead_s = 0.0;
  double switch_s = 0.0;
};
inline constexpr int kMaxSectionRamps = 64;

struct CompensationStep {
  bool active = false;            // the compensator owns the valve this cycle
  bool switch_sections = false;   // the new section mask is to be commanded (from now on)
  double position_target = 0.0;   // where the valve is to be driven (Feedforward)
};

class SectionChangeCompensator {
 public:
  // Throws std::invalid_argument naming the parameter.
  SectionChangeCompensator(const SectionCompensationParams& params,
                           std::unique_ptr<ValvePositionModel> model);

  // Plans a change requested at t_s from n_from to n_to open nozzles holding p_set (the law is
  // holding it now), with the valve's position estimate x_now (any origin: moves are relative),
  // moving at rate (position units/s), raise_sign = +1 if a growing position raises the
  // pressure. Returns false (no plan: the sections switch at once and the law handles it) when
  // disabled, on a non-finite input, when either side has no nozzle open, or when the map says
  // the valve need not move.
  // ramp_dead_s / ramp_switch_s (>= 0) plan this change for section valves that start to move
  // that long after the command and take that long (the learnt timing at its safe end: the
  // fastest plausible for closing sections, the slowest for opening ones); < 0: the params'.
  // Instant valves expected to switch ramp_dead_s after the command, but anywhere in
  // [ramp_dead_s − dead_minus_s, ramp_dead_s + dead_plus_s]: the split is aimed at the expected
  // switch, moved so that neither end of the window puts a side above the ceiling.
  bool begin(double t_s, double n_from, double n_to, double p_set_bar, double x_now,
             double rate, int raise_sign, double ramp_dead_s = -1.0,
             double ramp_switch_s = -1.0, double dead_minus_s = 0.0,
             double dead_plus_s = 0.0, double hold_s = 0.0) noexcept;
  // hold_s (begin): the valves may take this long after their command (the slowest plausible):
  // the law resumes only after that, or once sections_settled() says they reached their end,
  // whichever is first; meanwhile the valve holds the position for the new nozzles.
  void sections_settled(double t_s) noexcept;
  // The next begin() follows these valves each on its own ramp (the nozzle count is their sum)
  // instead of one linear ramp; its ramp_dead_s / ramp_switch_s are then their envelope. At most
  // kMaxSectionRamps; n = 0 clears.
  void set_section_ramps(const SectionRamp* ramps, int n) noexcept;
  // p_measured_bar: the filtered pressure now. With the worst-case margins, once the sensor has
  // seen the end of the drive, a pressure more than kCorrectAboveFrac off p_set is corrected by
  // one more move before the law resumes (NaN: no correction).
  CompensationStep step(double t_s, double p_measured_bar = kNaNBar) noexcept;
  static constexpr double kNaNBar = std::numeric_limits<double>::quiet_NaN();
  static constexpr double kCorrectAboveFrac = 0.05;
  // Once a change has measured the return valve's speed (moves of at least kLearnMinDeg), the
  // speed margin narrows to this; the delay margin stays.
  static constexpr double kLearntSpeedMargin = 0.05;
  static constexpr double kLearnMinDeg = 1.0;
  static constexpr double kGateMarginDeg = 0.03;
  static constexpr double kOnsetDeg = 0.2;
  static constexpr double kRetimeMarginS = 0.01;  // re-timing: this much short of what the pressure shows
  static constexpr double kRetimeOpenMinS = 0.5;  // opening ramps shorter than this are not re-timed
  // The return valve's full-voltage speed over the model's, as measured (1 until then).
  double learnt_speed_ratio() const noexcept { return k_learnt_; }
  int learnt_speed_moves() const noexcept { return k_moves_; }
  // Ramp-following, one-way changes: this cycle's view of the section ramp in the pressure, for
  // SectionTimingEstimator::pressure_onset() (valid = false: none this cycle). The share of the
  // change's nozzles the filtered pressure shows moved, since_command_s after the section command
  // (the filters' lag taken off), with the return valve at its earliest and latest plausible delay.
  struct OnsetSample {
    bool valid = false;
    double since_command_s = 0.0, frac_early = 0.0, frac_late = 0.0;
  };
  const OnsetSample& onset_sample() const noexcept { return onset_; }
  // The return valve's delay learnt from the pressure's onset (raise: the move raises the
  // pressure), NaN until a change has shown it; the instant plans aim with it.
  double learnt_delay_s(bool raise) const noexcept { return h_learnt_[raise ? 1 : 0]; }
  int learnt_delay_samples(bool raise) const noexcept { return h_samples_[raise ? 1 : 0]; }
  // The delay an instant plan in that direction aims with: learnt, else the other direction's
  // learnt ratio to its identified delay, else the identified one.
  double aim_delay_s(bool raise) const noexcept;
  static constexpr double kDelayOnsetDeg = 0.05;
  static constexpr double kDelayBaseS = 0.02;
  static constexpr double kDelayResolutionS = 0.01;
  // A learnt delay's span in the ramp-following plans: two samples agree within twice the resolution.
  static constexpr double kLearntDelaySpanS = 2.0 * kDelayResolutionS;
  void cancel() noexcept { active_ = false; }
  bool active() const noexcept { return active_; }
  const SectionChangePlan& plan() const noexcept { return plan_; }
  const SectionCompensationParams& params() const noexcept { return p_; }
  const ValvePositionModel& model() const noexcept { return *model_; }

 private:
  // Position that holds p_set with the nozzle count of the section ramp at τ after the command.
  double ramp_target(double tau_s) const noexcept;
  // Ramp-following: the valve's target at τ after the request.
  double follow_target(double tau_s) const noexcept;
  // The plan's section ramps: open nozzles that long after the section command.
  double nozzles_at(double since_command_s) const noexcept;
  // Highest pressure the ramp-following plan gives a valve k times as fast, h late.
  double worst_ramp_pressure_bar(double k, double h, double rate) const noexcept;
  // Ramp-following: the actuator estimate's move as the plan drives it, kept on a 2-ms grid, and
  // the shift of the plan's ramps that matches the nozzles the measured pressure shows.
  void track_estimate(double tau_s) noexcept;
  void retime(double tau_s, double p_measured_bar) noexcept;
  // The open nozzles that explain p at seen_s after the request, with the return valve where the
  // estimate was h_s before, moved at k × the rate (none: out of the estimate's history).
  std::optional<double> nozzles_shown(double seen_s, double p_measured_bar, double h_s, double k) const noexcept;
  // Share of the change's nozzles the pressure p shows moved at seen_s after the request, with the
  // return valve's effect h after the estimate's move (NaN: out of the estimate's history).
  double observed_share(double seen_s, double p_measured_bar, double h_s) const noexcept;
  // Instant plans: time from a move's start until the filtered pressure shows kDelayOnsetDeg of
  // it at the given speed, and the delay learnt from that onset (or bounded by its absence).
  double onset_detect_s(double speed) const noexcept;
  double filter_step_response(double since_s) const noexcept;  // of a unit step, from rest
  void learn_delay_from_onset(double t_s, double p_measured_bar) noexcept;

  SectionCompensationParams p_;
  std::unique_ptr<ValvePositionModel> model_;
  SectionChangePlan plan_{};
  double delay_s_ = 0.0;      // of the move's direction
  double follow_delay_s_ = 0.0;  // ramp-following: the valve leads the ramp by this
  double switch_s_ = 0.0;     // the section valves this plan assumes
  double dead_s_ = 0.0;
  double dead_minus_s_ = 0.0, dead_plus_s_ = 0.0;
  double valve_wait_s_ = 0.0;  // the return valve starts this long after the request
  double handback_nominal_s_ = 0.0;  // the plan's own end, before any hold for slower valves
  double rate_ = 0.0;
  double scale_ = 1.0;        // ramp-following: the drive's share of the model's move
  double quantum_ = 0.0;      // ramp-following: target steps (full-voltage moves), 0 = none
  int dir_ = 0;
  bool closing_ = false;
  bool held_ = false;
  bool safe_rounding_ = false;  // ramp steps rounded ahead (closing) or behind (opening)
  bool correcting_ = false, corrected_ = false;
  double correct_at_s_ = 0.0;
  double k_fast_ = 1.0, h_hi_ = 0.0;
  int raise_sign_ = 1;
  bool gated_ = false, switched_ = false, onset_seen_ = false;
  double follow_t0_s_ = 0.0;    // ramp-following: the valve's schedule starts here (after the request)
  double lead_worst_s_ = 0.0, d_ceil_ = 0.0, d_early_s_ = 0.0;
  double seen0_ = 0.0;          // model position the pressure showed at the request
  double k_slow_ = 1.0, h_lo_ = 0.0;
  double k_learnt_ = 1.0;       // across plans: a property of the rig
  int k_moves_ = 0;
  double last_target_ = 0.0;
  bool settled_ = false;
  std::array<SectionRamp, kMaxSectionRamps> ramps_{};
  int n_ramps_ = 0;
  double offset_ = 0.0;       // valve position − model position at the start
  bool active_ = false;
  // Re-timing (retime()): the schedule runs retime_s_ behind (closing) or ahead (opening, < 0).
  static constexpr double kEstGridS = 0.002;
  static constexpr int kEstSlots = 512;
  std::array<double, kEstSlots> est_hist_{};
  int est_slot_ = -1;
  double est_ = 0.0, est_tau_ = 0.0;
  double retime_s_ = 0.0, retime_cap_s_ = 0.0;
  bool retiming_ = false;
  // The pressure's onset of the ramp (onset_sample()).
  bool observing_ = false;
  OnsetSample onset_{};
  // Learnt return-valve delay (learn_delay_from_onset()), per direction: [0] lowers, [1] raises.
  std::array<double, 2> h_learnt_{std::numeric_limits<double>::quiet_NaN(),
                                  std::numeric_limits<double>::quiet_NaN()};
  std::array<int, 2> h_samples_{};
  std::array<double, 2> h_pending_{std::numeric_limits<double>::quiet_NaN(),
                                   std::numeric_limits<double>::quiet_NaN()};
  bool h_observing_ = false;
  int h_index_ = 0;
  double h_base_ = 0.0, h_release_t_ = 0.0, h_d_early_s_ = 0.0;
  double h_feedback_t_ = 0.0;   // the feedback showed the sections switched
  bool h_after_switch_ = false;  // looking for the onset with the new nozzles
  bool h_looked_ = false;
  double h_base_sum_ = 0.0, h_detect_s_ = -1.0;
  int h_base_n_ = 0;
  // Hand-back after a raising move: the actuator estimate, and since when it has not moved.
  double hb_x_ = 0.0, hb_t_ = 0.0, still_since_s_ = 0.0;
};

}  // namespace spray::control
