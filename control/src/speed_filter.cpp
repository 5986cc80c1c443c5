#include "spray/control/speed_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::control {

SpeedFilter::SpeedFilter(const SpeedFilterParams& params) : params_(params) {
  if (!std::isfinite(params.time_constant_s) || params.time_constant_s < 0.0)
    throw std::invalid_argument("speed_filter.time_constant_s must be finite and >= 0");
  if (!std::isfinite(params.reference_band_mps) || params.reference_band_mps < 0.0)
    throw std::invalid_argument("speed_filter.reference_band_mps must be finite and >= 0");
  if (!std::isfinite(params.lead_s) || params.lead_s < 0.0)
    throw std::invalid_argument("speed_filter.lead_s must be finite and >= 0");
  if (!std::isfinite(params.accel_time_constant_s) || params.accel_time_constant_s < 0.0)
    throw std::invalid_argument("speed_filter.accel_time_constant_s must be finite and >= 0");
}

void SpeedFilter::reset(double speed_mps) noexcept {
  const double v = std::isfinite(speed_mps) && speed_mps > 0.0 ? speed_mps : 0.0;
  last_ = SpeedEstimate{v, v, false, true};
  initialised_ = true;
}

SpeedEstimate SpeedFilter::update(double measured_mps, double dt_s, double reference_mps) noexcept {
  if (!std::isfinite(measured_mps)) {
    last_.measurement_valid = false;
    return last_;
  }
  const double v = measured_mps > 0.0 ? measured_mps : 0.0;
  const double before = last_.filtered_mps;
  const bool was_initialised = initialised_;
  if (!initialised_) {
    reset(v);  // start at the first measurement instead of ramping up from 0
  } else if (params_.time_constant_s <= 0.0) {
    last_.filtered_mps = v;
  } else if (std::isfinite(dt_s) && dt_s > 0.0) {
    // Exact zero-order-hold discretisation of τ·ẏ + y = v.
    const double alpha = 1.0 - std::exp(-dt_s / params_.time_constant_s);
    last_.filtered_mps += alpha * (v - last_.filtered_mps);
  }
  if (was_initialised && std::isfinite(dt_s) && dt_s > 0.0) {
    const double slope = (last_.filtered_mps - before) / dt_s;
    const double tau_a = params_.accel_time_constant_s;
    const double beta = tau_a > 0.0 ? 1.0 - std::exp(-dt_s / tau_a) : 1.0;
    last_.accel_mps2 += beta * (slope - last_.accel_mps2);
  }
  last_.measurement_valid = true;
  last_.using_reference = params_.use_reference_in_band && std::isfinite(reference_mps) &&
                          reference_mps > 0.0 &&
                          std::fabs(reference_mps - last_.filtered_mps) <= params_.reference_band_mps;
  last_.speed_mps = last_.using_reference
                        ? reference_mps
                        : std::max(0.0, last_.filtered_mps + params_.lead_s * last_.accel_mps2);
  return last_;
}

}  // namespace spray::control
