#include "spray/control/valve_map.hpp"

#include <cmath>
#include <limits>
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

SectionBalance::SectionBalance(const SectionBalanceParams& p) : p_(p) {
  if (!std::isfinite(p.pump_flow_lpm) || p.pump_flow_lpm < 0.0)
    throw std::invalid_argument("section_balance.pump_flow_lpm must be finite and >= 0");
  if (p.pump_flow_lpm > 0.0 && p.nominal_nozzles < 1)
    throw std::invalid_argument("section_balance.nominal_nozzles must be >= 1");
  if (!std::isfinite(p.k_n_lpm_per_sqrtpa) || !(p.k_n_lpm_per_sqrtpa > 0.0))
    throw std::invalid_argument("section_balance.k_n_lpm_per_sqrtpa must be finite and > 0");
}

double SectionBalance::nominal_pressure_bar(double p_bar, double open_nozzles) const noexcept {
  if (!enabled() || open_nozzles < 0 || std::isnan(p_bar)) return p_bar;
  if (p_bar <= 0.0) return 0.0;
  const double q = p_.pump_flow_lpm;
  const double d = q / std::sqrt(p_bar * kPaPerBar) + (p_.nominal_nozzles - open_nozzles) * p_.k_n_lpm_per_sqrtpa;
  if (!(d > 0.0)) return std::numeric_limits<double>::infinity();
  const double s0 = q / d;
  return s0 * s0 / kPaPerBar;
}

double SectionBalance::pressure_bar(double p0_bar, double open_nozzles) const noexcept {
  if (!enabled() || open_nozzles < 0 || std::isnan(p0_bar)) return p0_bar;
  if (p0_bar <= 0.0) return 0.0;
  const double q = p_.pump_flow_lpm;
  const double c = q / std::sqrt(p0_bar * kPaPerBar) + (open_nozzles - p_.nominal_nozzles) * p_.k_n_lpm_per_sqrtpa;
  if (!(c > 0.0)) return std::numeric_limits<double>::infinity();
  const double s = q / c;
  return s * s / kPaPerBar;
}

}  // namespace spray::control
