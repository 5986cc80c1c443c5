#include "spray/control/speed_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::control {
namespace {
void require_non_negative(double x, const char* name) {
  if (!std::isfinite(x) || x < 0.0)
    throw std::invalid_argument(std::string("speed_filter.") + name + " must be finite and >= 0");
}
}  // namespace

SpeedFilter::SpeedFilter(const SpeedFilterParams& params) : params_(params) {
  require_non_negative(params.time_constant_s, "time_constant_s");
  require_non_negative(params.reference_band_mps, "reference_band_mps");
  require_non_negative(params.lead_s, "lead_s");
  require_non_negative(params.accel_time_constant_s, "accel_time_constant_s");
  require_non_negative(params.jerk_psd, "jerk_psd");
  require_non_negative(params.initial_accel_sigma_mps2, "initial_accel_sigma_mps2");
  require_non_negative(params.accel_deadband_mps2, "accel_deadband_mps2");
  require_non_negative(params.play_mps, "play_mps");
  require_non_negative(params.steady_q, "steady_q");
  require_non_negative(params.cusum_drift_sigma, "cusum_drift_sigma");
  require_non_negative(params.cusum_threshold_sigma, "cusum_threshold_sigma");
  require_non_negative(params.steady_after_s, "steady_after_s");
  if (!std::isnan(params.lead_decel_s)) require_non_negative(params.lead_decel_s, "lead_decel_s");
  if (!std::isnan(params.ramp_accel_deadband_mps2))
    require_non_negative(params.ramp_accel_deadband_mps2, "ramp_accel_deadband_mps2");
  require_non_negative(params.output_slew_mps2, "output_slew_mps2");
  if (!std::isfinite(params.measurement_noise_mps) || !(params.measurement_noise_mps > 0.0))
    throw std::invalid_argument("speed_filter.measurement_noise_mps must be finite and > 0");
}

void SpeedFilter::reset(double speed_mps) noexcept {
  const double v = std::isfinite(speed_mps) && speed_mps > 0.0 ? speed_mps : 0.0;
  last_ = SpeedEstimate{v, v, false, true};
  const double r = params_.measurement_noise_mps;
  p00_ = r * r;
  p01_ = 0.0;
  p11_ = params_.initial_accel_sigma_mps2 * params_.initial_accel_sigma_mps2;
  v_steady_ = v;
  p_steady_ = r * r;
  cusum_pos_ = cusum_neg_ = calm_s_ = 0.0;
  last_.ramp = false;
  held_mps_ = v;
  initialised_ = true;
}

double SpeedFilter::preview(double filtered, double accel) const noexcept {
  const double band = last_.ramp && !std::isnan(params_.ramp_accel_deadband_mps2)
                          ? params_.ramp_accel_deadband_mps2
                          : params_.accel_deadband_mps2;
  const double a = std::copysign(std::max(0.0, std::fabs(accel) - band), accel);
  const double lead = a < 0.0 && !std::isnan(params_.lead_decel_s) ? params_.lead_decel_s : params_.lead_s;
  return std::max(0.0, filtered + lead * a);
}

double SpeedFilter::two_model(double v, double dt_s, bool fresh, double ramp_estimate) noexcept {
  const double r = params_.measurement_noise_mps;
  if (std::isfinite(dt_s) && dt_s > 0.0) p_steady_ += params_.steady_q * dt_s;
  if (fresh) {
    const double s = p_steady_ + r * r;
    const double innovation = v - v_steady_;
    const double z = innovation / std::sqrt(s);
    v_steady_ += p_steady_ / s * innovation;
    p_steady_ *= r * r / s;
    // Page's CUSUM, both signs: a run of innovations of one sign is a ramp, not slip.
    cusum_pos_ = std::max(0.0, cusum_pos_ + z - params_.cusum_drift_sigma);
    cusum_neg_ = std::max(0.0, cusum_neg_ - z - params_.cusum_drift_sigma);
    if (!last_.ramp && std::max(cusum_pos_, cusum_neg_) > params_.cusum_threshold_sigma) {
      last_.ramp = true;
      calm_s_ = 0.0;
    }
  }
  if (last_.ramp) {
    calm_s_ = std::fabs(last_.accel_mps2) < params_.accel_deadband_mps2 ? calm_s_ + dt_s : 0.0;
    if (calm_s_ >= params_.steady_after_s) {  // the ramp is over: the slow filter takes over
      last_.ramp = false;
      v_steady_ = last_.filtered_mps;
      p_steady_ = p00_;
      cusum_pos_ = cusum_neg_ = 0.0;
    }
  }
  return last_.ramp ? ramp_estimate : v_steady_;
}

void SpeedFilter::kalman_step(double v, double dt_s, bool fresh) noexcept {
  if (std::isfinite(dt_s) && dt_s > 0.0) {
    // Predict x ← F x, P ← F P Fᵀ + Q with F = [1 dt; 0 1] and the white-jerk
    // Q = q·[dt³/3 dt²/2; dt²/2 dt].
    const double q = params_.jerk_psd, dt = dt_s;
    last_.filtered_mps += last_.accel_mps2 * dt;
    p00_ += 2.0 * dt * p01_ + dt * dt * p11_ + q * dt * dt * dt / 3.0;
    p01_ += dt * p11_ + q * dt * dt / 2.0;
    p11_ += q * dt;
  }
  if (!fresh) return;
  // Correct with z = v (H = [1 0]).
  const double r = params_.measurement_noise_mps * params_.measurement_noise_mps;
  const double s = p00_ + r;
  const double k0 = p00_ / s, k1 = p01_ / s;
  const double innovation = v - last_.filtered_mps;
  last_.filtered_mps += k0 * innovation;
  last_.accel_mps2 += k1 * innovation;
  p11_ -= k1 * p01_;
  p01_ *= 1.0 - k0;
  p00_ *= 1.0 - k0;
}

SpeedEstimate SpeedFilter::update(double measured_mps, double dt_s, double reference_mps,
                                  bool fresh, double preview_accel_mps2) noexcept {
  if (!std::isfinite(measured_mps)) {
    last_.measurement_valid = false;
    return last_;
  }
  const double v = measured_mps > 0.0 ? measured_mps : 0.0;
  const double before = last_.filtered_mps;
  const bool was_initialised = initialised_;
  if (!initialised_) {
    reset(v);  // start at the first measurement instead of ramping up from 0
  } else if (params_.mode == SpeedFilterMode::Kalman) {
    kalman_step(v, dt_s, fresh);
  } else if (params_.time_constant_s <= 0.0) {
    last_.filtered_mps = v;
  } else if (std::isfinite(dt_s) && dt_s > 0.0) {
    // Exact zero-order-hold discretisation of τ·ẏ + y = v.
    const double alpha = 1.0 - std::exp(-dt_s / params_.time_constant_s);
    last_.filtered_mps += alpha * (v - last_.filtered_mps);
  }
  if (params_.mode == SpeedFilterMode::LowPass && was_initialised && std::isfinite(dt_s) &&
      dt_s > 0.0) {
    const double slope = (last_.filtered_mps - before) / dt_s;
    const double tau_a = params_.accel_time_constant_s;
    const double beta = tau_a > 0.0 ? 1.0 - std::exp(-dt_s / tau_a) : 1.0;
    last_.accel_mps2 += beta * (slope - last_.accel_mps2);
  }
  last_.measurement_valid = true;
  last_.using_reference = params_.use_reference_in_band && std::isfinite(reference_mps) &&
                          reference_mps > 0.0 &&
                          std::fabs(reference_mps - last_.filtered_mps) <= params_.reference_band_mps;
  double estimate =
      last_.using_reference
          ? reference_mps
          : preview(last_.filtered_mps,
                    std::isfinite(preview_accel_mps2) ? preview_accel_mps2 : last_.accel_mps2);
  if (params_.mode == SpeedFilterMode::Kalman && params_.steady_q > 0.0 && was_initialised &&
      !last_.using_reference) {
    estimate = two_model(v, dt_s, fresh, estimate);
  }
  if (!was_initialised) {
    held_mps_ = estimate;
  } else {
    const double play = params_.play_mps;
    const double target =
        play > 0.0 ? std::clamp(held_mps_, estimate - play, estimate + play) : estimate;
    if (params_.output_slew_mps2 > 0.0 && std::isfinite(dt_s) && dt_s > 0.0) {
      const double step = params_.output_slew_mps2 * dt_s;
      held_mps_ += std::clamp(target - held_mps_, -step, step);
    } else {
      held_mps_ = target;
    }
  }
  last_.speed_mps = held_mps_;
  return last_;
}

}  // namespace spray::control
