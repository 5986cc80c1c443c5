#pragma once
// Rig A (paper 002): DC-motor ball valve with dead zone and direction-dependent delay, feeding a
// section of n0 nozzles from a constant-flow piston pump. Every number documented with its source;
// the lead mirrors this struct in config/rig-a.toml. Defaults = the papers' values / rigs.md.
//
// Sign convention: u > 0 V drives the valve angle x UP. The paper's map (002 eq. 1) rises with x
// (dp/dx ∝ αγ − β > 0), so u > 0 raises the pressure (closes the return). rigs.md's assumption
// "opening = 0.1 s" is read as this pressure-raising direction: delay_up_s = 0.1 s.
#include <string_view>

#include "spray/sim/boom.hpp"
#include "spray/sim/pump_noise.hpp"

namespace spray::sim {

struct RigAParams {
  // Valve actuator, 002 eq. (1)-(2)
  double k_m_deg_per_v_s = 1.71;  // K_m, 002 Table 1
  double c0_v = 2.72;             // dead-zone offset, 002 Table 1
  double c1_v = 3.0;              // dead-zone threshold, assumption (002 eq. 2: c0 ≤ c1)
  double u_max_v = 12.0;          // motor voltage limit, assumption (12 V rig)
  double angle_min_deg = 60.0;    // mechanical stop, assumption: past the map zero (65.4°), before its pole (53.9°)
  double angle_max_deg = 90.0;    // mechanical stop, assumption: quarter-turn ball valve
  double initial_angle_deg = 65.4;  // assumption: start where the map gives ≈ 0 bar

  // Direction-dependent delay on the output, 002 §2, §6: h switches when the motor reverses
  double delay_up_s = 0.1;    // while u > 0 (x rising, pressure rising): rigs.md "opening = 0.1 s", assumption
  double delay_down_s = 0.2;  // while u < 0 (x falling, pressure falling)

  // Output map √y = (α x + β)/(x + γ), y in Pa, x in degrees, 002 eq. (1), Table 1
  double alpha_sqrt_pa_per_deg = 1.59e3;
  double beta_sqrt_pa = -1.04e5;
  double gamma_deg = -53.9;

  // Hydraulic balance (rigs.md "Sections and the hydraulic balance"); the map holds at n0 nozzles
  double pump_flow_lpm = 40.0;  // Q_p, constant-flow piston pump, assumption
  int nominal_nozzles = 12;     // n0, assumption (12 ISO 03 at 0.5 m)
  double p_max_bar = 7.0;       // check valve, 002 §2
  BoomLayout boom{};            // 12 ISO 03 nozzles in 4 sections at 0.5 m (rigs.md, assumption)

  // Optional first-order hose lag on the boom pressure; 0 = off (002's reduced model has none)
  double hose_tau_s = 0.0;

  // Measured-pressure disturbances, rigs.md assumption (in line with 000 Fig. 3's ±0.5 bar):
  // two-piston pump harmonics at 23 Hz (002 §6) and 46 Hz, white transducer noise σ = 0.05 bar
  PumpNoiseParams noise{{{0.3, 23.0}, {0.1, 46.0}}, 0.05};

  // Sizing of the delay history: closest sample spacing kept (steps shorter than this are
  // merged). Not physics: 0.1 ms keeps the 1 kHz loop exact.
  double history_min_dt_s = 1e-4;
};

// Throws std::invalid_argument("RigAParams.<field>: ...") on the first inconsistent field.
void validate(const RigAParams& p);

}  // namespace spray::sim
