#include "spray/control/static_map_feedforward.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::control {
namespace {

[[noreturn]] void fail(const char* key, std::size_t i, const std::string& what) {
  throw std::invalid_argument(std::string(key) + "[" + std::to_string(i) + "]: " + what);
}

}  // namespace

StaticMapFeedforward::StaticMapFeedforward(StaticMapFeedforwardParams params)
    : a_(std::move(params.aperture_pct)), p_(std::move(params.pressure_bar)) {
  if (a_.size() != p_.size())
    throw std::invalid_argument("feedforward_pressure_bar: needs as many entries as feedforward_aperture_pct (" +
                                std::to_string(p_.size()) + " vs " + std::to_string(a_.size()) + ")");
  if (a_.empty()) return;
  if (a_.size() < 2) throw std::invalid_argument("feedforward_aperture_pct: a map needs at least 2 rows");
  for (std::size_t i = 0; i < a_.size(); ++i) {
    if (!std::isfinite(a_[i])) fail("feedforward_aperture_pct", i, "must be finite");
    if (!std::isfinite(p_[i])) fail("feedforward_pressure_bar", i, "must be finite");
    if (i > 0 && !(a_[i] > a_[i - 1])) fail("feedforward_aperture_pct", i, "apertures must be strictly increasing");
  }
  const bool rising = p_[1] > p_[0];
  for (std::size_t i = 1; i < p_.size(); ++i) {
    if (rising ? !(p_[i] > p_[i - 1]) : !(p_[i] < p_[i - 1]))
      fail("feedforward_pressure_bar", i, "pressures must be strictly monotonic (the map must be invertible)");
  }
  if (!rising) {
    std::reverse(a_.begin(), a_.end());
    std::reverse(p_.begin(), p_.end());
  }
}

double StaticMapFeedforward::aperture_pct(double p) const noexcept {
  if (!enabled() || std::isnan(p)) return std::nan("");
  if (p <= p_.front()) return a_.front();
  if (p >= p_.back()) return a_.back();
  const std::size_t j = static_cast<std::size_t>(std::upper_bound(p_.begin(), p_.end(), p) - p_.begin());
  const double w = (p - p_[j - 1]) / (p_[j] - p_[j - 1]);
  return a_[j - 1] + w * (a_[j] - a_[j - 1]);
}

double StaticMapFeedforward::pressure_bar(double a) const noexcept {
  if (!enabled() || std::isnan(a)) return std::nan("");
  // a_ is monotonic (sorted by pressure) but may fall: find the segment that holds a.
  for (std::size_t j = 1; j < a_.size(); ++j) {
    const double lo = std::min(a_[j - 1], a_[j]), hi = std::max(a_[j - 1], a_[j]);
    if (a >= lo && a <= hi) return p_[j - 1] + (a - a_[j - 1]) / (a_[j] - a_[j - 1]) * (p_[j] - p_[j - 1]);
  }
  const bool a_rising = a_.back() > a_.front();
  const bool below = a < std::min(a_.front(), a_.back());
  return (below == a_rising) ? p_.front() : p_.back();
}

}  // namespace spray::control
