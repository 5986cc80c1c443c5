#include "spray/control/stability.hpp"

#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace spray::control {

double max_stable_observer_gain(double h_max_s) {
  if (!(h_max_s > 0.0) || !std::isfinite(h_max_s))
    throw std::invalid_argument("h_max_s must be finite and > 0 (002 Theorem 1)");
  return std::numbers::pi / (2.0 * h_max_s);  // 002 eq. (7)
}

std::optional<std::string> check_observer_gain(double e_per_s, double h_max_s) {
  std::ostringstream msg;  // spray_control does not link fmt
  if (!(h_max_s > 0.0) || !std::isfinite(h_max_s)) {
    msg << "h_max = " << h_max_s << " s must be finite and > 0 (002 Theorem 1)";
    return msg.str();
  }
  if (!(e_per_s >= 0.0) || !std::isfinite(e_per_s)) {
    msg << "observer gain E = " << e_per_s << " must be finite and >= 0 (002 Theorem 1)";
    return msg.str();
  }
  const double e_max = max_stable_observer_gain(h_max_s);
  if (e_per_s < e_max) return std::nullopt;
  msg << "observer gain E = " << e_per_s << " violates 002 Theorem 1: E < pi/(2 h_max) = "
      << std::fixed << std::setprecision(3) << e_max << std::defaultfloat << " for h_max = "
      << h_max_s << " s";
  return msg.str();
}

}  // namespace spray::control
