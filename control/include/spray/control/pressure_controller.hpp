#pragma once
// The one interface every pressure-control law implements. Pure: no CAN, DDS, threads or clocks;
// time enters only as the cycle period dt_s. Implementations must not allocate in step().
#include <limits>
#include <string_view>

namespace spray::control {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct ControlInput {
  double dt_s = 1e-3;           // cycle period
  double p_set_bar = 0.0;       // pressure set point
  double p_bar = 0.0;           // filtered measured pressure: what the law regulates
  double p_raw_bar = 0.0;       // unfiltered measured pressure (observers may prefer it)
  double u_applied_prev = 0.0;  // command actually applied last cycle (after limits/supervisor),
                                // for observers, back-calculation and bumpless transfer
  int open_nozzles = -1;        // nozzles the open sections feed now; < 0 = unknown (nominal map)
};

// Diagnostics a law may fill; NaN means "not applicable to this law".
struct ControlDiagnostics {
  double observer_x_deg = kNaN;    // x̂(t): estimated valve angle (paper 002 eq. 3)
  double observer_xd_deg = kNaN;   // x̂_d: desired angle from the set point
  double measured_x_deg = kNaN;    // x(t−h) recovered from the measured pressure
  double sliding_surface = kNaN;   // s(t) = x̂ − x̂_d (002 eq. 5)
  double kp = kNaN, ti_s = kNaN, td_s = kNaN;  // active PID gains (scheduled/fuzzy laws)
  int direction = 0;               // +1 opening, −1 closing, 0 n/a
};

struct ControlOutput {
  // Command in the law's output unit (see PressureController::output_kind()).
  double u = 0.0;
  ControlDiagnostics diag{};
};

enum class OutputKind {
  MotorVoltage,    // signed motor voltage [V] (Rig A: integrating valve)
  AperturePercent  // desired valve aperture [%] (Rig B: position, shaped into pulses downstream)
};

class PressureController {
 public:
  virtual ~PressureController() = default;
  virtual ControlOutput step(const ControlInput& in) = 0;
  // Bumpless (re)start from the present actuator state: u0 is the command (or aperture) now held.
  virtual void reset(double u0) = 0;
  virtual std::string_view name() const = 0;
  virtual OutputKind output_kind() const = 0;
};

}  // namespace spray::control
