#pragma once
// The valve actuator as the loop sees it: one call a cycle, whatever the valve. Two kinds:
// a motor-voltage valve (Rig A, 002: an integrating ball valve behind a dead zone) and a
// time-proportioning position valve (Rig B, 000: fixed-voltage pulses at a slew rate). Each turns
// what the cycle wants (the law's output, a feed-forward move, relief, or a stop) into the motor
// voltage and enable the valve node receives, and keeps what the laws need to stay bumpless.
// Pure: no CAN, no clock; per-cycle calls are noexcept and do not allocate.
#include <cstdint>
#include <memory>

#include "spray/control/actuator_shaping.hpp"
#include "spray/control/pressure_controller.hpp"

namespace spray::control {

enum class ActuatorMode : uint8_t {
  Control,      // the law's output u (in the law's unit)
  Feedforward,  // move the valve toward position_target (section-change compensation)
  Relief,       // drive toward relief at relief_voltage_v (supervisor)
  Rest,         // the loop rests the valve under control: 0 V, node enabled
  Hold,         // motor stop (supervisor): 0 V, node disabled, the valve stays where it is
};

struct ActuatorDemand {
  ActuatorMode mode = ActuatorMode::Hold;
  double u = 0.0;                 // Control: law output
  double position_target = 0.0;   // Feedforward: valve position (Rig A °, Rig B aperture %)
  double relief_voltage_v = 0.0;  // Relief: signed voltage toward relief
};

struct ActuatorCommand {
  double voltage_v = 0.0;
  bool enable = false;
};

// How the valve moves, as identified (spray-tune) — what a feed-forward move is planned with.
struct ValveMotion {
  // Rig A: ẋ = K_m·f_d(u) (002 eq. 1–2), x in °. Rig B: the slew rate in %/s at the drive voltage.
  double k_m_deg_per_vs = 1.71;
  double c0_v = 2.72;
  double feedforward_voltage_v = 12.0;  // |u| of a feed-forward move (Rig A)
};

class Actuator {
 public:
  virtual ~Actuator() = default;
  virtual ActuatorCommand drive(const ActuatorDemand& d, double dt_s) noexcept = 0;
  // What the law sees as the command applied last cycle (ControlInput::u_applied_prev).
  virtual double applied() const noexcept = 0;
  virtual OutputKind kind() const noexcept = 0;
  // Valve position estimate integrated from the commands issued (Rig A °, any origin: only its
  // moves are used; Rig B aperture %).
  virtual double position_estimate() const noexcept = 0;
  // Travel speed of a feed-forward move, position units per second (> 0).
  virtual double feedforward_rate() const noexcept = 0;
  // +1 if a positive voltage raises the boom pressure (Rig A: closes the return valve),
  // −1 if it lowers it (Rig B: +V opens the valve).
  virtual int pressure_sign_of_positive_voltage() const noexcept = 0;
};

// Rig A. Control: the law's volts through MotorVoltageShaper (dead-zone compensation, limits,
// slew). Feedforward: ±feedforward_voltage_v until the estimate reaches the target, the last
// cycle with just the voltage that lands it.
class MotorVoltageActuator final : public Actuator {
 public:
  // Throws std::invalid_argument (from the shaper, or K_m ≤ 0, c0 < 0, feed-forward voltage not
  // above c0 or above u_max).
  MotorVoltageActuator(const MotorVoltageShaperParams& shaper, const ValveMotion& motion);
  ActuatorCommand drive(const ActuatorDemand& d, double dt_s) noexcept override;
  double applied() const noexcept override { return applied_; }
  OutputKind kind() const noexcept override { return OutputKind::MotorVoltage; }
  double position_estimate() const noexcept override { return x_; }
  double feedforward_rate() const noexcept override;
  int pressure_sign_of_positive_voltage() const noexcept override { return +1; }

 private:
  void integrate(double volts, double dt_s) noexcept;
  MotorVoltageShaper shaper_;
  ValveMotion motion_;
  double u_max_v_;
  double applied_ = 0.0;
  double x_ = 0.0;
};

// Rig B. Control and Feedforward both ask the TimeProportioningShaper for an aperture; relief
// and hold as the shaper allows (a pulse under way completes).
class TimeProportioningActuator final : public Actuator {
 public:
  explicit TimeProportioningActuator(const TimeProportioningParams& params);  // throws
  ActuatorCommand drive(const ActuatorDemand& d, double dt_s) noexcept override;
  double applied() const noexcept override { return applied_; }
  OutputKind kind() const noexcept override { return OutputKind::AperturePercent; }
  double position_estimate() const noexcept override { return tp_.aperture_estimate_pct(); }
  double feedforward_rate() const noexcept override { return slew_pct_per_s_; }
  int pressure_sign_of_positive_voltage() const noexcept override { return -1; }

 private:
  TimeProportioningShaper tp_;
  double slew_pct_per_s_;
  double applied_;
};

}  // namespace spray::control
