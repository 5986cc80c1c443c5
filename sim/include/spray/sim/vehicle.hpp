#pragma once
// Vehicle: true ground speed from the scenario's profile, a wheel-speed reading with optional
// soil-irregularity noise (benchmarks.md field-pass: ±0.1 m/s on the wheel speed), distances and
// direction. Pure and deterministic for a seed; step() does not allocate.
#include <cstdint>
#include <random>
#include <vector>

#include "spray/sim/speed_profile.hpp"

namespace spray::sim {

// A stretch of the pass (true distance, m) where the wheels slip more: a wet patch.
struct SlipPatch {
  double from_m = 0.0, to_m = 0.0;
  double slip = 0.0;  // replaces slip_mean there
};
// A time window of wheel spin (slip, fraction) — a sudden loss of traction.
struct SlipSpin {
  double t_s = 0.0, duration_s = 0.0;
  double slip = 0.0;  // replaces the whole slip there
};

struct VehicleParams {
  double soil_noise_mps = 0.0;       // amplitude: wheel speed = true + n, |n| ≤ this (only while moving)
  double soil_noise_period_s = 0.2;  // n is linear between uniform draws this far apart (assumption:
                                     // soil bumps are not white noise at 1 kHz)
  std::uint64_t seed = 1;
  // Wheel slip and calibration: wheel = true · (1 + slip(d)) · wheel_calibration + soil noise.
  // slip(d) = slip_mean (or a patch's slip) + slip_spread · x(d), x a unit Gauss–Markov process
  // over the true distance d with correlation length slip_correlation_m (slip changes with the
  // soil, not with time). All zero/one (the default): the wheel is today's true + soil noise.
  double slip_mean = 0.0;
  double slip_spread = 0.0;           // σ of the slip around its mean
  double slip_correlation_m = 20.0;
  std::vector<SlipPatch> wet_patches;
  std::vector<SlipSpin> spins;
  double wheel_calibration = 1.0;     // wheel distance per true metre with no slip
  std::uint64_t slip_seed = 1;        // its own stream: the soil noise is the same with or without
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
  double slip() const noexcept { return slip_; }                        // in force now
  // wheel / true without the soil noise: (1 + slip) · calibration, the factor a fusion estimates.
  double wheel_factor() const noexcept { return (1.0 + slip_) * params_.wheel_calibration; }
  // The slip model's mean factor here ((1 + slip_mean, or the patch's) · calibration) and its
  // correlation length: what the best predictor of the slip from its last value relaxes to.
  double wheel_factor_mean() const noexcept;
  double slip_correlation_m() const noexcept { return params_.slip_correlation_m; }
  // The profile's true speed (magnitude) at any t: what a late ground sensor saw.
  double true_speed_at_mps(double t_s) const noexcept;
  double distance_m() const noexcept { return distance_m_; }              // true, travelled (≥ 0)
  double wheel_distance_m() const noexcept { return wheel_distance_m_; }  // from wheel speed

 private:
  double soil_noise_at(double t_s) noexcept;
  void sample_at(double t_s) noexcept;
  bool has_slip() const noexcept;
  double slip_at(double t_s, double ds_m) noexcept;

  std::vector<SpeedPoint> profile_;
  VehicleParams params_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{-1.0, 1.0};
  double noise_t0_s_ = 0.0, noise_a_ = 0.0, noise_b_ = 0.0;  // current noise segment
  std::mt19937_64 slip_rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  double slip_x_ = 0.0;  // the unit Gauss–Markov state
  double slip_ = 0.0;
  double t_s_prev_ = 0.0;
  double t_s_ = 0.0;
  double true_speed_mps_ = 0.0;
  double wheel_speed_mps_ = 0.0;
  Direction direction_ = Direction::Forward;
  double distance_m_ = 0.0;
  double wheel_distance_m_ = 0.0;
};

}  // namespace spray::sim
