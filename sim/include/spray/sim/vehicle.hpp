#pragma once
// Vehicle: true ground speed from the scenario's profile, a wheel-speed reading with optional
// soil-irregularity noise (benchmarks.md field-pass: ±0.1 m/s on the wheel speed), distances and
// direction. Pure and deterministic for a seed; step() does not allocate.
#include <cstdint>
#include <random>
#include <vector>

#include "spray/sim/speed_profile.hpp"

namespace spray::sim {

struct VehicleParams {
  double soil_noise_mps = 0.0;       // amplitude: wheel speed = true + n, |n| ≤ this (only while moving)
  double soil_noise_period_s = 0.2;  // n is linear between uniform draws this far apart (assumption:
                                     // soil bumps are not white noise at 1 kHz)
  std::uint64_t seed = 1;
};

enum class Direction { Forward, Reverse };

class Vehicle {
 public:
  // Throws std::invalid_argument on an unsorted profile or a negative noise amplitude/period.
  Vehicle(std::vector<SpeedPoint> profile, const VehicleParams& params);

  void step(double dt_s) noexcept;  // non-positive or non-finite dt is ignored

  double time_s() const noexcept { return t_s_; }
  double true_speed_mps() const noexcept { return true_speed_mps_; }    // magnitude, ≥ 0
  double wheel_speed_mps() const noexcept { return wheel_speed_mps_; }  // magnitude, ≥ 0
  Direction direction() const noexcept { return direction_; }
  double distance_m() const noexcept { return distance_m_; }              // true, travelled (≥ 0)
  double wheel_distance_m() const noexcept { return wheel_distance_m_; }  // from wheel speed

 private:
  double soil_noise_at(double t_s) noexcept;
  void sample_at(double t_s) noexcept;

  std::vector<SpeedPoint> profile_;
  VehicleParams params_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{-1.0, 1.0};
  double noise_t0_s_ = 0.0, noise_a_ = 0.0, noise_b_ = 0.0;  // current noise segment
  double t_s_ = 0.0;
  double true_speed_mps_ = 0.0;
  double wheel_speed_mps_ = 0.0;
  Direction direction_ = Direction::Forward;
  double distance_m_ = 0.0;
  double wheel_distance_m_ = 0.0;
};

}  // namespace spray::sim
