#pragma once
// The project's control figures, exactly as benchmarks.md "Control figures" defines them,
// computed on the simulator's true pressure. record() is called once per cycle; its storage is
// reserved at construction from the scenario duration, so it never allocates. report() is for
// after the run (it allocates).
#include <cstddef>
#include <optional>
#include <vector>

namespace spray::sim {

struct MetricsSample {
  double t_s = 0.0;               // time at the end of the cycle
  double p_set_bar = 0.0;         // set point in force (NaN = none: excluded from IAE/L2/steps)
  double p_true_bar = 0.0;        // plant's noise-free pressure
  bool spraying = false;          // master switch on
  int open_nozzles = 0;
  double nozzle_flow_lpm = 0.0;   // one nozzle at the true pressure
  double speed_mps = 0.0;         // true ground speed
  double target_rate_l_per_ha = 0.0;  // NaN/≤ 0 = no rate target (dose figures not applicable)
  double nozzle_spacing_m = 0.5;
};

struct MetricsOptions {
  double settle_band_frac = 0.02;    // ±2 % of the new set point
  double steady_window_s = 2.0;      // last 2 s before the next change
  double step_threshold_bar = 0.05;  // a set-point change larger than this starts a new step
  double on_rate_band_frac = 0.05;   // ±5 % of target rate
};

struct StepFigures {
  double t_start_s = 0.0;  // first sample with the new set point
  double t_end_s = 0.0;    // first sample of the next step (or the last sample)
  double from_bar = 0.0;   // previous set point (first step: the true pressure at its start)
  double to_bar = 0.0;     // new set point
  std::optional<double> settling_time_s;  // empty: never settled within ±2 % for good
  double overshoot_pct = 0.0;             // of the step size; 0 when none
  double steady_state_error_pct = 0.0;    // mean |p − p_set|/p_set over the last 2 s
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
    double t_s, p_set_bar, p_true_bar;
  };
  MetricsOptions opt_;
  std::vector<TracePoint> trace_;
  double t_prev_s_;
  bool truncated_ = false;
  double iae_ = 0.0, sq_err_ = 0.0, err_time_ = 0.0;
  double applied_l_ = 0.0, target_l_ = 0.0, sprayed_m_ = 0.0, on_rate_m_ = 0.0;
};

}  // namespace spray::sim
