#pragma once
// The classic laws of papers 000 and 001 as PressureController implementations: fixed PI, PID,
// split opening/closing PI (bumpless, ramped) and the gain-scheduled PI of 000 Table 3.
// Each works with either OutputKind: MotorVoltage (Rig A: the output is a voltage on an
// integrating valve, shaped downstream by MotorVoltageShaper) or AperturePercent (Rig B: the
// output is the desired aperture %, turned into pulses by a TimeProportioningShaper downstream).
// Error e = p_set − p. For Rig B opening the valve lowers the pressure: gains are negative.
// step() does not allocate and never throws; constructors throw std::invalid_argument.
#include <string_view>

#include "spray/control/gain_schedule.hpp"
#include "spray/control/pid.hpp"
#include "spray/control/pressure_controller.hpp"
#include "spray/control/split_pi.hpp"
#include "spray/control/static_map_feedforward.hpp"

namespace spray::control {

struct PiControllerParams {
  OutputKind output_kind = OutputKind::MotorVoltage;
  double kp = 4.0;                 // [V/bar] (Rig A) or [%/bar] (Rig B, negative)
  double ti_s = 2.0;               // integral time
  double setpoint_weight = 1.0;    // b in P = Kp·(b·p_set − p)
  double u_min = -12.0;            // output limits [V] or [%]
  double u_max = 12.0;
  AntiWindup anti_windup = AntiWindup::BackCalculation;
  double tracking_time_s = 0.0;    // 0 = automatic (see PidParams)
  // Feed ControlInput::u_applied_prev to back-calculation. Enable only when the daemon passes
  // the applied command in this law's unit and before any dead-zone compensation (for Rig B:
  // the shaper's aperture estimate, which 000 recommends feeding back to the controller).
  bool track_applied_command = false;
};

struct PidControllerParams {
  OutputKind output_kind = OutputKind::MotorVoltage;
  double kp = 4.0;
  double ti_s = 2.0;
  double td_s = 0.1;
  double derivative_filter_n = 10.0;
  double setpoint_weight = 1.0;
  double u_min = -12.0;
  double u_max = 12.0;
  AntiWindup anti_windup = AntiWindup::BackCalculation;
  double tracking_time_s = 0.0;
  bool track_applied_command = false;
};

struct SplitPiControllerParams {
  OutputKind output_kind = OutputKind::AperturePercent;
  SplitPiParams split{};  // defaults: 000 Table 3, 14–7 bar band, 0–100 %
  bool track_applied_command = false;
};

struct GainScheduledControllerParams {
  OutputKind output_kind = OutputKind::AperturePercent;
  GainScheduleParams schedule = paper000_table3();  // scheduled on p_set
  double ramp_time_s = 0.5;          // opening ↔ closing transfer ramp
  double switch_deadband_bar = 0.05;
  double u_min = 0.0;
  double u_max = 100.0;
  AntiWindup anti_windup = AntiWindup::BackCalculation;
  double tracking_time_s = 0.0;
  bool track_applied_command = false;
  // Optional static-map feedforward (off when empty): u = u_ff(p_set) + PI(e), the PI trims.
  // With track_applied_command, the PI's integrator holds while the valve is still travelling
  // (applied ≠ commanded): the feedforward owns the bulk move, the integrator the correction.
  StaticMapFeedforwardParams feedforward{};
};

class PiController final : public PressureController {
 public:
  explicit PiController(const PiControllerParams& params);
  ControlOutput step(const ControlInput& in) override;
  void reset(double u0) override;
  std::string_view name() const override { return "pi"; }
  OutputKind output_kind() const override { return kind_; }
  const Pid& pid() const noexcept { return pid_; }

 private:
  OutputKind kind_;
  bool track_;
  Pid pid_;
};

class PidController final : public PressureController {
 public:
  explicit PidController(const PidControllerParams& params);
  ControlOutput step(const ControlInput& in) override;
  void reset(double u0) override;
  std::string_view name() const override { return "pid"; }
  OutputKind output_kind() const override { return kind_; }
  const Pid& pid() const noexcept { return pid_; }

 private:
  OutputKind kind_;
  bool track_;
  Pid pid_;
};

class SplitPiController final : public PressureController {
 public:
  explicit SplitPiController(const SplitPiControllerParams& params);
  ControlOutput step(const ControlInput& in) override;
  void reset(double u0) override;
  std::string_view name() const override { return "pi-split"; }
  OutputKind output_kind() const override { return kind_; }
  const SplitPi& split() const noexcept { return split_; }

 private:
  OutputKind kind_;
  bool track_;
  SplitPi split_;
};

class GainScheduledController final : public PressureController {
 public:
  // Also throws when the schedule's gains do not all share one sign.
  explicit GainScheduledController(const GainScheduledControllerParams& params);
  ControlOutput step(const ControlInput& in) override;
  void reset(double u0) override;
  std::string_view name() const override { return "gain-scheduled"; }
  OutputKind output_kind() const override { return kind_; }
  const SplitPi& split() const noexcept { return split_; }
  const GainSchedule& schedule() const noexcept { return schedule_; }
  const StaticMapFeedforward& feedforward() const noexcept { return ff_; }
  double feedforward_u() const noexcept { return ff_u_; }  // last u_ff (NaN before / when off)

 private:
  void schedule_gains(double p_set_bar) noexcept;
  ControlOutput step_feedforward(const ControlInput& in) noexcept;

  OutputKind kind_;
  bool track_;
  GainSchedule schedule_;
  StaticMapFeedforward ff_;
  SplitPi split_;
  double u_min_, u_max_;
  double switch_deadband_bar_;
  double p_set_prev_ = kNaN;
  double ff_u_ = kNaN;     // u_ff of the last output
  double u_ = kNaN;        // last total output
  bool pending_reset_ = false;
  double reset_u0_ = 0.0;
};

}  // namespace spray::control
