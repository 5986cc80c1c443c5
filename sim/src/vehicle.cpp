#include "spray/sim/vehicle.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace spray::sim {

Vehicle::Vehicle(std::vector<SpeedPoint> profile, const VehicleParams& params)
    : profile_(std::move(profile)), params_(params), rng_(params.seed) {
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
  noise_a_ = uniform_(rng_);
  noise_b_ = uniform_(rng_);
  sample_at(0.0);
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
  true_speed_mps_ = std::abs(v);
  if (v < 0.0) direction_ = Direction::Reverse;
  if (v > 0.0) direction_ = Direction::Forward;  // at rest the last direction holds
  const double n = soil_noise_at(t_s);
  wheel_speed_mps_ = true_speed_mps_ > 0.0 ? std::max(0.0, true_speed_mps_ + n) : 0.0;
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
