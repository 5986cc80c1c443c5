#include "spray/sim/rig_b_params.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::sim {
namespace {

void require(bool ok, const std::string& field, const char* what) {
  if (!ok) throw std::invalid_argument("RigBParams." + field + ": " + what);
}
bool positive(double v) { return v > 0.0 && std::isfinite(v); }
bool missing_or_positive(double v) { return std::isnan(v) || positive(v); }

void validate_rows(const std::vector<RigBTableRow>& rows, const char* name) {
  require(rows.size() >= 2, name, "needs at least two rows");
  bool any_dynamics = false;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const std::string f = std::string(name) + "[" + std::to_string(i) + "]";
    require(std::isfinite(r.aperture_pct) && r.aperture_pct >= 0.0 && r.aperture_pct <= 100.0,
            f + ".aperture_pct", "must be within [0, 100]");
    require(std::isfinite(r.pressure_bar) && r.pressure_bar >= 0.0, f + ".pressure_bar",
            "must be finite and >= 0");
    require(std::isnan(r.delay_s) || (std::isfinite(r.delay_s) && r.delay_s >= 0.0), f + ".delay_s",
            "must be >= 0 or missing");
    require(missing_or_positive(r.tau_s), f + ".tau_s", "must be positive or missing");
    require(std::isnan(r.delay_s) == std::isnan(r.tau_s), f + ".tau_s",
            "delay_s and tau_s must be both given or both missing");
    if (!std::isnan(r.tau_s)) any_dynamics = true;
    for (std::size_t j = 0; j < i; ++j) {
      require(rows[j].aperture_pct != r.aperture_pct, f + ".aperture_pct", "duplicate aperture");
    }
  }
  require(any_dynamics, name, "needs at least one row with delay_s and tau_s");
}

}  // namespace

void validate(const RigBParams& p) {
  validate_rows(p.opening, "opening");
  validate_rows(p.closing, "closing");
  require(positive(p.tau_scale), "tau_scale", "must be positive");
  require(positive(p.pulse_s), "pulse_s", "must be positive");
  require(positive(p.step_pct), "step_pct", "must be positive");
  require(positive(p.u_max_v), "u_max_v", "must be positive");
  require(positive(p.hold_threshold_v) && p.hold_threshold_v <= p.u_max_v, "hold_threshold_v",
          "must be positive and <= u_max_v");
  require(std::isfinite(p.aperture_min_pct) && std::isfinite(p.aperture_max_pct) &&
              p.aperture_min_pct >= 0.0 && p.aperture_max_pct <= 100.0 &&
              p.aperture_min_pct < p.aperture_max_pct,
          "aperture_min_pct", "need 0 <= aperture_min_pct < aperture_max_pct <= 100");
  require(p.initial_aperture_pct >= p.aperture_min_pct && p.initial_aperture_pct <= p.aperture_max_pct,
          "initial_aperture_pct", "must lie within [aperture_min_pct, aperture_max_pct]");
  require(positive(p.history_min_dt_s), "history_min_dt_s", "must be positive");
  validate_boom(p.boom, "RigBParams");
}

}  // namespace spray::sim
