#include "spray/control/pressure_filters.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>

namespace spray::control {
namespace {
void check_frequency(double f_hz, double fs_hz, const char* name) {
  if (!std::isfinite(fs_hz) || fs_hz <= 0.0)
    throw std::invalid_argument("pressure_filter.sample_rate_hz must be finite and > 0");
  if (!std::isfinite(f_hz) || f_hz <= 0.0 || f_hz >= 0.5 * fs_hz)
    throw std::invalid_argument(std::string("pressure_filter.") + name +
                                " must be > 0 and below the Nyquist frequency " +
                                std::to_string(0.5 * fs_hz) + " Hz");
}
}  // namespace

double Biquad::step(double x) noexcept {
  if (!std::isfinite(x)) return y_;
  const double y = c_.b0 * x + s1_;
  s1_ = c_.b1 * x - c_.a1 * y + s2_;
  s2_ = c_.b2 * x - c_.a2 * y;
  y_ = y;
  return y;
}

void Biquad::reset(double x) noexcept {
  if (!std::isfinite(x)) x = 0.0;
  const double dc = (c_.b0 + c_.b1 + c_.b2) / (1.0 + c_.a1 + c_.a2);
  y_ = dc * x;
  s2_ = c_.b2 * x - c_.a2 * y_;
  s1_ = y_ - c_.b0 * x;
}

double Biquad::magnitude_at(double f_hz) const noexcept {
  const double w = 2.0 * std::numbers::pi * f_hz / fs_hz_;
  const std::complex<double> z1 = std::polar(1.0, -w);  // z⁻¹
  const std::complex<double> num = c_.b0 + z1 * (c_.b1 + z1 * c_.b2);
  const std::complex<double> den = 1.0 + z1 * (c_.a1 + z1 * c_.a2);
  return std::abs(num / den);
}

double Biquad::magnitude_db_at(double f_hz) const noexcept {
  return 20.0 * std::log10(std::fmax(magnitude_at(f_hz), 1e-15));
}

Biquad design_lowpass_first_order(double cutoff_hz, double sample_rate_hz) {
  check_frequency(cutoff_hz, sample_rate_hz, "lowpass_hz");
  const double k = std::tan(std::numbers::pi * cutoff_hz / sample_rate_hz);  // prewarped
  return Biquad({.b0 = k / (1.0 + k), .b1 = k / (1.0 + k), .b2 = 0.0, .a1 = (k - 1.0) / (k + 1.0), .a2 = 0.0},
                sample_rate_hz);
}

Biquad design_lowpass_butterworth2(double cutoff_hz, double sample_rate_hz) {
  check_frequency(cutoff_hz, sample_rate_hz, "lowpass_hz");
  const double w0 = 2.0 * std::numbers::pi * cutoff_hz / sample_rate_hz;
  const double alpha = std::sin(w0) / std::numbers::sqrt2;  // sin(w0)/(2Q), Q = 1/√2
  const double c = std::cos(w0);
  const double a0 = 1.0 + alpha;
  return Biquad({.b0 = (1.0 - c) / 2.0 / a0, .b1 = (1.0 - c) / a0, .b2 = (1.0 - c) / 2.0 / a0,
                 .a1 = -2.0 * c / a0, .a2 = (1.0 - alpha) / a0},
                sample_rate_hz);
}

Biquad design_notch(double centre_hz, double q, double sample_rate_hz) {
  check_frequency(centre_hz, sample_rate_hz, "notch_hz");
  if (!std::isfinite(q) || q <= 0.0) throw std::invalid_argument("pressure_filter.notch_q must be finite and > 0");
  const double w0 = 2.0 * std::numbers::pi * centre_hz / sample_rate_hz;
  const double alpha = std::sin(w0) / (2.0 * q);
  const double c = std::cos(w0);
  const double a0 = 1.0 + alpha;
  return Biquad({.b0 = 1.0 / a0, .b1 = -2.0 * c / a0, .b2 = 1.0 / a0, .a1 = -2.0 * c / a0, .a2 = (1.0 - alpha) / a0},
                sample_rate_hz);
}

PressureFilterChain::PressureFilterChain(const PressureFilterParams& p) {
  if (!std::isfinite(p.notch_hz) || p.notch_hz < 0.0)
    throw std::invalid_argument("pressure_filter.notch_hz must be finite and >= 0 (0 = off)");
  if (!std::isfinite(p.lowpass_hz) || p.lowpass_hz < 0.0)
    throw std::invalid_argument("pressure_filter.lowpass_hz must be finite and >= 0 (0 = off)");
  if (p.notch_hz > 0.0) {
    if (p.notch_harmonics < 1 || static_cast<std::size_t>(p.notch_harmonics) > kMaxNotches)
      throw std::invalid_argument("pressure_filter.notch_harmonics must be in 1.." + std::to_string(kMaxNotches));
    for (int k = 1; k <= p.notch_harmonics; ++k) {
      notches_[notch_count_++] = design_notch(k * p.notch_hz, p.notch_q, p.sample_rate_hz);
    }
  }
  if (p.lowpass_hz > 0.0) {
    lowpass_ = p.lowpass_order == LowPassOrder::First ? design_lowpass_first_order(p.lowpass_hz, p.sample_rate_hz)
                                                      : design_lowpass_butterworth2(p.lowpass_hz, p.sample_rate_hz);
    has_lowpass_ = true;
  }
}

double PressureFilterChain::step(double p_raw_bar) noexcept {
  if (!std::isfinite(p_raw_bar)) return last_;  // hold: a lost sample must not poison the states
  double y = p_raw_bar;
  for (std::size_t i = 0; i < notch_count_; ++i) y = notches_[i].step(y);
  last_ = has_lowpass_ ? lowpass_.step(y) : y;
  return last_;
}

void PressureFilterChain::reset(double p_bar) noexcept {
  for (std::size_t i = 0; i < notch_count_; ++i) notches_[i].reset(p_bar);
  lowpass_.reset(p_bar);
  last_ = std::isfinite(p_bar) ? p_bar : 0.0;
}

double PressureFilterChain::magnitude_at(double f_hz) const noexcept {
  double m = has_lowpass_ ? lowpass_.magnitude_at(f_hz) : 1.0;
  for (std::size_t i = 0; i < notch_count_; ++i) m *= notches_[i].magnitude_at(f_hz);
  return m;
}

double PressureFilterChain::magnitude_db_at(double f_hz) const noexcept {
  return 20.0 * std::log10(std::fmax(magnitude_at(f_hz), 1e-15));
}

}  // namespace spray::control
