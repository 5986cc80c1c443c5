#pragma once
// Shaping a law's output into what the valve driver receives (000 'Slew rate', 'Output
// resolution'; 002 dead zone, eq. 2). Per-cycle methods are noexcept and allocation-free.
namespace spray::control {

// Rig A: signed motor voltage.
struct MotorVoltageShaperParams {
  double u_max_v = 12.0;                // saturation ±u_max
  double dead_zone_compensation_v = 0.0;  // c0 added as c0·sign(u) (002 eq. 2: f_d = u − c0·sign u); 0 = off
  double compensation_epsilon_v = 0.05;   // |u| at or below this is a stop request: no compensation
  double slew_limit_v_per_s = 0.0;      // max |du/dt|; 0 = no slew limit
};

class MotorVoltageShaper {
 public:
  explicit MotorVoltageShaper(const MotorVoltageShaperParams& params);  // throws std::invalid_argument
  // Dead-zone compensation → saturation → slew limit. Non-finite u (or dt) → 0 V at once: a
  // stopped motor is the safe state, so the slew limit does not delay it.
  double shape(double u_v, double dt_s) noexcept;
  void reset(double u_v = 0.0) noexcept;
  double last() const noexcept { return last_v_; }

 private:
  MotorVoltageShaperParams params_;
  double last_v_ = 0.0;
};

// Rig B: a position valve moved by holding a fixed voltage (time proportioning). Input: desired
// aperture %. The shaper keeps its own estimate of the aperture by integrating the pulses it
// issued at the valve's slew rate, and drives ±V while the remaining travel is at least the
// resolution, in whole quanta of the minimum pulse (000: 0.2 s ≈ 1 %).
struct TimeProportioningParams {
  double drive_voltage_v = 12.0;      // fixed voltage held while moving; +V opens
  double slew_rate_pct_per_s = 5.0;   // rigs.md: 0.2 s = 1 % → 5 %/s
  double min_pulse_s = 0.2;           // 000 'Output resolution': shortest pulse that moves the valve
  double resolution_pct = 1.0;        // 000: no increment below 1 %
  double initial_aperture_pct = 0.0;
};

struct TimeProportioningOutput {
  double voltage_v = 0.0;              // +V_drive opening, −V_drive closing, 0 holding
  double aperture_estimate_pct = 0.0;  // after this cycle's drive
  int direction = 0;                   // +1 opening, −1 closing, 0 holding
  // What the valve has realised of the request, for back-calculation: the estimate while moving,
  // the request itself while holding (it is then within one resolution: the valve cannot do
  // better). Tracking the bare estimate instead would hold an integrator inside the 1 % deadband
  // for ever; tracking the request while moving would not see the slew.
  double applied_pct = 0.0;
};

class TimeProportioningShaper {
 public:
  explicit TimeProportioningShaper(const TimeProportioningParams& params);  // throws std::invalid_argument
  // desired_pct is clamped to [0, 100]; non-finite: hold (the pulse under way still completes).
  TimeProportioningOutput shape(double desired_pct, double dt_s) noexcept;
  // Re-seeds the aperture estimate (e.g. from a position feedback or at start) and stops.
  void reset(double aperture_pct) noexcept;
  double aperture_estimate_pct() const noexcept { return aperture_pct_; }

 private:
  TimeProportioningParams params_;
  double aperture_pct_ = 0.0;
  int direction_ = 0;              // of the quantum under way
  double quantum_elapsed_s_ = 0.0; // time driven in the quantum under way
};

}  // namespace spray::control
