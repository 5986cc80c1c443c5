#pragma once
// Rig A plant (paper 002): ẋ = K_m f_d(u) with dead zone (eq. 1-2), output through x(t−h) with a
// delay h that switches with the motor direction, the section hydraulic balance, check valve,
// optional hose lag, and pump pulsation + sensor noise on the measured value.
// Sign: u > 0 raises x and the pressure (see rig_a_params.hpp).
#include <cstdint>

#include "spray/sim/plant.hpp"
#include "spray/sim/pump_noise.hpp"
#include "spray/sim/section_valves.hpp"
#include "spray/sim/rig_a_params.hpp"
#include "spray/sim/timed_history.hpp"

namespace spray::sim {

class RigAPlant final : public Plant {
 public:
  // Validates params (std::invalid_argument naming the field). All sections open.
  explicit RigAPlant(const RigAParams& params, std::uint64_t seed = 1);

  StepStatus step(double u_v, double dt_s) noexcept override;

  double time_s() const noexcept override { return t_s_; }
  double true_pressure_bar() const noexcept override { return p_true_bar_; }
  double measured_pressure_bar() const noexcept override { return p_meas_bar_; }
  double actuator_position() const noexcept override { return x_deg_; }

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

  // Rig A specifics, for tests and diagnostics.
  double valve_angle_deg() const noexcept { return x_deg_; }
  double delayed_angle_deg() const noexcept { return x_delayed_deg_; }  // x(t−h)
  double current_delay_s() const noexcept { return h_s_; }
  int motor_direction() const noexcept { return direction_; }  // +1 up, −1 down (last motion)
  const RigAParams& params() const noexcept { return params_; }

  // Put the valve at rest at x (clamped to the stops), with its history flat and time kept.
  void reset_to_angle(double x_deg) noexcept;
  // Same, at the angle that gives p_bar with the nominal nozzle count.
  void reset_to_pressure(double p_bar) noexcept;

 private:
  void update_outputs(double dt_s) noexcept;  // dt 0: settle the hose lag at once

  RigAParams params_;
  PumpNoise noise_;
  TimedHistory x_history_;
  double t_s_ = 0.0;
  double x_deg_ = 0.0;
  double x_delayed_deg_ = 0.0;
  double h_s_ = 0.0;
  int direction_ = 1;
  SectionValveBank valves_;
  double p_true_bar_ = 0.0;
  double p_meas_bar_ = 0.0;
};

}  // namespace spray::sim
