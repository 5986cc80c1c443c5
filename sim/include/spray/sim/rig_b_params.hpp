#pragma once
// Rig B (paper 000): time-proportioning proportional electrovalve, greenhouse pressures 6–15.5 bar.
// Every number documented with its source; the lead mirrors this in config/rig-b.toml.
//
// Sign convention: u > 0 V OPENS the valve (aperture rises, pressure falls: 000 Table 2);
// u < 0 closes it. The valve moves only while |u| ≥ hold_threshold_v.
#include <limits>
#include <vector>

#include "spray/sim/boom.hpp"
#include "spray/sim/pump_noise.hpp"

namespace spray::sim {

inline constexpr double kTableMissing = std::numeric_limits<double>::quiet_NaN();  // 000's "—"

// One row of 000 Table 2 (open-loop 10 % steps at one operating point).
struct RigBTableRow {
  double aperture_pct = 0.0;
  double pressure_bar = 0.0;
  double gain_bar_per_pct = kTableMissing;  // k: kept for reference; the plant's local gain is the
                                            // static map's slope (using both would contradict)
  double delay_s = kTableMissing;           // t_r
  double tau_s = kTableMissing;             // τ
};

struct RigBParams {
  // 000 Table 2, opening rows (aperture rising), in the paper's order
  std::vector<RigBTableRow> opening{
      {10, 15.5, -0.07, 0.6, 2.0},     {20, 15.374, -0.02, 1.0, 2.0},
      {30, 14.607, -0.11, 0.4, 2.4},   {40, 12.94, -0.2, 0.4, 2.45},
      {50, 10.499, -0.27, 0.5, 2.3},   {60, 8.177, -0.21, 0.5, 2.15},
      {70, 6.959, -0.07, 0.5, 2.0},    {80, 6.4795},
      {90, 6.224},                     {100, 6.1185}};
  // 000 Table 2, closing rows (aperture falling), in the paper's order
  std::vector<RigBTableRow> closing{
      {100, 6.1},                      {90, 6.1945},
      {80, 6.4075},                    {70, 7.0, -0.05, 0.7, 2.1},
      {60, 7.756, -0.12, 0.9, 2.3},    {50, 9.901, -0.27, 0.5, 2.5},
      {40, 12.4435, -0.245, 0.5, 1.8}, {30, 14.3895, -0.165, 0.5, 2.25},
      {20, 15.378, -0.06, 0.5, 1.65},  {10, 15.6, -0.08, 0.7, 2.1}};
  // Rows with "—" take t_r, τ interpolated from the defined neighbours (only one side: copied).
  // Below 10 % (no row) the 10 % values hold: assumption.

  // Multiplies every τ. 1 = Table 2 as published. Assumption to revisit: Table 2's τ was
  // identified from 10 % steps that themselves took ≈ 2 s of valve travel, and the plant adds that
  // travel (slew) separately, so a 10 % step here reaches 63 % about 1 s later than 000's t_r + τ.
  double tau_scale = 1.0;

  // Actuator, 000 'Slew rate', 'Output resolution', 'Saturation'
  double pulse_s = 0.2;            // minimum pulse that moves the valve, 000 (experimental ≈ 0.2 s)
  double step_pct = 1.0;           // one pulse = 1 % of aperture, 000 (so ≈ 5 %/s, rigs.md)
  double hold_threshold_v = 6.0;   // |u| that counts as "voltage held", assumption (12 V valve)
  double u_max_v = 12.0;           // assumption
  double aperture_min_pct = 0.0;   // saturation, 000
  double aperture_max_pct = 100.0;
  double initial_aperture_pct = 100.0;  // assumption: start fully open (lowest pressure)
  bool initial_motion_opening = true;   // which hysteresis branch the start sits on (assumption)

  // Nozzles: assumption (000 gives none): 2 vertical bars × 5 hollow-cone ISO 01 nozzles, each
  // covering 0.2 m of crop. The valve map (Table 2) is taken as independent of the section count.
  BoomLayout boom{{5, 5}, 0.4, 3.0, 0.2};

  // Measured-pressure noise, 000 Fig. 3 "±0.5 bar": one membrane-pump harmonic 0.35 bar at 5 Hz
  // plus σ = 0.05 bar white noise (frequency and split: assumption)
  PumpNoiseParams noise{{{0.35, 5.0}}, 0.05};

  double history_min_dt_s = 1e-4;  // dead-time history spacing (not physics)
};

// Throws std::invalid_argument("RigBParams.<field>: ...") on the first inconsistent field.
void validate(const RigBParams& p);

}  // namespace spray::sim
