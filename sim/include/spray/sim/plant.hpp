#pragma once
// The one interface both simulated rigs implement. Pure and deterministic given a seed: no CAN,
// threads, clocks or I/O; time enters only as dt_s. step() does not allocate and never throws.
#include "spray/sim/boom.hpp"

namespace spray::sim {

enum class StepStatus {
  Ok,
  InvalidInput  // non-finite u or non-positive/non-finite dt: u treated as 0 V, bad dt ignored
};

class Plant {
 public:
  virtual ~Plant() = default;

  // Hold motor voltage u_v for dt_s and advance the plant (rig-specific sign, see each rig).
  virtual StepStatus step(double u_v, double dt_s) noexcept = 0;

  virtual double time_s() const noexcept = 0;
  // Noise-free pressure at the boom: the benchmark quantity.
  virtual double true_pressure_bar() const noexcept = 0;
  // What the transducer reports: true pressure + pump pulsation + sensor noise.
  virtual double measured_pressure_bar() const noexcept = 0;
  // Valve position: angle in degrees (Rig A) or aperture in % (Rig B).
  virtual double actuator_position() const noexcept = 0;

  // Command the section valves (bits beyond section_count() are ignored); takes effect at the
  // next step(), where valves with a switching time (BoomLayout::section_switch_s) start to ramp.
  virtual void set_sections(SectionMask open) noexcept = 0;
  virtual SectionMask sections() const noexcept = 0;  // as commanded
  // End-position feedback: open once fully open, closed once fully closed, else the last end.
  virtual SectionMask section_feedback() const noexcept = 0;
  virtual int section_count() const noexcept = 0;
  // Nozzles of the sections that are not fully closed.
  virtual int open_nozzle_count() const noexcept = 0;
  // Σ open fraction × nozzles: what the hydraulics and the applied volume see.
  virtual double effective_open_nozzles() const noexcept = 0;
  // Flow of one fully open nozzle, and of all nozzles (weighted by open fraction), at the true
  // pressure.
  virtual double nozzle_flow_lpm() const noexcept = 0;
  virtual double flow_lpm() const noexcept = 0;
  virtual const BoomLayout& boom() const noexcept = 0;
};

}  // namespace spray::sim
