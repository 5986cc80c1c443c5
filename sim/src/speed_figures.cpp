#include "spray/sim/speed_figures.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace spray::sim {

namespace {
constexpr double kMinSpeedMps = 0.3;  // below this a ratio to the true speed is meaningless
constexpr double kWarnGraceS = 1.0;   // a warning raised this soon after a window counts for it
}  // namespace

SpeedFigures::SpeedFigures(std::vector<SpeedWindow> windows, std::size_t expected_samples)
    : windows_(std::move(windows)), acc_(windows_.size()) {
  err_pct_.reserve(expected_samples);
  ds_m_.reserve(expected_samples);
  fused_err_pct_.reserve(expected_samples);
  fused_ds_m_.reserve(expected_samples);
}

namespace {
// The distance-weighted 95th percentile of |e|.
double p95_of(const std::vector<float>& e, const std::vector<float>& ds) {
  if (e.empty()) return 0.0;
  std::vector<std::size_t> idx(e.size());
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return e[a] < e[b]; });
  const double total = std::accumulate(ds.begin(), ds.end(), 0.0);
  double run = 0.0, p = 0.0;
  for (std::size_t k : idx) {
    run += ds[k];
    p = e[k];
    if (run >= 0.95 * total) break;
  }
  return p;
}
}  // namespace

void SpeedFigures::record(const SpeedSample& s) noexcept {
  if (!(s.dt_s > 0.0) || !(s.true_mps > kMinSpeedMps)) return;
  const double ds = s.true_mps * s.dt_s;
  const double slip = 100.0 * (s.wheel_mps - s.true_mps) / s.true_mps;
  slip_sum_ += slip * ds;
  moving_m_ += ds;
  slip_min_ = any_ ? std::min(slip_min_, slip) : slip;
  slip_max_ = any_ ? std::max(slip_max_, slip) : slip;
  any_ = true;
  const double e = 100.0 * (std::fabs(s.setpoint_mps) - s.true_mps) / s.true_mps;
  if (s.spraying) {
    dist_ += ds;
    err_sum_ += e * ds;
    err_sq_ += e * e * ds;
    if (std::isfinite(s.fused_mps)) {
      const double ef = 100.0 * (s.fused_mps - s.true_mps) / s.true_mps;
      fused_dist_ += ds;
      fused_sum_ += ef * ds;
      fused_sq_ += ef * ef * ds;
      if (fused_err_pct_.size() < fused_err_pct_.capacity()) {
        fused_err_pct_.push_back(static_cast<float>(std::fabs(ef)));
        fused_ds_m_.push_back(static_cast<float>(ds));
      }
    }
    if (err_pct_.size() < err_pct_.capacity()) {
      err_pct_.push_back(static_cast<float>(std::fabs(e)));
      ds_m_.push_back(static_cast<float>(ds));
    }
  }
  for (std::size_t i = 0; i < windows_.size(); ++i) {
    const SpeedWindow& w = windows_[i];
    Acc& a = acc_[i];
    if (s.t_s >= w.t_s && s.t_s < w.t_s + w.duration_s + kWarnGraceS) {
      a.dropout = a.dropout || s.dropout_warning;
      a.disagree = a.disagree || s.disagreement;
    }
    if (s.t_s < w.t_s) {
      a.start_factor = s.wheel_factor;  // the last before the window: the slip a hold keeps
      a.start_estimate = s.fused_wheel_factor;
      a.start_mean = s.wheel_factor_mean;
      continue;
    }
    if (s.t_s >= w.t_s + w.duration_s) continue;
    if (!a.started) {
      a.started = true;
      if (!(a.start_factor > 0.0)) a.start_factor = s.wheel_factor;
      if (!std::isfinite(a.start_mean)) a.start_mean = s.wheel_factor_mean;
      a.ou_len = s.slip_correlation_m;
    }
    if (a.ou_len > 0.0 && std::isfinite(a.start_mean) && std::isfinite(s.wheel_factor_mean)) {
      a.ou_in += (s.wheel_factor_mean + (a.start_factor - a.start_mean) * std::exp(-a.dist / a.ou_len)) * ds;
    }
    if (std::isfinite(s.fused_wheel_factor)) {
      a.est_in += s.fused_wheel_factor * ds;
      a.est_dist += ds;
    }
    a.in_factor += s.wheel_factor * ds;
    a.dist += ds;
    a.err_sum += e * ds;
    a.err_max = std::max(a.err_max, std::fabs(e));
    if (s.spraying) {
      const double width_m = s.open_nozzles * s.nozzle_spacing_m;
      a.volume_l += s.open_nozzles * s.nozzle_flow_lpm / 60.0 * s.dt_s;
      a.area_m2 += width_m * ds;
      a.target_l += s.target_rate_lpha * width_m * ds / 1e4;
    }
  }
}

SpeedFiguresReport SpeedFigures::report() const {
  SpeedFiguresReport r;
  r.spraying_distance_m = dist_;
  r.slip_mean_pct = moving_m_ > 0.0 ? slip_sum_ / moving_m_ : 0.0;
  r.slip_min_pct = slip_min_;
  r.slip_max_pct = slip_max_;
  r.speed_error_mean_pct = dist_ > 0.0 ? err_sum_ / dist_ : 0.0;
  if (!err_pct_.empty()) {
    std::vector<std::size_t> idx(err_pct_.size());
    std::iota(idx.begin(), idx.end(), std::size_t{0});
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return err_pct_[a] < err_pct_[b]; });
    const double total = std::accumulate(ds_m_.begin(), ds_m_.end(), 0.0);
    double run = 0.0;
    for (std::size_t k : idx) {
      run += ds_m_[k];
      r.speed_error_p95_pct = err_pct_[k];
      if (run >= 0.95 * total) break;
    }
  }
  r.speed_error_rms_pct = dist_ > 0.0 ? std::sqrt(err_sq_ / dist_) : 0.0;
  const double nan = std::nan("");
  r.fused_error_mean_pct = fused_dist_ > 0.0 ? fused_sum_ / fused_dist_ : nan;
  r.fused_error_rms_pct = fused_dist_ > 0.0 ? std::sqrt(fused_sq_ / fused_dist_) : nan;
  r.fused_error_p95_pct = fused_dist_ > 0.0 ? p95_of(fused_err_pct_, fused_ds_m_) : nan;
  for (std::size_t i = 0; i < windows_.size(); ++i) {
    const Acc& a = acc_[i];
    SpeedWindowReport w;
    w.window = windows_[i];
    w.dose_error_pct = a.target_l > 0.0 ? 100.0 * (a.volume_l - a.target_l) / a.target_l : 0.0;
    w.max_speed_error_pct = a.err_max;
    w.mean_speed_error_pct = a.dist > 0.0 ? a.err_sum / a.dist : 0.0;
    w.dropout_warning = a.dropout;
    w.disagreement = a.disagree;
    if (a.start_factor > 0.0 && a.dist > 0.0)
      w.slip_drift_pct = 100.0 * ((a.in_factor / a.dist) / a.start_factor - 1.0);
    if (a.start_estimate > 0.0 && a.dist > 0.0)
      w.held_estimate_error_pct = 100.0 * ((a.in_factor / a.dist) / a.start_estimate - 1.0);
    if (a.ou_in > 0.0 && a.dist > 0.0) w.ou_predictor_floor_pct = 100.0 * (a.in_factor / a.ou_in - 1.0);
    if (a.est_in > 0.0 && a.est_dist >= a.dist && a.dist > 0.0)
      w.estimate_error_pct = 100.0 * (a.in_factor / a.est_in - 1.0);
    r.windows.push_back(w);
  }
  return r;
}

}  // namespace spray::sim
