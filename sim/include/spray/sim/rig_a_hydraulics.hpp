#pragma once
// Rig A's static hydraulics: the paper's angle→pressure map and the section balance built on it.
// The plant's own copy of the map (the controller has its own; the sim never shares its code).
#include "spray/sim/rig_a_params.hpp"

namespace spray::sim {

// 002 eq. (1): √y in √Pa at the nominal nozzle count n0. Negative = the return is open wider than
// the map's zero (treated as 0 bar by the callers below). Non-finite at the pole x = −γ.
double rig_a_map_sqrt_pa(const RigAParams& p, double x_deg) noexcept;

// The map as a pressure in bar, ≥ 0, without the check valve.
double rig_a_map_pressure_bar(const RigAParams& p, double x_deg) noexcept;

// Inverse map, 002 §4: x = (β − γ√p)/(√p − α); p in bar, clamped at 0.
double rig_a_angle_for_pressure_deg(const RigAParams& p, double p_bar) noexcept;

// Balance (rigs.md): K_n = q_ref/√p_ref, C_v(x) = Q_p/√p0(x) − n0·K_n, √p = Q_p/(C_v + n·K_n),
// then the check valve: p ≤ p_max. Safe cases: map ≤ 0 → 0 bar; C_v + n·K_n ≤ 0 (e.g. n = 0 with a
// closed return) → p_max. n = n0 reproduces the map. n may be fractional: Σ open fraction × nozzles
// while section valves travel.
double rig_a_section_pressure_bar(const RigAParams& p, double x_deg, double open_nozzles) noexcept;

}  // namespace spray::sim
