#include "spray/sim/ground_speed_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spray::sim {

GroundSpeedSensor::GroundSpeedSensor(const GroundSensorParams& params)
    : p_(params), rng_(params.seed) {
  const auto bad = [](double v) { return !std::isfinite(v) || v < 0.0; };
  if (bad(p_.noise_frac) || bad(p_.noise_mps)) {
    throw std::invalid_argument("GroundSensorParams noise must be finite and >= 0");
  }
  if (bad(p_.latency_s) || p_.latency_s > 5.0) {
    throw std::invalid_argument("GroundSensorParams.latency_s must lie within [0, 5]");
  }
  if (!std::isfinite(p_.bias_frac) || std::fabs(p_.bias_frac) > 0.5) {
    throw std::invalid_argument("GroundSensorParams.bias_frac must lie within [-0.5, 0.5]");
  }
  if (p_.period_ms <= 0) throw std::invalid_argument("GroundSensorParams.period_ms must be > 0");
  for (const auto& d : p_.dropouts) {
    if (bad(d.t_s) || bad(d.duration_s)) {
      throw std::invalid_argument("GroundSensorParams.dropouts: t_s and duration_s must be >= 0");
    }
  }
}

bool GroundSpeedSensor::in_dropout(double t_s) const noexcept {
  for (const auto& d : p_.dropouts) {
    if (t_s >= d.t_s && t_s < d.t_s + d.duration_s) return true;
  }
  return false;
}

GroundSensorFrame GroundSpeedSensor::step(double t_s, double true_then_mps) noexcept {
  GroundSensorFrame f{};
  if (!p_.enabled || t_s + 1e-9 < next_s_) return f;
  next_s_ += static_cast<double>(p_.period_ms) * 1e-3;
  if (next_s_ <= t_s) next_s_ = t_s + static_cast<double>(p_.period_ms) * 1e-3;
  const double n = gauss_(rng_);  // drawn every frame: a dropout does not shift the stream
  if (in_dropout(t_s)) {
    f.due = p_.dropout == DropoutKind::NotAvailable;
    return f;
  }
  f.due = true;
  f.available = true;
  const double v = std::fabs(true_then_mps) * (1.0 + p_.bias_frac);
  const double sigma = p_.noise_frac * v + p_.noise_mps;
  f.speed_mps = v > 0.0 ? std::max(0.0, v + sigma * n) : 0.0;
  return f;
}

}  // namespace spray::sim
