#include "spray/sim/vehicle.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace spray::sim {

Vehicle::Vehicle(std::vector<SpeedPoint> profile, const VehicleParams& params)
    : profile_(std::move(profile)), params_(params), rng_(params.seed), slip_rng_(params.slip_seed) {
  for (std::size_t i = 0; i < profile_.size(); ++i) {
    if (!std::isfinite(profile_[i].t_s) || !std::isfinite(profile_[i].speed_mps)) {
      throw std::invalid_argument("Vehicle: speed profile point " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && !(profile_[i].t_s > profile_[i - 1].t_s)) {
      throw std::invalid_argument("Vehicle: speed profile t_s must increase strictly (point " +
                                  std::to_string(i) + ")");
    }
  }
  if (!(params_.soil_noise_mps >= 0.0) || !std::isfinite(params_.soil_noise_mps)) {
    throw std::invalid_argument("VehicleParams.soil_noise_mps must be finite and >= 0");
  }
  if (!(params_.soil_noise_period_s > 0.0) || !std::isfinite(params_.soil_noise_period_s)) {
    throw std::invalid_argument("VehicleParams.soil_noise_period_s must be positive");
  }
  const auto bad = [](double v, double lo, double hi) { return !std::isfinite(v) || v < lo || v > hi; };
  if (bad(params_.slip_mean, -0.5, 1.0) || bad(params_.slip_spread, 0.0, 0.5)) {
    throw std::invalid_argument("VehicleParams.slip_mean/slip_spread out of range");
  }
  if (!(params_.slip_correlation_m > 0.0) || !std::isfinite(params_.slip_correlation_m)) {
    throw std::invalid_argument("VehicleParams.slip_correlation_m must be positive");
  }
  if (bad(params_.wheel_calibration, 0.5, 2.0)) {
    throw std::invalid_argument("VehicleParams.wheel_calibration must lie within [0.5, 2]");
  }
  for (const auto& p : params_.wet_patches) {
    if (bad(p.slip, -0.5, 1.0) || !(p.to_m > p.from_m) || !std::isfinite(p.to_m) || p.from_m < 0.0) {
      throw std::invalid_argument("VehicleParams.wet_patches: need 0 <= from_m < to_m and slip in [-0.5, 1]");
    }
  }
  for (const auto& p : params_.spins) {
    if (bad(p.slip, -0.5, 1.0) || bad(p.duration_s, 0.0, 1e6) || bad(p.t_s, 0.0, 1e6)) {
      throw std::invalid_argument("VehicleParams.spins: need t_s, duration_s >= 0 and slip in [-0.5, 1]");
    }
  }
  noise_a_ = uniform_(rng_);
  noise_b_ = uniform_(rng_);
  if (params_.slip_spread > 0.0) slip_x_ = gauss_(slip_rng_);  // stationary start
  sample_at(0.0);
}

double Vehicle::true_speed_at_mps(double t_s) const noexcept {
  return std::abs(speed_at_mps(profile_, t_s));
}

bool Vehicle::has_slip() const noexcept {
  return params_.slip_mean != 0.0 || params_.slip_spread != 0.0 || !params_.wet_patches.empty() ||
         !params_.spins.empty() || params_.wheel_calibration != 1.0;
}

double Vehicle::slip_at(double t_s, double ds_m) noexcept {
  if (params_.slip_spread > 0.0 && ds_m > 0.0) {
    // Exact discretisation of the Gauss–Markov process over ds: unit variance is kept.
    const double phi = std::exp(-ds_m / params_.slip_correlation_m);
    slip_x_ = phi * slip_x_ + std::sqrt(1.0 - phi * phi) * gauss_(slip_rng_);
  }
  for (const auto& s : params_.spins) {
    if (t_s >= s.t_s && t_s < s.t_s + s.duration_s) return s.slip;
  }
  double mean = params_.slip_mean;
  for (const auto& p : params_.wet_patches) {
    if (distance_m_ >= p.from_m && distance_m_ < p.to_m) mean = p.slip;
  }
  return mean + params_.slip_spread * slip_x_;
}

double Vehicle::wheel_factor_mean() const noexcept {
  double mean = params_.slip_mean;
  for (const auto& p : params_.wet_patches) {
    if (distance_m_ >= p.from_m && distance_m_ < p.to_m) mean = p.slip;
  }
  return (1.0 + mean) * params_.wheel_calibration;
}

double Vehicle::soil_noise_at(double t_s) noexcept {
  if (params_.soil_noise_mps == 0.0) return 0.0;
  // Band-limited, bounded noise: linear between uniform draws every period.
  while (t_s >= noise_t0_s_ + params_.soil_noise_period_s) {
    noise_t0_s_ += params_.soil_noise_period_s;
    noise_a_ = noise_b_;
    noise_b_ = uniform_(rng_);
  }
  const double w = (t_s - noise_t0_s_) / params_.soil_noise_period_s;
  return params_.soil_noise_mps * (noise_a_ + w * (noise_b_ - noise_a_));
}

void Vehicle::sample_at(double t_s) noexcept {
  const double v = speed_at_mps(profile_, t_s);
  const double ds = 0.5 * (true_speed_mps_ + std::abs(v)) * (t_s - t_s_prev_);
  t_s_prev_ = t_s;
  true_speed_mps_ = std::abs(v);
  if (v < 0.0) direction_ = Direction::Reverse;
  if (v > 0.0) direction_ = Direction::Forward;  // at rest the last direction holds
  const double n = soil_noise_at(t_s);
  double wheel_true = true_speed_mps_;
  if (has_slip()) {
    slip_ = slip_at(t_s, ds);
    wheel_true = true_speed_mps_ * (1.0 + slip_) * params_.wheel_calibration;
  }
  wheel_speed_mps_ = true_speed_mps_ > 0.0 ? std::max(0.0, wheel_true + n) : 0.0;
}

void Vehicle::step(double dt_s) noexcept {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  const double v0 = true_speed_mps_, w0 = wheel_speed_mps_;
  t_s_ += dt_s;
  sample_at(t_s_);
  distance_m_ += 0.5 * (v0 + true_speed_mps_) * dt_s;  // trapezoid: exact on a linear profile
  wheel_distance_m_ += 0.5 * (w0 + wheel_speed_mps_) * dt_s;
}

}  // namespace spray::sim
