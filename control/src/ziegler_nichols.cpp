#include "spray/control/ziegler_nichols.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace spray::control {
namespace {
constexpr double kNoIntegral = std::numeric_limits<double>::infinity();
}

PidGains ziegler_nichols_open_loop(const FopdtModel& m, ControllerType type) {
  if (!std::isfinite(m.k) || m.k == 0.0) throw std::invalid_argument("ziegler_nichols: model k must be finite and non-zero");
  if (!std::isfinite(m.tau_s) || m.tau_s <= 0.0) throw std::invalid_argument("ziegler_nichols: model tau_s must be > 0");
  if (!std::isfinite(m.delay_s) || m.delay_s <= 0.0)
    throw std::invalid_argument("ziegler_nichols: model delay_s must be > 0 (the rules divide by it)");
  const double base = m.tau_s / (m.k * m.delay_s);  // 000 Table 1
  switch (type) {
    case ControllerType::P: return {base, kNoIntegral, 0.0};
    case ControllerType::PI: return {0.9 * base, 3.33 * m.delay_s, 0.0};
    case ControllerType::PID: return {1.2 * base, 2.0 * m.delay_s, 0.5 * m.delay_s};
  }
  throw std::invalid_argument("ziegler_nichols: unknown controller type");
}

PidGains ziegler_nichols_closed_loop(double k_cr, double t_cr_s, ControllerType type) {
  if (!std::isfinite(k_cr) || k_cr == 0.0) throw std::invalid_argument("ziegler_nichols: k_critical must be finite and non-zero");
  if (!std::isfinite(t_cr_s) || t_cr_s <= 0.0) throw std::invalid_argument("ziegler_nichols: t_critical_s must be > 0");
  switch (type) {
    case ControllerType::P: return {0.5 * k_cr, kNoIntegral, 0.0};
    case ControllerType::PI: return {0.45 * k_cr, t_cr_s / 1.2, 0.0};
    case ControllerType::PID: return {0.6 * k_cr, t_cr_s / 2.0, t_cr_s / 8.0};
  }
  throw std::invalid_argument("ziegler_nichols: unknown controller type");
}

}  // namespace spray::control
