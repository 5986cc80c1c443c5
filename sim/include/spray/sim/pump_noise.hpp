#pragma once
// Pump pulsation harmonics plus white transducer noise, added to the *measured* pressure only
// (the benchmark quantity is the noise-free true pressure, benchmarks.md).
// Deterministic for a given seed; sample() does not allocate.
#include <cstdint>
#include <random>
#include <vector>

namespace spray::sim {

struct PumpHarmonic {
  double amplitude_bar = 0.0;
  double frequency_hz = 0.0;
};

struct PumpNoiseParams {
  std::vector<PumpHarmonic> harmonics;  // pulsation: Σ a·sin(2π f t + φ), φ drawn from the seed
  double sensor_sigma_bar = 0.0;        // white noise standard deviation (0 = none)
};

class PumpNoise {
 public:
  // Throws std::invalid_argument naming the bad field (negative amplitude/sigma, bad frequency).
  PumpNoise(const PumpNoiseParams& params, std::uint64_t seed);

  // Pulsation at t plus one white-noise draw.
  double sample(double t_s) noexcept;
  // Pulsation alone (deterministic in t).
  double pulsation_bar(double t_s) const noexcept;

 private:
  PumpNoiseParams params_;
  std::vector<double> phase_rad_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> unit_normal_{0.0, 1.0};
};

}  // namespace spray::sim
