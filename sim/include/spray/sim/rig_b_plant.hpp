#pragma once
// Rig B plant (paper 000): aperture moved in 1 % steps, one per 0.2 s of held voltage (slew
// ≈ 5 %/s, shorter pulses do nothing), saturated at 0–100 %; static map with hysteresis; the
// target delayed by t_r and lagged by τ (FOPDT, Table 2); pump noise on the measured value only.
// Sign: u > 0 opens (pressure falls), see rig_b_params.hpp.
#include <cstdint>

#include "spray/sim/plant.hpp"
#include "spray/sim/pump_noise.hpp"
#include "spray/sim/section_valves.hpp"
#include "spray/sim/rig_b_params.hpp"
#include "spray/sim/rig_b_valve_map.hpp"
#include "spray/sim/timed_history.hpp"

namespace spray::sim {

class RigBPlant final : public Plant {
 public:
  // Validates params (std::invalid_argument naming the field). Starts at rest, all sections open.
  explicit RigBPlant(const RigBParams& params, std::uint64_t seed = 1);

  StepStatus step(double u_v, double dt_s) noexcept override;

  double time_s() const noexcept override { return t_s_; }
  double true_pressure_bar() const noexcept override { return p_true_bar_; }
  double measured_pressure_bar() const noexcept override { return p_meas_bar_; }
  double actuator_position() const noexcept override { return aperture_pct_; }

  void set_sections(SectionMask open) noexcept override;
  SectionMask sections() const noexcept override { return valves_.commanded(); }
  SectionMask section_feedback() const noexcept override { return valves_.feedback(); }
  int section_count() const noexcept override;
  int open_nozzle_count() const noexcept override { return valves_.nozzles_not_closed(); }
  double effective_open_nozzles() const noexcept override { return valves_.effective_nozzles(); }
  const SectionValveBank& section_valves() const noexcept { return valves_; }
  double nozzle_flow_lpm() const noexcept override;
  double flow_lpm() const noexcept override;
  const BoomLayout& boom() const noexcept override { return params_.boom; }

  // Rig B specifics, for tests and diagnostics.
  double aperture_pct() const noexcept { return aperture_pct_; }
  double static_pressure_bar() const noexcept { return p_static_bar_; }  // map target, undelayed
  bool last_motion_opening() const noexcept { return opening_; }
  const RigBValveMap& valve_map() const noexcept { return map_; }
  const RigBParams& params() const noexcept { return params_; }

  // Put the valve at rest at an aperture (snapped to 1 % steps, saturated) on a branch.
  void reset_to_aperture(double aperture_pct, bool opening) noexcept;
  // Same, at the 1 % step whose static pressure on that branch is nearest to p_bar.
  void reset_to_pressure(double p_bar, bool opening) noexcept;

 private:
  RigBParams params_;
  RigBValveMap map_;
  PumpNoise noise_;
  TimedHistory target_history_;
  double t_s_ = 0.0;
  double aperture_pct_ = 0.0;
  bool opening_ = true;
  int held_direction_ = 0;  // +1 opening, −1 closing, 0 released
  double held_s_ = 0.0;     // how long the present pulse has been held, minus pulses spent
  double p_static_bar_ = 0.0;
  double p_true_bar_ = 0.0;
  double p_meas_bar_ = 0.0;
  SectionValveBank valves_;
};

}  // namespace spray::sim
