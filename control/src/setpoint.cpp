#include "spray/control/setpoint.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::control {

SetpointCalculator::SetpointCalculator(const SetpointParams& params)
    : params_(params), nozzle_(make_nozzle_model(params.nozzle_size)) {
  if (!std::isfinite(params.spacing_m) || params.spacing_m <= 0.0)
    throw std::invalid_argument("setpoint.spacing_m must be finite and > 0");
  if (!std::isfinite(params.p_min_bar) || params.p_min_bar <= 0.0)
    throw std::invalid_argument("setpoint.p_min_bar must be finite and > 0");
  if (!std::isfinite(params.p_max_bar) || params.p_max_bar <= params.p_min_bar)
    throw std::invalid_argument("setpoint.p_max_bar must be finite and > p_min_bar");
  if (!std::isfinite(params.min_speed_mps) || params.min_speed_mps < 0.0)
    throw std::invalid_argument("setpoint.min_speed_mps must be finite and >= 0");
}

SetpointResult SetpointCalculator::compute(double target_rate_lpha, double speed_mps) const noexcept {
  SetpointResult r;
  r.p_set_bar = params_.p_min_bar;
  if (!std::isfinite(speed_mps) || speed_mps < params_.min_speed_mps || speed_mps <= 0.0) {
    r.status = SetpointStatus::NoSpeed;
    return r;
  }
  if (!std::isfinite(target_rate_lpha) || target_rate_lpha < 0.0) {
    r.status = SetpointStatus::InvalidRate;
    return r;
  }
  r.nozzle_flow_lpm = flow_lpm_for_rate(target_rate_lpha, speed_mps, params_.spacing_m);
  r.p_raw_bar = nozzle_.pressure_bar(r.nozzle_flow_lpm);
  r.p_set_bar = std::clamp(r.p_raw_bar, params_.p_min_bar, params_.p_max_bar);
  r.status = r.p_raw_bar < params_.p_min_bar   ? SetpointStatus::BelowWindow
             : r.p_raw_bar > params_.p_max_bar ? SetpointStatus::AboveWindow
                                               : SetpointStatus::Ok;
  return r;
}

double SetpointCalculator::applied_rate_lpha(double p_bar, double speed_mps) const noexcept {
  return rate_lpha_from_flow(nozzle_.flow_lpm(p_bar), speed_mps, params_.spacing_m);
}

SetpointCalculator::SpeedWindow SetpointCalculator::speed_window_mps(double rate) const noexcept {
  if (!std::isfinite(rate) || !(rate > 0.0)) return {std::nan(""), std::nan("")};
  // 000 eq. 1 solved for v: the rate a nozzle flow gives at 1 m/s, divided by the target.
  const auto v_at = [&](double p) {
    return rate_lpha_from_flow(nozzle_.flow_lpm(p), 1.0, params_.spacing_m) / rate;
  };
  return {v_at(params_.p_min_bar), v_at(params_.p_max_bar)};
}

}  // namespace spray::control
