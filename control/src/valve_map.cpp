#include "spray/control/valve_map.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::control {
namespace {
constexpr double kPaPerBar = 1e5;
}

ValveMap::ValveMap(const ValveMapParams& p) : p_(p), x_zero_deg_(0.0), p_max_bar_(0.0) {
  if (!(p.alpha_sqrtpa_per_deg > 0.0) || !std::isfinite(p.alpha_sqrtpa_per_deg))
    throw std::invalid_argument("valve_map.alpha_sqrtpa_per_deg must be finite and > 0");
  if (!std::isfinite(p.beta_sqrtpa) || !std::isfinite(p.gamma_deg) || !std::isfinite(p.x_max_deg))
    throw std::invalid_argument("valve_map: beta_sqrtpa, gamma_deg and x_max_deg must be finite");
  x_zero_deg_ = -p.beta_sqrtpa / p.alpha_sqrtpa_per_deg;
  // d√y/dx = (αγ − β)/(x + γ)²: increasing iff αγ − β > 0, and the pole −γ must lie below x_zero.
  if (!(p.alpha_sqrtpa_per_deg * p.gamma_deg - p.beta_sqrtpa > 0.0))
    throw std::invalid_argument("valve_map: alpha*gamma - beta must be > 0 (map must increase)");
  if (!(x_zero_deg_ + p.gamma_deg > 0.0))
    throw std::invalid_argument("valve_map.gamma_deg: pole -gamma must lie below the zero-pressure angle");
  if (!(p.x_max_deg > x_zero_deg_))
    throw std::invalid_argument("valve_map.x_max_deg must exceed the zero-pressure angle " +
                                std::to_string(x_zero_deg_));
  p_max_bar_ = pressure_bar(p.x_max_deg);
}

double ValveMap::pressure_bar(double x_deg) const noexcept {
  if (std::isnan(x_deg)) return x_deg;
  if (x_deg <= x_zero_deg_) return 0.0;
  if (x_deg > p_.x_max_deg) x_deg = p_.x_max_deg;
  const double sqrt_pa = (p_.alpha_sqrtpa_per_deg * x_deg + p_.beta_sqrtpa) / (x_deg + p_.gamma_deg);
  return sqrt_pa * sqrt_pa / kPaPerBar;
}

double ValveMap::angle_deg(double p_bar) const noexcept {
  if (std::isnan(p_bar)) return p_bar;
  if (p_bar <= 0.0) return x_zero_deg_;
  if (p_bar >= p_max_bar_) return p_.x_max_deg;
  const double sqrt_pa = std::sqrt(p_bar * kPaPerBar);
  return (p_.beta_sqrtpa - p_.gamma_deg * sqrt_pa) / (sqrt_pa - p_.alpha_sqrtpa_per_deg);
}

}  // namespace spray::control
