#include "spray/sim/metrics_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace spray::sim {

MetricsRecorder::MetricsRecorder(double duration_s, double dt_s, MetricsOptions options, double t0_s)
    : opt_(options), t_prev_s_(t0_s) {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("MetricsRecorder: duration_s must be positive");
  }
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("MetricsRecorder: dt_s must be positive");
  }
  if (!std::isfinite(t0_s)) throw std::invalid_argument("MetricsRecorder: t0_s must be finite");
  // 1 % + 16 samples of margin for rounding of the cycle count.
  const double n = std::ceil(duration_s / dt_s * 1.01) + 16.0;
  if (n > 1e9) throw std::invalid_argument("MetricsRecorder: duration_s/dt_s is too large");
  trace_.reserve(static_cast<std::size_t>(n));
}

RecordStatus MetricsRecorder::record(const MetricsSample& s) noexcept {
  if (!std::isfinite(s.t_s) || s.t_s < t_prev_s_ || !std::isfinite(s.p_true_bar)) {
    return RecordStatus::Rejected;
  }
  const double dt = s.t_s - t_prev_s_;  // the sample stands for the interval (t_prev, t]
  t_prev_s_ = s.t_s;

  if (std::isfinite(s.p_set_bar)) {
    const double e = s.p_set_bar - s.p_true_bar;
    iae_ += std::abs(e) * dt;
    sq_err_ += e * e * dt;
    err_time_ += dt;
  }

  const double rate = s.target_rate_l_per_ha;
  if (s.spraying && s.open_nozzles > 0 && std::isfinite(rate) && rate >= 0.0 &&
      std::isfinite(s.nozzle_flow_lpm) && s.nozzle_spacing_m > 0.0) {
    const double v = std::isfinite(s.speed_mps) ? std::max(0.0, s.speed_mps) : 0.0;
    applied_l_ += s.open_nozzles * s.nozzle_flow_lpm * dt / 60.0;
    const double area_m2 = v * s.open_nozzles * s.nozzle_spacing_m * dt;  // covered by open sections
    target_l_ += rate * area_m2 / 1e4;
    sprayed_m_ += v * dt;
    if (v > 0.0 && rate > 0.0) {
      // Instantaneous rate, rigs.md: V = q·10⁴/(60·v·s)
      const double applied_rate = s.nozzle_flow_lpm * 1e4 / (60.0 * v * s.nozzle_spacing_m);
      if (std::abs(applied_rate - rate) <= opt_.on_rate_band_frac * rate) on_rate_m_ += v * dt;
    }
  }

  if (trace_.size() == trace_.capacity()) {
    truncated_ = true;
    return RecordStatus::Truncated;
  }
  trace_.push_back({s.t_s, s.p_set_bar, s.p_true_bar});
  return RecordStatus::Ok;
}

MetricsReport MetricsRecorder::report() const {
  MetricsReport r;
  r.samples = trace_.size();
  r.truncated = truncated_;
  r.iae_bar_s = iae_;
  r.l2_bar = err_time_ > 0.0 ? std::sqrt(sq_err_ / err_time_) : 0.0;
  r.applied_volume_l = applied_l_;
  r.target_volume_l = target_l_;
  r.sprayed_distance_m = sprayed_m_;
  if (target_l_ > 0.0) r.dose_error_pct = (applied_l_ - target_l_) / target_l_ * 100.0;
  if (sprayed_m_ > 0.0) r.on_rate_distance_pct = on_rate_m_ / sprayed_m_ * 100.0;

  const std::size_t n = trace_.size();
  auto close_step = [&](std::size_t b, std::size_t e) {  // samples [b, e) share one step
    StepFigures f;
    const bool has_prev = b > 0 && std::isfinite(trace_[b - 1].p_set_bar);
    f.t_start_s = b > 0 ? trace_[b - 1].t_s : trace_[b].t_s;  // the change happened right after it
    f.t_end_s = trace_[e - 1].t_s;
    f.from_bar = has_prev ? trace_[b - 1].p_set_bar : trace_[b].p_true_bar;
    f.to_bar = trace_[b].p_set_bar;

    // Settling: after the last sample outside the band (none: settled from the start).
    std::size_t last_out = e;
    for (std::size_t i = b; i < e; ++i) {
      const auto& p = trace_[i];
      if (std::abs(p.p_true_bar - p.p_set_bar) > opt_.settle_band_frac * std::abs(p.p_set_bar)) last_out = i;
    }
    if (last_out == e) {
      f.settling_time_s = 0.0;
    } else if (last_out + 1 < e) {
      f.settling_time_s = trace_[last_out + 1].t_s - f.t_start_s;
    }

    const double size = f.to_bar - f.from_bar;
    if (std::abs(size) > 1e-12) {
      const double dir = size > 0.0 ? 1.0 : -1.0;
      double excursion = 0.0;
      for (std::size_t i = b; i < e; ++i) {
        excursion = std::max(excursion, dir * (trace_[i].p_true_bar - trace_[i].p_set_bar));
      }
      f.overshoot_pct = excursion / std::abs(size) * 100.0;
    }

    double sum = 0.0;
    std::size_t count = 0;
    for (std::size_t i = b; i < e; ++i) {
      const auto& p = trace_[i];
      if (p.t_s >= f.t_end_s - opt_.steady_window_s && p.p_set_bar > 0.0) {
        sum += std::abs(p.p_true_bar - p.p_set_bar) / p.p_set_bar;
        ++count;
      }
    }
    f.steady_state_error_pct =
        count > 0 ? sum / static_cast<double>(count) * 100.0 : std::numeric_limits<double>::quiet_NaN();
    r.steps.push_back(f);
  };

  std::size_t begin = n;  // n = no step open
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(trace_[i].p_set_bar)) {
      if (begin != n) close_step(begin, i);
      begin = n;
      continue;
    }
    if (begin != n && std::abs(trace_[i].p_set_bar - trace_[i - 1].p_set_bar) > opt_.step_threshold_bar) {
      close_step(begin, i);
      begin = i;
    }
    if (begin == n) begin = i;
  }
  if (begin != n) close_step(begin, n);
  return r;
}

}  // namespace spray::sim
