#pragma once
// Nozzle flow ↔ pressure (ISO 10625 sizes) and application rate ↔ nozzle flow.
// Pure functions; no state. Config-time lookups throw, per-cycle functions never do.
#include <string_view>

namespace spray::control {

// ISO 10625 nominal flows are given at 3 bar.
inline constexpr double kIsoReferencePressure_bar = 3.0;

// q_ref [L/min] at 3 bar for an ISO 10625 size code ("01", "015", ..., "08").
// Throws std::invalid_argument naming the size when it is not a known code.
double iso10625_reference_flow_lpm(std::string_view size_code);

// One nozzle's orifice law q = q_ref·√(p/p_ref) (rigs.md "Nozzles and the set point").
struct NozzleModel {
  double q_ref_lpm = 1.2;                          // flow at p_ref (ISO 03)
  double p_ref_bar = kIsoReferencePressure_bar;

  // Negative or non-finite pressure gives 0 flow (no flow below atmospheric).
  double flow_lpm(double p_bar) const noexcept;
  // Inverse: p = p_ref·(q/q_ref)². Negative or non-finite flow gives 0.
  double pressure_bar(double q_lpm) const noexcept;
};
// Throws std::invalid_argument when q_ref or p_ref is not finite and > 0.
NozzleModel make_nozzle_model(std::string_view iso_size_code);
void validate(const NozzleModel& m);

// 000 eq. (1): V = q·n·10⁴ / (v·S·60), V [L/ha], q [L/min] per nozzle, v [m/s], S [m] the width
// covered by the n nozzles. With one nozzle per spacing (n = 1, S = nozzle spacing) this is the
// boom formula of rigs.md. Returns 0 when v ≤ 0 or S ≤ 0 (no area covered: no defined rate).
double rate_lpha_from_flow(double q_lpm, double speed_mps, double width_m, int nozzles = 1) noexcept;
// Inverse of eq. (1): the per-nozzle flow that gives rate V at speed v.
double flow_lpm_for_rate(double rate_lpha, double speed_mps, double width_m, int nozzles = 1) noexcept;

// 001 eq. (1): total boom flow Q = D·v·n·e / 60000, D [L/ha], v [km/h], e [cm], n active nozzles.
double boom_flow_lpm_001(double rate_lpha, double speed_kmh, int nozzles, double spacing_cm) noexcept;

}  // namespace spray::control
