#pragma once
// The project's control figures, exactly as benchmarks.md "Control figures" defines them,
// computed on the simulator's true pressure. record() is called once per cycle; its storage is
// reserved at construction from the scenario duration, so it never allocates. report() is for
// after the run (it allocates). The actuator figures count every recorded cycle (the loop rate),
// as benchmarks.md defines them: reversals while spraying, per second of spraying (a reversal is
// a driven cycle, |u| above the threshold, whose sign differs from the last driven cycle's);
// total variation and valve travel over all cycles, divided by the duration.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "spray/sim/boom.hpp"

namespace spray::sim {

struct MetricsSample {
  double t_s = 0.0;               // time at the end of the cycle
  double p_set_bar = 0.0;         // set point in force (NaN = none: excluded from IAE/L2/steps)
  double p_true_bar = 0.0;        // plant's noise-free pressure
  bool spraying = false;          // master switch on
  double open_nozzles = 0.0;      // Σ open fraction × nozzles (section valves may be travelling)
  double nozzle_flow_lpm = 0.0;   // one fully open nozzle at the true pressure
  double speed_mps = 0.0;         // true ground speed
  double target_rate_l_per_ha = 0.0;  // NaN/≤ 0 = no rate target (dose figures not applicable)
  double nozzle_spacing_m = 0.5;
  // Actuator activity (benchmarks.md), at the loop rate. NaN = not known (not counted).
  double actuator_u_v = std::numeric_limits<double>::quiet_NaN();  // command applied at the valve
  double actuator_position = std::numeric_limits<double>::quiet_NaN();  // angle ° / aperture %
  SectionMask sections_commanded = 0;  // what the section valves were commanded (the daemon's frames)
};

// The operator's section request (the scenario event): the reference of the section figures.
struct SectionRequest {
  double t_s = 0.0;
  SectionMask open = 0;
};

enum class PositionUnit : std::uint8_t { Degrees, Percent };

struct MetricsOptions {
  double settle_band_frac = 0.02;    // ±2 % of the new set point
  double steady_window_s = 2.0;      // last 2 s before the next change
  double step_threshold_bar = 0.05;  // a set-point change larger than this starts a new step
  double on_rate_band_frac = 0.05;   // ±5 % of target rate
  // Actuator: |u| above this counts as driven (the motor's dead zone c0; a time-proportioning
  // valve's pulses are the only non-zero commands, so 0 there).
  double actuator_driven_threshold_v = 0.0;
  PositionUnit position_unit = PositionUnit::Degrees;
  // Section changes: the operator's requests, in time order (the first one is the initial state).
  std::vector<SectionRequest> section_requests;
  double section_before_s = 0.5;   // peak window starts this long before the request
  double section_after_s = 1.5;    // and ends this long after it
  double section_band_frac = 0.05; // recovery: back within ±5 % of p_set for good
};

struct StepFigures {
  double t_start_s = 0.0;  // first sample with the new set point
  double t_end_s = 0.0;    // first sample of the next step (or the last sample)
  double from_bar = 0.0;   // previous set point (first step: the true pressure at its start)
  double to_bar = 0.0;     // new set point
  std::optional<double> settling_time_s;  // empty: never settled within ±2 % for good
  double overshoot_pct = 0.0;             // of the step size; 0 when none
  double steady_state_error_pct = 0.0;    // mean |p − p_set|/p_set over the last 2 s
  // Actuator reversals per second over the same last 2 s (NaN when no actuator was recorded).
  double reversals_per_s_last_2s = std::numeric_limits<double>::quiet_NaN();
};

struct SectionChangeFigures {
  double t_s = 0.0;               // the operator's request
  SectionMask from_mask = 0, to_mask = 0;
  double speed_mps = 0.0;         // true speed at the request
  double peak_deviation_pct = 0.0;  // max |p − p_set|/p_set over [t − 0.5 s, t + 1.5 s]
  std::optional<double> recovery_s;  // empty: still outside ±5 % at the window's end
  // (first section command to the new mask − request) × speed: + late, − early. Empty: the
  // valves were not commanded to the new mask within the window.
  std::optional<double> switch_offset_m;
  std::optional<double> switch_delay_s;
};

struct ActuatorFigures {
  bool recorded = false;           // the samples carried the actuator command
  double duration_s = 0.0;         // recorded time
  double spraying_s = 0.0;         // of which spraying
  std::uint64_t reversals = 0;     // while spraying
  double reversals_per_s = 0.0;    // per second of spraying
  double total_variation_v_per_s = 0.0;        // Σ|u_k − u_(k−1)| / duration
  std::optional<double> valve_travel_per_s;    // Σ|x_k − x_(k−1)| / duration, ° or %
  PositionUnit position_unit = PositionUnit::Degrees;
};

struct MetricsReport {
  std::vector<StepFigures> steps;
  double iae_bar_s = 0.0;   // ∫|p_set − p| dt
  double l2_bar = 0.0;      // √(mean (p_set − p)²), time-weighted
  std::optional<double> dose_error_pct;        // (applied − target)/target; empty: no target volume
  std::optional<double> on_rate_distance_pct;  // empty: no distance sprayed
  double applied_volume_l = 0.0;
  double target_volume_l = 0.0;
  double sprayed_distance_m = 0.0;
  std::vector<SectionChangeFigures> sections;
  ActuatorFigures actuator;
  std::size_t samples = 0;
  bool truncated = false;  // more samples than reserved: step figures cover the first part only
};

enum class RecordStatus { Ok, Rejected, Truncated };

class MetricsRecorder {
 public:
  // Reserves ceil(duration/dt)+margin samples. t0_s: the time the run starts (the first
  // sample's interval is t − t0). Throws std::invalid_argument on non-positive duration or dt.
  MetricsRecorder(double duration_s, double dt_s, MetricsOptions options = {}, double t0_s = 0.0);

  // Rejected: non-finite t, t going backwards or non-finite true pressure (sample ignored).
  // Truncated: integrals updated, but the trace for step figures is full.
  RecordStatus record(const MetricsSample& s) noexcept;

  MetricsReport report() const;
  std::size_t samples() const noexcept { return trace_.size(); }
  std::size_t capacity() const noexcept { return trace_.capacity(); }

 private:
  struct TracePoint {
    double t_s, p_set_bar, p_true_bar, speed_mps;
    SectionMask sections_commanded;
    bool reversal;  // the actuator was driven the other way than the last time it was driven
  };
  void section_figures(MetricsReport& r) const;

  MetricsOptions opt_;
  std::vector<TracePoint> trace_;
  double t_prev_s_;
  bool truncated_ = false;
  double iae_ = 0.0, sq_err_ = 0.0, err_time_ = 0.0;
  double applied_l_ = 0.0, target_l_ = 0.0, sprayed_m_ = 0.0, on_rate_m_ = 0.0;
  // Actuator activity.
  bool actuator_seen_ = false, position_seen_ = false;
  int last_driven_dir_ = 0;
  double u_prev_ = std::numeric_limits<double>::quiet_NaN();
  double x_prev_ = std::numeric_limits<double>::quiet_NaN();
  double spraying_s_ = 0.0, duration_s_ = 0.0, total_variation_v_ = 0.0, travel_ = 0.0;
  std::uint64_t reversals_ = 0;
};

}  // namespace spray::sim
