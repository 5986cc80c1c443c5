#pragma once
// Pressure-signal filters, discretised for a given sample rate by the bilinear transform with
// prewarping (RBJ Audio-EQ cookbook): pump-noise low-pass (000, Fig. 3) and a notch at the pump
// pulsation (23 Hz and harmonics, 002 §6). Per-sample step() is allocation- and exception-free.
// Hand-written: a biquad is ten lines and no packaged library offers an RT-safe one with its
// own response evaluation.
#include <array>
#include <cstddef>

namespace spray::control {

// Direct-form-II-transposed biquad, a0 normalised to 1: H(z) = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²).
class Biquad {
 public:
  struct Coefficients {
    double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;
  };
  Biquad() = default;
  Biquad(const Coefficients& c, double sample_rate_hz) : c_(c), fs_hz_(sample_rate_hz) {}

  // Non-finite input is ignored: the previous output is returned and the state kept.
  double step(double x) noexcept;
  // Sets the state to the steady state for a constant input x (no start-up transient).
  void reset(double x) noexcept;
  // |H(e^{jω})| at f_hz, from the coefficients.
  double magnitude_at(double f_hz) const noexcept;
  double magnitude_db_at(double f_hz) const noexcept;
  const Coefficients& coefficients() const noexcept { return c_; }
  double sample_rate_hz() const noexcept { return fs_hz_; }

 private:
  Coefficients c_{};
  double fs_hz_ = 1000.0;
  double s1_ = 0.0, s2_ = 0.0, y_ = 0.0;
};

// Design functions: throw std::invalid_argument naming the parameter when f ≤ 0, f ≥ fs/2, Q ≤ 0.
// First-order low-pass (b2 = a2 = 0), bilinear with the cut-off prewarped.
Biquad design_lowpass_first_order(double cutoff_hz, double sample_rate_hz);
// Second-order Butterworth low-pass (Q = 1/√2), RBJ cookbook LPF.
Biquad design_lowpass_butterworth2(double cutoff_hz, double sample_rate_hz);
// RBJ cookbook notch: zero gain exactly at centre_hz, −3 dB bandwidth = centre_hz / q.
Biquad design_notch(double centre_hz, double q, double sample_rate_hz);

enum class LowPassOrder { First, SecondButterworth };

struct PressureFilterParams {
  double sample_rate_hz = 1000.0;  // the control loop rate (Rig A: 1 kHz)
  double notch_hz = 23.0;          // pump pulsation fundamental (002 §6); 0 = no notch
  double notch_q = 2.0;            // notch quality: bandwidth = notch_hz / notch_q
  int notch_harmonics = 2;         // notches at k·notch_hz for k = 1..n (rigs.md: 23 and 46 Hz)
  double lowpass_hz = 8.0;         // 0 = no low-pass
  // Second order by default: at the same cut-off (same phase lag in the loop band, where
  // crossover is ≲ 1 Hz) it attenuates the pump ripple and sensor noise twice as much in dB.
  LowPassOrder lowpass_order = LowPassOrder::SecondButterworth;
};

// notch(es) → low-pass, each optional.
class PressureFilterChain {
 public:
  static constexpr std::size_t kMaxNotches = 4;
  // Throws std::invalid_argument naming the parameter.
  explicit PressureFilterChain(const PressureFilterParams& params);

  // Non-finite input: the previous output is returned, states untouched.
  double step(double p_raw_bar) noexcept;
  void reset(double p_bar) noexcept;
  double magnitude_at(double f_hz) const noexcept;  // product of the stages
  double magnitude_db_at(double f_hz) const noexcept;
  std::size_t notch_count() const noexcept { return notch_count_; }
  bool has_lowpass() const noexcept { return has_lowpass_; }

 private:
  std::array<Biquad, kMaxNotches> notches_{};
  std::size_t notch_count_ = 0;
  Biquad lowpass_{};
  bool has_lowpass_ = false;
  double last_ = 0.0;
};

}  // namespace spray::control
