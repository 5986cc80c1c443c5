#include "spray/control/valve_gain_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::control {
namespace {
const ValveGainEstimatorParams& validated(const ValveGainEstimatorParams& p) {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("valve_gain_estimator.") + what);
  };
  require(std::isfinite(p.caution_frac) && p.caution_frac >= 0.0 && p.caution_frac < 1.0,
          "caution_frac must lie in [0, 1)");
  require(std::isfinite(p.limit_frac) && p.limit_frac >= 0.0 && p.limit_frac < 1.0,
          "limit_frac must lie in [0, 1)");
  require(std::isfinite(p.min_travel_deg) && p.min_travel_deg > 0.0, "min_travel_deg must be > 0");
  require(std::isfinite(p.settle_s) && p.settle_s > 0.0, "settle_s must be > 0");
  require(std::isfinite(p.blend) && p.blend > 0.0 && p.blend <= 1.0, "blend must lie in (0, 1]");
  return p;
}
}  // namespace

ValveGainEstimator::ValveGainEstimator(const ValveGainEstimatorParams& p, double k_m_deg_per_vs)
    : p_(validated(p)), k_m_(k_m_deg_per_vs) {
  if (!(std::isfinite(k_m_) && k_m_ > 0.0))
    throw std::invalid_argument("valve_gain_estimator: k_m_deg_per_vs must be > 0");
}

void ValveGainEstimator::restart() noexcept {
  in_move_ = false;
  move_valid_ = false;
  rest_s_ = 0.0;  // the angle read at the next move's start must have settled first
  f_integral_ = 0.0;
  nozzles_ = -1;
}

double ValveGainEstimator::observer_scale() const noexcept {
  if (!p_.enabled) return 1.0;
  return moves_ > 0 ? scale_ : scale_ * (1.0 + p_.caution_frac);
}

void ValveGainEstimator::update(double f_v, double x_deg, int open_nozzles, double dt_s) noexcept {
  if (!p_.enabled || !(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  const bool turning = std::isfinite(f_v) && f_v != 0.0;
  if (turning) {
    if (!in_move_) {
      // A move starts from a valve that has rested long enough for the measurement to show
      // where it stands.
      in_move_ = true;
      move_valid_ = rest_s_ >= p_.settle_s && std::isfinite(x_deg);
      x_start_ = x_deg;
      f_integral_ = 0.0;
      nozzles_ = open_nozzles;
    }
    f_integral_ += f_v * dt_s;
    rest_s_ = 0.0;
  } else {
    rest_s_ += dt_s;
  }
  if (in_move_ && open_nozzles != nozzles_) move_valid_ = false;
  if (!in_move_ || rest_s_ < p_.settle_s) return;

  in_move_ = false;
  const double predicted = k_m_ * f_integral_;
  const double travel = x_deg - x_start_;
  if (!move_valid_ || !std::isfinite(travel) ||
      std::fabs(predicted) < p_.min_travel_deg)
    return;
  const double ratio = travel / predicted;
  // A ratio this far out is not a gain error (a stop, a relief valve, a stuck valve): not used.
  if (!(ratio > 0.5 && ratio < 2.0)) return;
  last_ratio_ = ratio;
  const double w = moves_ == 0 ? 1.0 : p_.blend;
  const double log_scale = (1.0 - w) * std::log(scale_) + w * std::log(ratio);
  scale_ = std::clamp(std::exp(log_scale), 1.0 - p_.limit_frac, 1.0 + p_.limit_frac);
  ++moves_;
}

}  // namespace spray::control
