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

  // Actuator activity, at the loop rate, while spraying.
  bool reversal = false;
  if (std::isfinite(s.actuator_u_v)) {
    actuator_seen_ = true;
    const double u = s.actuator_u_v;
    const int dir = std::abs(u) > opt_.actuator_driven_threshold_v ? (u > 0.0 ? 1 : -1) : 0;
    if (dir != 0) {
      reversal = last_driven_dir_ != 0 && dir != last_driven_dir_ && s.spraying;
      last_driven_dir_ = dir;
    }
    if (reversal) ++reversals_;
    if (std::isfinite(u_prev_)) total_variation_v_ += std::abs(u - u_prev_);
    u_prev_ = u;
  }
  if (std::isfinite(s.actuator_position)) {
    position_seen_ = true;
    if (std::isfinite(x_prev_)) travel_ += std::abs(s.actuator_position - x_prev_);
    x_prev_ = s.actuator_position;
  }
  if (s.spraying) spraying_s_ += dt;
  duration_s_ += dt;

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
  trace_.push_back({s.t_s, s.p_set_bar, s.p_true_bar,
                    std::isfinite(s.speed_mps) ? s.speed_mps : 0.0, s.sections_commanded, reversal});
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
  r.actuator.recorded = actuator_seen_;
  r.actuator.spraying_s = spraying_s_;
  r.actuator.reversals = reversals_;
  r.actuator.position_unit = opt_.position_unit;
  r.actuator.duration_s = duration_s_;
  if (spraying_s_ > 0.0) r.actuator.reversals_per_s = static_cast<double>(reversals_) / spraying_s_;
  if (duration_s_ > 0.0) {
    r.actuator.total_variation_v_per_s = total_variation_v_ / duration_s_;
    if (position_seen_) r.actuator.valve_travel_per_s = travel_ / duration_s_;
  }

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
    if (actuator_seen_) {
      const double w0 = std::max(f.t_start_s, f.t_end_s - opt_.steady_window_s);
      std::size_t rev = 0;
      for (std::size_t i = b; i < e; ++i)
        if (trace_[i].t_s > w0 && trace_[i].reversal) ++rev;
      if (f.t_end_s > w0) f.reversals_per_s_last_2s = static_cast<double>(rev) / (f.t_end_s - w0);
    }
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
  section_figures(r);
  return r;
}

void MetricsRecorder::section_figures(MetricsReport& r) const {
  const auto& req = opt_.section_requests;
  const std::size_t n = trace_.size();
  if (n == 0) return;
  const auto first_at_or_after = [&](double t) {
    return static_cast<std::size_t>(
        std::lower_bound(trace_.begin(), trace_.end(), t,
                         [](const TracePoint& p, double v) { return p.t_s < v; }) -
        trace_.begin());
  };
  for (std::size_t k = 1; k < req.size(); ++k) {
    if (req[k].open == req[k - 1].open) continue;
    SectionChangeFigures f;
    f.t_s = req[k].t_s;
    f.from_mask = req[k - 1].open;
    f.to_mask = req[k].open;
    if (f.t_s > trace_.back().t_s) break;  // the run ended first
    const double lo = f.t_s - opt_.section_before_s, hi = f.t_s + opt_.section_after_s;
    const std::size_t i_req = first_at_or_after(f.t_s);
    f.speed_mps = trace_[std::min(i_req, n - 1)].speed_mps;
    std::size_t last_out = n;  // after the request
    bool any_after = false, last_sample_out = false;
    for (std::size_t i = first_at_or_after(lo); i < n && trace_[i].t_s <= hi; ++i) {
      const auto& p = trace_[i];
      if (!(p.p_set_bar > 0.0) || !std::isfinite(p.p_set_bar)) continue;
      const double dev = std::abs(p.p_true_bar - p.p_set_bar) / p.p_set_bar;
      f.peak_deviation_pct = std::max(f.peak_deviation_pct, dev * 100.0);
      if (p.t_s >= f.t_s) {
        any_after = true;
        last_sample_out = dev > opt_.section_band_frac;
        if (last_sample_out) last_out = i;
      }
    }
    if (any_after && !last_sample_out) {
      f.recovery_s = last_out == n ? 0.0 : trace_[last_out + 1].t_s - f.t_s;
    }
    // When the valves were commanded to the new mask: from the previous request (a lead may
    // move it before this one, never before the operator asked for the previous state).
    const double search_from = std::max(lo, req[k - 1].t_s);
    const double search_to = k + 1 < req.size() ? std::min(hi, req[k + 1].t_s) : hi;
    for (std::size_t i = std::max<std::size_t>(1, first_at_or_after(search_from));
         i < n && trace_[i].t_s < search_to; ++i) {
      if (trace_[i].sections_commanded == f.to_mask && trace_[i - 1].sections_commanded != f.to_mask) {
        f.switch_delay_s = trace_[i].t_s - f.t_s;
        f.switch_offset_m = *f.switch_delay_s * f.speed_mps;
        break;
      }
    }
    r.sections.push_back(f);
  }
}

}  // namespace spray::sim
