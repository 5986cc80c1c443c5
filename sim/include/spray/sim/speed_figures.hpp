#pragma once
// benchmarks.md "Speed figures", from the true ground speed: the wheel's slip, the error of the
// speed the set point used (mean and p95 over the spraying distance), and per marked window
// (a ground-source dropout, a wheel spin) the dose error and the largest speed error there and
// whether the fusion's warnings showed. record() does not allocate (storage reserved up front).
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace spray::sim {

struct SpeedWindow {
  std::string kind;  // "radar_dropout", "gnss_dropout", "wheel_spin"
  double t_s = 0.0, duration_s = 0.0;
};

struct SpeedSample {
  double t_s = 0.0, dt_s = 0.0;
  bool spraying = false;
  double true_mps = 0.0, wheel_mps = 0.0, setpoint_mps = 0.0;
  double wheel_factor = 1.0;     // the wheel's true factor (1 + slip) · calibration, no soil noise
  double nozzle_flow_lpm = 0.0;  // per nozzle
  double open_nozzles = 0.0, nozzle_spacing_m = 0.5;
  double target_rate_lpha = 0.0;
  bool dropout_warning = false, disagreement = false;
  double fused_mps = std::numeric_limits<double>::quiet_NaN();  // the fusion's estimate, before the set point's filter; NaN: not fused
  double fused_wheel_factor = std::numeric_limits<double>::quiet_NaN();  // the fusion's f̂; NaN: not fused
  // speed fusion, slip predicted over a silence: the slip model's mean factor here and its
  // correlation length (NaN / 0: no slip model)
  double wheel_factor_mean = std::numeric_limits<double>::quiet_NaN();
  double slip_correlation_m = 0.0;
};

struct SpeedWindowReport {
  SpeedWindow window;
  double dose_error_pct = 0.0;        // over the window's sprayed area
  double max_speed_error_pct = 0.0;   // |set-point speed − true| / true, largest in the window
  double mean_speed_error_pct = 0.0;
  bool dropout_warning = false, disagreement = false;  // seen within the window (or 1 s after)
  // The floor of "carry on from the last slip": how far the wheel's true factor ((1 + slip) ·
  // calibration, from the simulated slip, no soil noise) moved from its value as the window began
  // to its distance-weighted mean within it, %. An estimator that holds the last slip, even the
  // exact one, has its speed (and the dose, same sign) off by about this.
  double slip_drift_pct = 0.0;
  // The same floor with the fusion's own f̂ as the window began instead of the true factor: the
  // true factor's mean within the window against f̂ then, %. Holding that f̂ doses off by about
  // this; it is the drift plus the estimate's error at the start. NaN: not fused then.
  double held_estimate_error_pct = std::numeric_limits<double>::quiet_NaN();
  // The floor of any estimator that knows the exact slip at the window's start and the slip
  // model: the true factor's mean within the window against the least-squares (Gauss–Markov)
  // predictor from it, μ(s) + (f(s0) − μ(s0))·e^(−(s − s0)/L), averaged the same way, %.
  // NaN: no slip model.
  double ou_predictor_floor_pct = std::numeric_limits<double>::quiet_NaN();
  // The true factor's mean within the window against the fusion's f̂'s mean within it, %: what the
  // slip estimate the fusion used (held, or predicted) put into the dose. NaN: not fused.
  double estimate_error_pct = std::numeric_limits<double>::quiet_NaN();
};

struct SpeedFiguresReport {
  double slip_mean_pct = 0.0, slip_min_pct = 0.0, slip_max_pct = 0.0;  // wheel vs true, distance-weighted
  double speed_error_mean_pct = 0.0, speed_error_p95_pct = 0.0;       // signed mean, p95 of |e|
  double spraying_distance_m = 0.0;
  std::vector<SpeedWindowReport> windows;
  // Over the spraying distance: the set point's speed error RMS, and the fusion's estimate's
  // error (before the set point's filter and lead) mean, RMS, p95 of |e|; NaN when not fused.
  double speed_error_rms_pct = 0.0;
  double fused_error_mean_pct = 0.0, fused_error_rms_pct = 0.0, fused_error_p95_pct = 0.0;
};

class SpeedFigures {
 public:
  SpeedFigures(std::vector<SpeedWindow> windows, std::size_t expected_samples);
  void record(const SpeedSample& s) noexcept;
  SpeedFiguresReport report() const;

 private:
  struct Acc {
    double volume_l = 0.0, area_m2 = 0.0, target_l = 0.0;
    double err_sum = 0.0, dist = 0.0, err_max = 0.0;
    bool dropout = false, disagree = false;
    double start_factor = 0.0, in_factor = 0.0;  // at the window's start; ∫ factor ds within
    double start_estimate = std::numeric_limits<double>::quiet_NaN();  // f̂ at the window's start
    bool started = false;
    double start_mean = std::numeric_limits<double>::quiet_NaN();  // the model's mean factor then
    double ou_in = 0.0, ou_len = 0.0;  // ∫ predictor ds within; the correlation length
    double est_in = 0.0, est_dist = 0.0;  // ∫ f̂ ds within, over the fused distance
  };
  std::vector<SpeedWindow> windows_;
  std::vector<Acc> acc_;
  std::vector<float> err_pct_, ds_m_;  // per spraying sample (reserved)
  std::vector<float> fused_err_pct_, fused_ds_m_;
  double err_sq_ = 0.0, fused_sum_ = 0.0, fused_sq_ = 0.0, fused_dist_ = 0.0;
  double slip_sum_ = 0.0, moving_m_ = 0.0, slip_min_ = 0.0, slip_max_ = 0.0, dist_ = 0.0, err_sum_ = 0.0;
  bool any_ = false;
};

}  // namespace spray::sim
