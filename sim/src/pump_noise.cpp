#include "spray/sim/pump_noise.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace spray::sim {

PumpNoise::PumpNoise(const PumpNoiseParams& params, std::uint64_t seed)
    : params_(params), rng_(seed) {
  for (std::size_t i = 0; i < params_.harmonics.size(); ++i) {
    const auto& h = params_.harmonics[i];
    const std::string where = "noise.harmonics[" + std::to_string(i) + "]";
    if (!(h.amplitude_bar >= 0.0) || !std::isfinite(h.amplitude_bar)) {
      throw std::invalid_argument(where + ".amplitude_bar must be finite and >= 0");
    }
    if (!(h.frequency_hz >= 0.0) || !std::isfinite(h.frequency_hz)) {
      throw std::invalid_argument(where + ".frequency_hz must be finite and >= 0");
    }
  }
  if (!(params_.sensor_sigma_bar >= 0.0) || !std::isfinite(params_.sensor_sigma_bar)) {
    throw std::invalid_argument("noise.sensor_sigma_bar must be finite and >= 0");
  }
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  phase_rad_.reserve(params_.harmonics.size());
  for (std::size_t i = 0; i < params_.harmonics.size(); ++i) phase_rad_.push_back(phase(rng_));
}

double PumpNoise::pulsation_bar(double t_s) const noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i < params_.harmonics.size(); ++i) {
    const auto& h = params_.harmonics[i];
    sum += h.amplitude_bar * std::sin(2.0 * std::numbers::pi * h.frequency_hz * t_s + phase_rad_[i]);
  }
  return sum;
}

double PumpNoise::sample(double t_s) noexcept {
  double v = pulsation_bar(t_s);
  if (params_.sensor_sigma_bar > 0.0) v += params_.sensor_sigma_bar * unit_normal_(rng_);
  return v;
}

}  // namespace spray::sim
