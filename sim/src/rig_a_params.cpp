#include "spray/sim/rig_a_params.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spray::sim {
namespace {

void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("RigAParams.") + field + ": " + what);
}
bool positive(double v) { return v > 0.0 && std::isfinite(v); }

}  // namespace

void validate(const RigAParams& p) {
  require(positive(p.k_m_deg_per_v_s), "k_m_deg_per_v_s", "must be positive");
  require(p.c0_v >= 0.0 && std::isfinite(p.c0_v), "c0_v", "must be finite and >= 0");
  require(p.c1_v >= p.c0_v && std::isfinite(p.c1_v), "c1_v", "must be >= c0_v (002 eq. 2)");
  require(positive(p.u_max_v), "u_max_v", "must be positive");
  require(std::isfinite(p.angle_min_deg) && std::isfinite(p.angle_max_deg) &&
              p.angle_min_deg < p.angle_max_deg,
          "angle_min_deg", "must be finite and below angle_max_deg");
  require(p.angle_min_deg > -p.gamma_deg, "angle_min_deg",
          "must lie above the map's pole x = -gamma_deg");
  require(p.initial_angle_deg >= p.angle_min_deg && p.initial_angle_deg <= p.angle_max_deg,
          "initial_angle_deg", "must lie within [angle_min_deg, angle_max_deg]");
  require(p.delay_up_s >= 0.0 && std::isfinite(p.delay_up_s), "delay_up_s", "must be finite and >= 0");
  require(p.delay_down_s >= 0.0 && std::isfinite(p.delay_down_s), "delay_down_s",
          "must be finite and >= 0");
  require(positive(p.alpha_sqrt_pa_per_deg), "alpha_sqrt_pa_per_deg", "must be positive");
  require(std::isfinite(p.beta_sqrt_pa), "beta_sqrt_pa", "must be finite");
  require(std::isfinite(p.gamma_deg), "gamma_deg", "must be finite");
  require(p.alpha_sqrt_pa_per_deg * p.gamma_deg - p.beta_sqrt_pa > 0.0, "beta_sqrt_pa",
          "map must rise with the angle (alpha*gamma - beta > 0)");
  require(positive(p.pump_flow_lpm), "pump_flow_lpm", "must be positive");
  require(p.nominal_nozzles > 0, "nominal_nozzles", "must be positive");
  require(positive(p.p_max_bar), "p_max_bar", "must be positive");
  require(p.hose_tau_s >= 0.0 && std::isfinite(p.hose_tau_s), "hose_tau_s", "must be finite and >= 0");
  require(positive(p.history_min_dt_s), "history_min_dt_s", "must be positive");
  validate_boom(p.boom, "RigAParams");
}

}  // namespace spray::sim
