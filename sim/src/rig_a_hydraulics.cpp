#include "spray/sim/rig_a_hydraulics.hpp"

#include <algorithm>
#include <cmath>

namespace spray::sim {
namespace {
constexpr double kPaPerBar = 1e5;
}

double rig_a_map_sqrt_pa(const RigAParams& p, double x_deg) noexcept {
  // 002 eq. (1)
  return (p.alpha_sqrt_pa_per_deg * x_deg + p.beta_sqrt_pa) / (x_deg + p.gamma_deg);
}

double rig_a_map_pressure_bar(const RigAParams& p, double x_deg) noexcept {
  const double s = rig_a_map_sqrt_pa(p, x_deg);
  if (!(s > 0.0)) return 0.0;
  return s * s / kPaPerBar;
}

double rig_a_angle_for_pressure_deg(const RigAParams& p, double p_bar) noexcept {
  const double s = std::sqrt(std::max(0.0, p_bar) * kPaPerBar);
  return (p.beta_sqrt_pa - p.gamma_deg * s) / (s - p.alpha_sqrt_pa_per_deg);  // 002 §4
}

double rig_a_section_pressure_bar(const RigAParams& p, double x_deg, double open_nozzles) noexcept {
  const double s0 = rig_a_map_sqrt_pa(p, x_deg);
  if (!std::isfinite(s0)) return p.p_max_bar;
  if (!(s0 > 0.0)) return 0.0;  // return wide open: no pressure builds, whatever n
  const double k_n = p.boom.nozzle_q_ref_lpm / std::sqrt(p.boom.nozzle_p_ref_bar * kPaPerBar);
  const double c_v = p.pump_flow_lpm / s0 - p.nominal_nozzles * k_n;  // rigs.md balance at n0
  const double conductance = c_v + std::max(0.0, open_nozzles) * k_n;
  if (!(conductance > 0.0)) return p.p_max_bar;  // nothing can take the pump flow: check valve
  const double s = p.pump_flow_lpm / conductance;
  return std::min(p.p_max_bar, s * s / kPaPerBar);  // check valve, 002 §2
}

}  // namespace spray::sim
