#pragma once
// A simulated ground-based speed sensor: a radar (ISO 11783-7 PGN 65097) or a GNSS receiver's
// speed over ground (PGN 65097 or 61474). Reads the vehicle's true speed `latency_s` ago, adds a
// mounting bias (a radar tilted by θ reads v·cos θ: bias_frac = cos θ − 1) and Gaussian noise,
// and every period_ms produces a frame — or, inside a dropout window (radar over water or bare
// smooth ground, GNSS fix loss), a "not available" frame or none. Pure and deterministic for a
// seed; step() does not allocate.
#include <cstdint>
#include <random>
#include <vector>

namespace spray::sim {

enum class GroundSensorBus : uint8_t { GroundBased, MachineSelected };  // PGN 65097 / 61474
enum class DropoutKind : uint8_t { NotAvailable, Silent };

struct DropoutWindow {
  double t_s = 0.0, duration_s = 0.0;
};

struct GroundSensorParams {
  bool enabled = false;
  GroundSensorBus bus = GroundSensorBus::GroundBased;
  double noise_frac = 0.003;   // σ of a frame, fraction of the speed
  double noise_mps = 0.0;      // σ added regardless of speed
  double bias_frac = 0.0;      // mounting: measured = true · (1 + bias_frac)
  double latency_s = 0.0;      // the frame shows the true speed this long ago
  int period_ms = 100;
  std::vector<DropoutWindow> dropouts;
  DropoutKind dropout = DropoutKind::NotAvailable;
  std::uint64_t seed = 1;
  // PGN 61474 only: the source field it sends (ISO 11783-7: 0 wheel, 1 ground, 2 navigation,
  // 3 blended, 7 n/a); the daemon takes 1–3 as a ground source.
  int selected_source = 2;
};

struct GroundSensorFrame {
  bool due = false;           // a frame goes out this step
  bool available = false;     // false: the frame says "not available" (0xFFFF)
  double speed_mps = 0.0;     // magnitude
};

class GroundSpeedSensor {
 public:
  // Throws std::invalid_argument on a negative noise, latency or period.
  explicit GroundSpeedSensor(const GroundSensorParams& params);

  // At simulated time t_s; true_then_mps = the true speed magnitude at t_s − latency_s.
  GroundSensorFrame step(double t_s, double true_then_mps) noexcept;
  bool in_dropout(double t_s) const noexcept;
  const GroundSensorParams& params() const noexcept { return p_; }

 private:
  GroundSensorParams p_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  double next_s_ = 0.0;
};

}  // namespace spray::sim
